"""Plan every suite task and judge the answer (``rover-kinoplan bench suite``).

Each task runs in a worker process (``jobs`` at once, spawned, so numba's threads never cross
a fork); a worker regenerates its task from the id (nothing large is pickled), plans it with
the given budget, and for a success replays the torques open-loop at the planning step
(:func:`~rover_kinoplan.replay.open_loop`) with every constraint checked.  The kernels are
compiled (or loaded) once in the parent before any worker starts, and every worker loads
them before its planning clock starts.  Workers plan with ``planner.threads`` = cores ÷ jobs
(at least 1) so that the suite does not oversubscribe the machine; the plan does not depend
on the thread count.
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import multiprocessing
import os
import statistics
from typing import Callable, Iterable, Iterator

import numpy as np

#: whether this process has loaded the planner's kernels (once per worker)
_WARM = False


def reversals(traj: np.ndarray, rest_speed: float) -> int:
    """Number of changes of travel direction along a trajectory.

    :param traj: trajectory rows (n, 15); column 7 is the forward speed v [m/s]
    :param rest_speed: speeds with |v| below this count as standing [m/s]
    :return: sign changes of v between moving rows (the shortcut pass counts them alike)
    """
    from rover_kinoplan.planning.shortcut import count_reversals
    return count_reversals(traj[:, 7] if len(traj) else np.zeros(0), rest_speed)


def run_task(task_id: str, budget_s: float, threads: int = 0,
             planner: dict | None = None) -> dict:
    """Plan one task and judge it.

    :param task_id: ``FAMILY-NN``
    :param budget_s: planning time limit [s]
    :param threads: ``planner.threads`` for this plan (0 = the planner's default)
    :param planner: ``planner.*`` overrides on top of the task's own (``bench suite --set``;
        ``threads`` above wins over one given here)
    :return: one result row: ``task``, ``family``, ``feasible`` (by construction),
        ``status``, ``error_code``, ``planning_time_s``, ``sim_steps``, ``path_length_m``,
        ``reversals``, ``rs_length_m`` (shortest Reeds–Shepp route, obstacle-blind; None for
        infeasible tasks), ``replay_ok`` (None unless SUCCESS: open-loop replay at the
        planning step with no constraint violated and ending within the goal tolerance),
        ``replay_violations`` (names), ``message``
    """
    from rover_kinoplan.bench.suite import make
    from rover_kinoplan.planning import Budget, Planner
    from rover_kinoplan.planning.ompl_adapter import reeds_shepp_path
    from rover_kinoplan.planning.warmup import warm_up
    from rover_kinoplan.replay import open_loop
    from rover_kinoplan.types import Pose2D

    global _WARM
    if not _WARM:                         # load the cached kernels before the clock runs
        warm_up()
        _WARM = True
    task = make(task_id)
    extra = dict(planner or {})
    if threads:
        extra['threads'] = int(threads)
    sc = task.scenario(extra or None)
    pc = sc.config.planner
    res = Planner(sc.terrain, sc.config).plan(sc.start, sc.goal,
                                              Budget(float(budget_s), pc.max_iterations))
    row = {'task': task.id, 'family': task.family, 'feasible': task.feasible,
           'status': res.status.value, 'error_code': int(res.error_code),
           'planning_time_s': round(res.stats.planning_time_s, 3),
           'sim_steps': int(res.stats.sim_steps),
           'path_length_m': round(res.path_length_m, 3) if res.success else None,
           'reversals': reversals(res.trajectory, pc.rest_speed) if res.success else None,
           'rs_length_m': None, 'replay_ok': None, 'replay_violations': [],
           'message': res.message}
    if task.feasible:
        # the same sampled shortest route the kinematic baseline (replay/baseline.py) drives
        q0 = (sc.start.x, sc.start.y, sc.start.theta)
        q1 = (sc.goal.x, sc.goal.y, sc.goal.theta)
        path = reeds_shepp_path(q0, q1, sc.config.rover.rho_min, 0.05)
        row['rs_length_m'] = round(float(np.hypot(*np.diff(path[:, :2], axis=0).T).sum()), 3)
    if res.success and len(res.trajectory) > 1:
        state, viols, _, _, _ = open_loop(sc, res.trajectory)
        x, y, _, yaw, _, _ = state.pose()
        end = Pose2D(x, y, yaw)
        reached = (end.distance(sc.goal) <= pc.goal_tolerance_xy
                   and end.yaw_error(sc.goal) <= pc.goal_tolerance_theta)
        row['replay_violations'] = sorted(viols)
        row['replay_ok'] = bool(reached and not viols)
    elif res.success:
        row['replay_ok'] = True          # start already within the goal tolerance
    return row


def run_suite(task_ids: Iterable[str], budget_s: float, jobs: int,
              on_done: Callable[[dict, int, int], None] | None = None,
              planner: dict | None = None) -> Iterator[dict]:
    """Run tasks ``jobs`` at a time; yield each row as it finishes.

    :param task_ids: ids to run
    :param budget_s: planning time limit per task [s]
    :param jobs: worker processes (≥ 1)
    :param on_done: called with (row, done, total) after each task (progress display)
    :param planner: ``planner.*`` overrides for every task (validated by the caller)
    :return: generator of :func:`run_task` rows, in completion order
    """
    from rover_kinoplan.planning.warmup import warm_up

    ids = list(task_ids)
    warm_up()                             # compile once here, so workers only load
    cores = os.cpu_count() or 1
    threads = max(1, cores // max(1, jobs))
    ctx = multiprocessing.get_context('spawn')
    with cf.ProcessPoolExecutor(max_workers=max(1, jobs), mp_context=ctx) as pool:
        futures = [pool.submit(run_task, tid, budget_s, threads, planner) for tid in ids]
        for done, fut in enumerate(cf.as_completed(futures), start=1):
            row = fut.result()
            if on_done is not None:
                on_done(row, done, len(ids))
            yield row


def summarize(rows: list[dict]) -> list[dict]:
    """Per-family summary of suite rows.

    :param rows: :func:`run_task` rows
    :return: one dict per family (suite order): ``family``, ``tasks``, ``feasible`` (count),
        ``planned_pct`` (SUCCESS among feasible tasks), ``replay_ok_pct`` (among successes),
        ``infeasible_208_pct`` (NO_VALID_PATH among infeasible tasks),
        ``median_planning_time_s``, ``median_sim_steps`` (over all tasks),
        ``median_length_ratio`` (path length / Reeds–Shepp length, successes),
        ``median_reversals`` (successes)
    """
    from rover_kinoplan.bench.suite import FAMILIES

    def pct(k, n):
        return round(100.0 * k / n, 1) if n else None

    def med(vals):
        vals = [v for v in vals if v is not None]
        return float(statistics.median(vals)) if vals else None

    out = []
    for fam in FAMILIES:
        rs = [r for r in rows if r['family'] == fam]
        if not rs:
            continue
        feas = [r for r in rs if r['feasible']]
        infeas = [r for r in rs if not r['feasible']]
        ok = [r for r in feas if r['status'] == 'SUCCESS']
        out.append({
            'family': fam, 'tasks': len(rs), 'feasible': len(feas),
            'planned_pct': pct(len(ok), len(feas)),
            'replay_ok_pct': pct(sum(bool(r['replay_ok']) for r in ok), len(ok)),
            'infeasible_208_pct': pct(sum(r['error_code'] == 208 for r in infeas), len(infeas)),
            'median_planning_time_s': med(r['planning_time_s'] for r in rs),
            'median_sim_steps': med(r['sim_steps'] for r in rs),
            'median_length_ratio': med(r['path_length_m'] / r['rs_length_m'] for r in ok
                                       if r['rs_length_m'] and math.isfinite(r['rs_length_m'])),
            'median_reversals': med(r['reversals'] for r in ok)})
    return out
