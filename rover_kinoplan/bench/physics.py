"""``rover-kinoplan bench physics``: physics steps per second (docs/DESIGN.md §7).

Cases (built-in scenarios, rover parked on the named kind of ground, driven by a smooth
forward/backward torque profile so it stays on that ground):

- ``rigid``: ``side_slope`` at its start pose (sticky rigid ground, sloped);
- ``slippery``: ``fig5_slippery``, rover placed in the middle of the slippery region;
- ``deformable``: ``sand_crossing``, rover placed in the middle of the sand region;
- ``rigid_flat``: a flat rigid planar grid (``FLAT_GRID`` 0.1 m, 12 m × 4 m, default ground
  class: sticky, μ_s 0.8 / μ_k 0.6), the same torque profile; the same case also runs on the
  MuJoCo twin (:mod:`.mujoco_twin`: rigid axles, analytic plane, μ = 0.8) in the same process.

Per case: ``steps_per_s`` (median over ``runs`` rollouts of ``SIM_SECONDS`` each, constraints
checked every step, single thread, δt = physics.dt), ``real_time_factor`` = simulated / wall
time, ``cold_start_s`` (fresh process, empty numba cache: import + first compiled step) and
``warm_start_s`` (fresh process, warm cache), ``state_bytes`` (memory of one saved state).

``rigid_flat`` adds ``grid_resolution_m``, ``mujoco_steps_per_s`` (median over the same number
of runs of the twin on the same 4 s and torques: ``mj_step`` with ``nstep`` = one control tick,
torques set from Python per tick, single thread, the same per-tick series recorded; MuJoCo
checks no constraints — ours checks all of them every step, as in the other rows),
``ratio_to_mujoco`` = ``steps_per_s`` / ``mujoco_steps_per_s`` and ``mujoco_version``. Without
the ``mujoco`` package those three are None (the row is still measured for ours). The other
rows do not have these keys.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

CASES = {'rigid': ('side_slope', None), 'slippery': ('fig5_slippery', 'slippery'),
         'deformable': ('sand_crossing', 'sand')}
#: the flat planar case measured against the MuJoCo twin (not a built-in scenario)
FLAT_CASE = 'rigid_flat'
FLAT_GRID = 0.1
FLAT_SIZE = (12.0, 4.0)
FLAT_START = (3.0, 2.0)
KNOWN_CASES = (*CASES, FLAT_CASE)
SIM_SECONDS = 4.0
DEFAULT_RUNS = 5

_START_SCRIPT = '''
import time
t0 = time.perf_counter()
import numpy as np
from rover_kinoplan.physics import build_model, pack_terrain, init, rollout
from rover_kinoplan.terrain import build_terrain
from rover_kinoplan.types import Pose2D
packed = pack_terrain(build_terrain(np.zeros((41, 41)), 0.1))
m = build_model()
s = init(m, packed, Pose2D(2.0, 2.0, 0.0), settle_time=0.01)
rollout(m, packed, s, np.zeros((1, 6)))
print(time.perf_counter() - t0)
'''


def case_pose(scenario, region_name):
    """A pose on the named region (its cell centroid, heading +x), or the scenario start.

    :param scenario: loaded scenario
    :param region_name: region class name, or None for the start pose
    :return: :class:`~rover_kinoplan.types.Pose2D`
    """
    from rover_kinoplan.types import Pose2D
    if region_name is None:
        return scenario.start
    reg = scenario.terrain.regions
    labels = [k for k, c in reg.classes.items() if c.name == region_name]
    ii, jj = np.nonzero(np.isin(reg.labels, labels))
    grid = scenario.terrain.grid
    x0, y0 = grid.origin
    return Pose2D(float(x0 + jj.mean() * grid.resolution), float(y0 + ii.mean() * grid.resolution),
                  0.0)


def torque_profile(model, seconds: float) -> np.ndarray:
    """Smooth forward/backward torques (ticks, 2·n_a) [N·m]: 0.4·u_max·sin(2πt/2 s)."""
    n = int(round(seconds / model.physics.control_dt))
    t = np.arange(n) * model.physics.control_dt
    u = 0.4 * model.rover.u_max * np.sin(2.0 * np.pi * t / 2.0)
    return np.repeat(u[:, None], model.n_wheels, axis=1)


def _start_time(cache_dir: str) -> float:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    out = subprocess.run([sys.executable, '-c', _START_SCRIPT], env=env, check=True,
                         capture_output=True, text=True)
    return float(out.stdout.strip().splitlines()[-1])


def start_times() -> tuple[float, float]:
    """(cold, warm) start times [s] of a fresh process with an empty, then warm numba cache."""
    with tempfile.TemporaryDirectory(prefix='kinoplan_numba_') as d:
        cold = _start_time(d)
        warm = _start_time(d)
    return cold, warm


def run(runs=None, cases=None, log=print):
    """Run the physics benchmark.

    :param runs: rollouts per case (median reported; default 5)
    :param cases: subset of ``rigid``, ``slippery``, ``deformable``, ``rigid_flat`` (default
        all)
    :param log: progress sink (one line per step)
    :return: iterator of result dicts (docs/DESIGN.md §7 keys plus ``scenario``, ``runs``,
        ``sim_seconds``; ``rigid_flat`` also ``grid_resolution_m``,
        ``mujoco_steps_per_s``, ``ratio_to_mujoco``, ``mujoco_version``)
    """
    from rover_kinoplan.physics import build_model, init, pack_terrain, rollout
    from rover_kinoplan.scenario import load_scenario
    from rover_kinoplan.types import Pose2D
    runs = DEFAULT_RUNS if runs is None else max(1, int(runs))
    names = list(KNOWN_CASES) if not cases else list(cases)
    for name in names:
        if name not in KNOWN_CASES:
            from rover_kinoplan.errors import KinoplanError
            raise KinoplanError(f'bench physics: unknown case {name!r} (known: '
                                f'{", ".join(KNOWN_CASES)})')
    log('bench physics: measuring cold/warm start in fresh processes')
    cold, warm = start_times()
    for name in names:
        if name == FLAT_CASE:
            model = build_model()
            packed = pack_terrain(flat_terrain(), model.rover.wheel_radius)
            pose, scen_name = Pose2D(*FLAT_START, 0.0), None
        else:
            scen_name, region = CASES[name]
            sc = load_scenario(scen_name)
            model = build_model(sc.config.rover, sc.config.physics)
            packed = pack_terrain(sc.terrain, model.rover.wheel_radius)
            pose = case_pose(sc, region)
        base = init(model, packed, pose)
        U = torque_profile(model, SIM_SECONDS)
        nsteps = U.shape[0] * model.steps_per_tick
        rollout(model, packed, base.copy(), U[:10])          # compile outside the timing
        rates = []
        for k in range(runs):
            s = base.copy()
            t0 = time.perf_counter()
            rollout(model, packed, s, U, check=True, stop=False, record=True)
            dt = time.perf_counter() - t0
            rates.append(nsteps / dt)
            log(f'bench physics: {name} run {k + 1}/{runs}: {nsteps / dt:,.0f} steps/s')
        sps = statistics.median(rates)
        row = {'bench': 'physics', 'case': name, 'steps_per_s': round(sps, 1),
               'real_time_factor': round(sps * model.dt, 2), 'cold_start_s': round(cold, 3),
               'warm_start_s': round(warm, 3), 'state_bytes': base.nbytes,
               'scenario': scen_name, 'runs': runs, 'sim_seconds': SIM_SECONDS}
        if name == FLAT_CASE:
            mj = mujoco_rate(model, U, runs, log)
            row.update(grid_resolution_m=FLAT_GRID,
                       mujoco_steps_per_s=None if mj is None else round(mj[0], 1),
                       ratio_to_mujoco=None if mj is None else round(sps / mj[0], 3),
                       mujoco_version=None if mj is None else mj[1])
        yield row


def flat_terrain():
    """The ``rigid_flat`` ground: flat, ``FLAT_SIZE`` at ``FLAT_GRID``, default ground class."""
    from rover_kinoplan.terrain import build_terrain
    nx = int(round(FLAT_SIZE[0] / FLAT_GRID)) + 1
    ny = int(round(FLAT_SIZE[1] / FLAT_GRID)) + 1
    return build_terrain(np.zeros((ny, nx)), FLAT_GRID)


def mujoco_rate(model, U, runs: int, log=print):
    """Median steps/s of the MuJoCo twin driving torques ``U`` from rest on flat ground.

    :param model: our rover model (its rover and physics configs build the twin)
    :param U: (ticks, 2·n_a) torques [N·m], one row per control tick
    :param runs: timed runs (median reported)
    :return: (steps/s, mujoco version), or None when mujoco is not installed
    """
    import copy

    from rover_kinoplan.bench import mujoco_twin as tw
    from rover_kinoplan.errors import KinoplanError
    try:
        mj_model, settled = tw.build_twin(model.rover, model.physics, mu=0.8)
    except KinoplanError as exc:
        log(f'bench physics: {FLAT_CASE}: no MuJoCo comparison ({exc})')
        return None
    seconds = U.shape[0] * model.physics.control_dt
    tw.simulate(mj_model, copy.copy(settled), U[:10], 10 * model.physics.control_dt)
    rates = []
    for k in range(runs):
        d = copy.copy(settled)
        t0 = time.perf_counter()
        r = tw.simulate(mj_model, d, U, seconds)
        dt = time.perf_counter() - t0
        rates.append(r['steps'] / dt)
        log(f'bench physics: {FLAT_CASE} MuJoCo twin run {k + 1}/{runs}: '
            f'{r["steps"] / dt:,.0f} steps/s')
    return statistics.median(rates), tw.mujoco_version()
