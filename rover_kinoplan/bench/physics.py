"""``rover-kinoplan bench physics``: physics steps per second (docs/DESIGN.md §7).

Cases (built-in scenarios, rover parked on the named kind of ground, driven by a smooth
forward/backward torque profile so it stays on that ground):

- ``rigid``: ``side_slope`` at its start pose (sticky rigid ground, sloped);
- ``slippery``: ``fig5_slippery``, rover placed in the middle of the slippery region;
- ``deformable``: ``sand_crossing``, rover placed in the middle of the sand region.

Per case: ``steps_per_s`` (median over ``runs`` rollouts of ``SIM_SECONDS`` each, constraints
checked every step, single thread, δt = physics.dt), ``real_time_factor`` = simulated / wall
time, ``cold_start_s`` (fresh process, empty numba cache: import + first compiled step) and
``warm_start_s`` (fresh process, warm cache), ``state_bytes`` (memory of one saved state).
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
    :param cases: subset of ``rigid``, ``slippery``, ``deformable`` (default all)
    :param log: progress sink (one line per step)
    :return: iterator of result dicts (docs/DESIGN.md §7 keys plus ``scenario``, ``runs``,
        ``sim_seconds``, ``active_particles``)
    """
    from rover_kinoplan.physics import build_model, init, pack_terrain, rollout
    from rover_kinoplan.scenario import load_scenario
    runs = DEFAULT_RUNS if runs is None else max(1, int(runs))
    names = list(CASES) if not cases else list(cases)
    for name in names:
        if name not in CASES:
            from rover_kinoplan.errors import KinoplanError
            raise KinoplanError(f'bench physics: unknown case {name!r} (known: '
                                f'{", ".join(CASES)})')
    log('bench physics: measuring cold/warm start in fresh processes')
    cold, warm = start_times()
    for name in names:
        scen_name, region = CASES[name]
        sc = load_scenario(scen_name)
        model = build_model(sc.config.rover, sc.config.physics)
        packed = pack_terrain(sc.terrain, model.rover.wheel_radius)
        pose = case_pose(sc, region)
        base = init(model, packed, pose)
        U = torque_profile(model, SIM_SECONDS)
        nsteps = U.shape[0] * model.steps_per_tick
        rollout(model, packed, base.copy(), U[:10])          # compile outside the timing
        rates, active = [], 0
        for k in range(runs):
            s = base.copy()
            t0 = time.perf_counter()
            rollout(model, packed, s, U, check=True, stop=False, record=True)
            dt = time.perf_counter() - t0
            rates.append(nsteps / dt)
            active = max(active, s.n_active_particles)
            log(f'bench physics: {name} run {k + 1}/{runs}: {nsteps / dt:,.0f} steps/s')
        sps = statistics.median(rates)
        yield {'bench': 'physics', 'case': name, 'steps_per_s': round(sps, 1),
               'real_time_factor': round(sps * model.dt, 2), 'cold_start_s': round(cold, 3),
               'warm_start_s': round(warm, 3), 'state_bytes': base.nbytes,
               'scenario': scen_name, 'runs': runs, 'sim_seconds': SIM_SECONDS,
               'active_particles': active}
