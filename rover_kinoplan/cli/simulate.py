"""``rover-kinoplan simulate SCENARIO (--torques U | --torques-csv FILE) --out DIR``.

Drives the rover open-loop from the scenario's settled start with constant wheel torques (or
one row of torques per control tick from a CSV), writes ``DIR/trajectory.csv`` (docs/DESIGN.md §6:
header, one row per control tick, SI units) and ``DIR/simulate.png``, and prints the
constraint violations (the simulation continues past them).  Exit 0 after a completed
simulation, 1 on bad input.
"""

from __future__ import annotations

import argparse
import csv
import json
import pathlib

import numpy as np

from rover_kinoplan.errors import KinoplanError
from rover_kinoplan.types import TRAJECTORY_COLUMNS, WHEEL_NAMES


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``simulate`` sub-command."""
    p = sub.add_parser('simulate', help='drive the rover open-loop with given wheel torques',
                       description='Open-loop physics simulation from the settled start pose.')
    p.add_argument('scenario', help='scenario file or built-in name')
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument('--torques', help='constant torques FL,FR,ML,MR,RL,RR [N*m]')
    src.add_argument('--torques-csv', type=pathlib.Path,
                     help='CSV with one row of wheel torques per control tick (columns '
                          'u_fl..u_rr by header, or the first 2*n_axles columns)')
    p.add_argument('--duration', type=float, default=None,
                   help='simulated time [s] (default: the CSV length; required with --torques)')
    p.add_argument('--out', type=pathlib.Path, required=True, help='output directory')
    p.add_argument('--start', default=None, help='override the start pose: x,y,theta')
    p.set_defaults(func=run)


def _floats(text: str, what: str) -> list[float]:
    try:
        return [float(v) for v in text.split(',')]
    except ValueError:
        raise KinoplanError(f'{what}: expected comma-separated numbers, got {text!r}') from None


def read_torques_csv(path: pathlib.Path, n_wheels: int) -> np.ndarray:
    """Read per-tick torques (ticks, n_wheels) [N·m] from a CSV file.

    :raises KinoplanError: on a missing file, too few columns or non-numeric values
    """
    if not path.is_file():
        raise KinoplanError(f'torques CSV {str(path)!r} does not exist')
    with open(path, newline='') as f:
        rows = [r for r in csv.reader(f) if r and any(c.strip() for c in r)]
    if not rows:
        raise KinoplanError(f'{path.name}: no rows')
    cols = list(range(n_wheels))
    head = [c.strip().lower() for c in rows[0]]
    try:
        float(head[0])
    except ValueError:
        names = [f'u_{w}' for w in WHEEL_NAMES[:n_wheels]]
        if all(n in head for n in names):
            cols = [head.index(n) for n in names]
        rows = rows[1:]
    try:
        U = np.array([[float(r[c]) for c in cols] for r in rows], dtype=np.float64)
    except (ValueError, IndexError):
        raise KinoplanError(f'{path.name}: every row needs {n_wheels} numeric torques') from None
    if U.size == 0:
        raise KinoplanError(f'{path.name}: no torque rows')
    return U


def run(args: argparse.Namespace) -> int:
    """Simulate, write the files, print the violations; return 0."""
    from rover_kinoplan.cli.kernels import KernelClock
    from rover_kinoplan.physics import build_model, init, pack_terrain, rollout
    from rover_kinoplan.plotting.simulate import save_simulate_png
    from rover_kinoplan.scenario import load_scenario
    from rover_kinoplan.types import Pose2D

    sc = load_scenario(args.scenario)
    model = build_model(sc.config.rover, sc.config.physics)
    nw = model.n_wheels
    tick = model.physics.control_dt
    if args.torques is not None:
        u = _floats(args.torques, '--torques')
        if len(u) != nw:
            raise KinoplanError(f'--torques: expected {nw} values, got {len(u)}')
        if args.duration is None or not args.duration > 0:
            raise KinoplanError('--duration: a positive simulated time [s] is required')
        U = np.tile(u, (max(1, int(round(args.duration / tick))), 1))
    else:
        U = read_torques_csv(args.torques_csv, nw)
        if args.duration is not None:
            n = max(1, int(round(args.duration / tick)))
            U = U[:n] if n <= len(U) else np.vstack([U, np.repeat(U[-1:], n - len(U), 0)])
    start = sc.start
    if args.start is not None:
        v = _floats(args.start, '--start')
        if len(v) != 3:
            raise KinoplanError('--start: expected x,y,theta')
        start = Pose2D(*v)
    with KernelClock('simulate'):         # the notice on a cold kernel cache
        packed = pack_terrain(sc.terrain, model.rover.wheel_radius)
        state = init(model, packed, start)
        r = rollout(model, packed, state, U, check=True, stop=False)
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / 'trajectory.csv', 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(TRAJECTORY_COLUMNS)
        for row in r.log:
            w.writerow([repr(float(v)) for v in row])
    save_simulate_png(args.out / 'simulate.png', sc.terrain, r.log, rover=model.rover,
                      violation=r.violation, title=f'simulate {sc.name}')
    x, y, z, yaw, roll, pitch = state.pose()
    report = {'scenario': sc.name, 'duration_s': state.t, 'ticks': r.ticks,
              'final_pose': {'x': x, 'y': y, 'z': z, 'yaw': yaw, 'roll': roll, 'pitch': pitch},
              'v': state.v, 'omega': state.omega,
              'violations': [v.as_dict() for v in sorted(r.violations.values(),
                                                          key=lambda v: v.t)]}
    for v in sorted(r.violations.values(), key=lambda v: v.t):
        print(f'violation: {v}')
    print(json.dumps(report))
    return 0
