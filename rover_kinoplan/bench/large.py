"""``rover-kinoplan bench planner --large``: a 100 m × 100 m map at 0.1 m (issue 14 item 6).

The map (:func:`large_task`) is generated in code from a fixed seed — 1001 × 1001 samples
(1.0 M cells) of spectral-synthesis relief (β = 4, steepest sample slope 8°) with boulders
(cylinders of 0.3–0.9 m radius, 0.5–1.2 m tall) strewn on it, none within 3 m of the route's
ends — and the task is a 60 m diagonal route across it.  Each run works in a fresh
subprocess, so that its peak resident memory is its own: it times the terrain model
(:func:`~rover_kinoplan.terrain.build_terrain`: the sphere model with its measured fidelity,
the regions, the obstacles) and the planner's set-up (packing, free space), records the peak
RSS after them, then plans the route with the given budget.  Reported per run and as medians:
``terrain_build_s``, ``planner_init_s``, ``model_s`` (their sum), ``model_cpu_s`` (process
CPU time of the same two steps: what an idle core takes), ``model_peak_rss_mb``, ``status``,
``planning_time_s``, ``sim_steps`` (machine-independent), ``path_length_m``,
``peak_rss_mb``.
"""

from __future__ import annotations

import json
import math
import os
import statistics
import subprocess
import sys

import numpy as np

from rover_kinoplan.types import Pose2D

#: map side [m], grid resolution [m], seed
SIDE_M, RES_M, SEED = 100.0, 0.1, 14_600
#: route ends: a 60 m diagonal, heading along it
START = Pose2D(20.0, 20.0, math.pi / 4.0)
GOAL = Pose2D(20.0 + 60.0 / math.sqrt(2.0), 20.0 + 60.0 / math.sqrt(2.0), math.pi / 4.0)
N_BOULDERS = 400
DEFAULT_RUNS = 3
#: planning budget per run [s] (the issue's target for the route is 60 s)
BUDGET_S = 60.0


def large_task():
    """The large map and its route.

    :return: ``(elevation (1001, 1001) [m], resolution [m], obstacles [mapping], start, goal)``
    """
    from rover_kinoplan.bench.suite.relief import scale_to_slope, spectral

    rng = np.random.default_rng(SEED)
    n = int(round(SIDE_M / RES_M)) + 1
    z = scale_to_slope(spectral(rng, (n, n), RES_M, 4.0), RES_M, 8.0)
    obstacles = []
    while len(obstacles) < N_BOULDERS:
        x, y = rng.uniform(2.0, SIDE_M - 2.0, 2)
        r = float(rng.uniform(0.3, 0.9))
        if min(math.hypot(x - p.x, y - p.y) for p in (START, GOAL)) < 3.0 + r:
            continue
        obstacles.append({'shape': 'cylinder', 'center': [round(float(x), 3),
                                                          round(float(y), 3)],
                          'radius': round(r, 3), 'height': round(float(rng.uniform(0.5, 1.2)),
                                                                 3)})
    return z, RES_M, obstacles, START, GOAL


_RUN_SCRIPT = r'''
import json, resource, sys, time
from rover_kinoplan.bench.large import large_task
from rover_kinoplan.config import KinoplanConfig
from rover_kinoplan.planning import Budget, Planner
from rover_kinoplan.terrain import build_terrain
def rss():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
z, res, obstacles, start, goal = large_task()
cfg = KinoplanConfig()
build_terrain(z[:40, :40], res)          # load the terrain kernels from the cache first
c0, t0 = time.process_time(), time.perf_counter()
terrain = build_terrain(z, res, obstacles=obstacles)
t1 = time.perf_counter()
planner = Planner(terrain, cfg)
t2, c2 = time.perf_counter(), time.process_time()
model_rss = rss()
out = planner.plan(start, goal, Budget(float(sys.argv[1]), 10 ** 7))
st = out.stats
print(json.dumps({'cells': int(z.size), 'terrain_build_s': t1 - t0, 'planner_init_s': t2 - t1,
                  'model_s': t2 - t0, 'model_cpu_s': c2 - c0, 'model_peak_rss_mb': model_rss,
                  'status': out.status.value, 'message': out.message,
                  'planning_time_s': st.planning_time_s, 'sim_steps': st.sim_steps,
                  'subgoals_processed': st.subgoals_processed,
                  'path_length_m': out.path_length_m, 'peak_rss_mb': rss()}))
'''


def _one(budget: float) -> dict:
    out = subprocess.run([sys.executable, '-c', _RUN_SCRIPT, repr(float(budget))],
                         capture_output=True, text=True, env=dict(os.environ), timeout=3600)
    if out.returncode != 0:
        raise RuntimeError(f'bench planner --large: run failed: {out.stderr.strip()[-300:]}')
    return json.loads(out.stdout.strip().splitlines()[-1])


def run(runs: int | None = None, log=print, budget: float | None = None):
    """Yield one dict per run, then the medians (``'run': 'median'``).

    :param runs: number of runs (default :data:`DEFAULT_RUNS`)
    :param log: progress sink (one line per run)
    :param budget: planning time limit per run [s] (default :data:`BUDGET_S`)
    :return: generator of dicts
    """
    runs = DEFAULT_RUNS if runs is None else max(1, int(runs))
    budget = BUDGET_S if budget is None else float(budget)
    rows = []
    for k in range(runs):
        r = _one(budget)
        log(f'bench planner --large run {k + 1}/{runs}: model {r["model_s"]:.2f} s, '
            f'{r["status"]} in {r["planning_time_s"]:.2f} s')
        rows.append(r)
        yield {'bench': 'planner_large', 'run': k + 1, **r}
    med = {key: float(statistics.median(r[key] for r in rows))
           for key in ('terrain_build_s', 'planner_init_s', 'model_s', 'model_cpu_s',
                       'planning_time_s', 'sim_steps', 'path_length_m')}
    yield {'bench': 'planner_large', 'run': 'median', 'runs': runs,
           'success': sum(r['status'] == 'SUCCESS' for r in rows), 'cells': rows[0]['cells'],
           **med, 'model_peak_rss_mb': max(r['model_peak_rss_mb'] for r in rows),
           'peak_rss_mb': max(r['peak_rss_mb'] for r in rows)}
