"""``rover-kinoplan bench planner``: the paper's Table 1 tasks, timed (docs/DESIGN.md §7, issue 4).

Each run plans one built-in scenario in a fresh subprocess (so the peak resident memory of
that run is measured with :mod:`resource`, and warm numba caches are the only thing shared),
then times one re-simulation of the final trajectory (open-loop, constraints checked) for
the search-overhead factor.  Reported per scenario: medians over the runs of the planning
time and the Table 1 counts, the success count, simulated steps per second inside the
planner, search overhead = planning time ÷ time to simulate the final trajectory once, peak
RSS, the paper's run time with the speed-up over it, and the smoothness of the planned wheel
torques (:func:`rover_kinoplan.results.torque_smoothness`: ``torque_tv_max`` [N·m/s],
``lr_hf_corr_min`` [-], ``lr_swing_rate_max`` [1/min]).
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys

DEFAULT_CASES = ('fig5_slippery', 'fig6_large_slippery', 'fig7_obstacles')
DEFAULT_RUNS = 3
#: planning budget per run [s]: generous, so the benchmark measures the time to a solution
BENCH_TIME_LIMIT = 120.0
#: the paper's Table 1 run times [s] (83, 152 and 53 minutes)
PAPER_TIME_S = {'fig5_slippery': 83 * 60.0, 'fig6_large_slippery': 152 * 60.0,
                'fig7_obstacles': 53 * 60.0}
#: the paper's Table 1 counts (processed, on Γ, not reached)
PAPER_TABLE1 = {'fig5_slippery': (72, 26, 17), 'fig6_large_slippery': (121, 23, 38),
                'fig7_obstacles': (65, 44, 11)}

_RUN_SCRIPT = r'''
import dataclasses, json, resource, sys, time
from rover_kinoplan.scenario import load_scenario
from rover_kinoplan.planning import Budget, Planner
from rover_kinoplan import physics
from rover_kinoplan.results import torque_smoothness
sc = load_scenario(sys.argv[1])
budget = Budget.from_config(sc.config.planner)
if sys.argv[2] != 'none':
    budget = dataclasses.replace(budget, time_limit_s=float(sys.argv[2]))
pl = Planner(sc.terrain, sc.config)
res = pl.plan(sc.start, sc.goal, budget)
sim_s = 0.0
if len(res.trajectory) > 1:
    s = physics.init(pl.model, pl.packed, sc.start)
    t0 = time.perf_counter()
    physics.rollout(pl.model, pl.packed, s, res.trajectory[:-1, 9:15], check=True, record=False,
                    stop=False)
    sim_s = time.perf_counter() - t0
st = res.stats
sm = torque_smoothness(res.trajectory)
print(json.dumps({'status': res.status.value, 'planning_time_s': st.planning_time_s,
                  'trajectory_duration_s': res.duration_s, 'path_length_m': res.path_length_m,
                  'subgoals_processed': st.subgoals_processed,
                  'subgoals_on_path': st.subgoals_on_path,
                  'subgoals_not_reached': st.subgoals_not_reached,
                  'cells_expanded': st.cells_expanded, 'sim_steps': st.sim_steps,
                  'replay_sim_s': sim_s, 'torque_tv_max': sm['torque_tv_max'],
                  'lr_hf_corr_min': sm['lr_hf_corr_min'],
                  'lr_swing_rate_max': sm['lr_swing_rate_max'],
                  'peak_rss_mb': resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}))
'''


def _one(name: str, time_limit: float | None) -> dict:
    env = dict(os.environ)
    out = subprocess.run([sys.executable, '-c', _RUN_SCRIPT, name,
                          'none' if time_limit is None else repr(time_limit)],
                         capture_output=True, text=True, env=env, timeout=3600)
    if out.returncode != 0:
        raise RuntimeError(f'bench planner {name}: run failed: {out.stderr.strip()[-300:]}')
    return json.loads(out.stdout.strip().splitlines()[-1])


def run(runs: int | None = None, cases=None, log=print, time_limit: float | None = None):
    """Yield one result dict per scenario (keys of docs/DESIGN.md §7 plus extras).

    :param runs: runs per scenario (default 3; the median is reported)
    :param cases: scenario names (default fig5_slippery, fig6_large_slippery, fig7_obstacles)
    :param log: progress sink (one line per run)
    :param time_limit: planning budget per run [s] (default :data:`BENCH_TIME_LIMIT`)
    :return: generator of dicts
    """
    runs = DEFAULT_RUNS if runs is None else max(1, int(runs))
    time_limit = BENCH_TIME_LIMIT if time_limit is None else time_limit
    for name in (cases or DEFAULT_CASES):
        rows = []
        for k in range(runs):
            r = _one(name, time_limit)
            log(f'bench planner {name} run {k + 1}/{runs}: {r["status"]} in '
                f'{r["planning_time_s"]:.2f} s')
            rows.append(r)

        def med(key):
            return float(statistics.median(r[key] for r in rows))

        ok = [r for r in rows if r['status'] == 'SUCCESS']
        plan_t = med('planning_time_s')
        steps = sum(r['sim_steps'] for r in rows)
        total_t = sum(r['planning_time_s'] for r in rows)
        over = [r['planning_time_s'] / r['replay_sim_s'] for r in ok if r['replay_sim_s'] > 0]
        paper = PAPER_TIME_S.get(name)
        row = {'bench': 'planner', 'scenario': name, 'runs': runs, 'success': len(ok),
               'planning_time_s': plan_t,
               'trajectory_duration_s': float(statistics.median(
                   r['trajectory_duration_s'] for r in ok)) if ok else 0.0,
               'path_length_m': float(statistics.median(
                   r['path_length_m'] for r in ok)) if ok else 0.0,
               'subgoals_processed': med('subgoals_processed'),
               'subgoals_on_path': med('subgoals_on_path'),
               'subgoals_not_reached': med('subgoals_not_reached'),
               'cells_expanded': med('cells_expanded'),
               'sim_steps_per_s': steps / total_t if total_t > 0 else 0.0,
               'search_overhead': float(statistics.median(over)) if over else None,
               'peak_rss_mb': max(r['peak_rss_mb'] for r in rows),
               # wheel-torque smoothness of the plan (results.torque_smoothness): max over
               # wheels of the total variation rate [N·m/s], and the most negative left/right
               # correlation of the torque content faster than 1 s (−1 = antiphase chatter)
               'torque_tv_max': float(statistics.median(
                   r['torque_tv_max'] for r in ok)) if ok else None,
               'lr_hf_corr_min': float(statistics.median(
                   r['lr_hf_corr_min'] for r in ok)) if ok else None,
               # back-and-forth left/right swings of ≥ 1 N·m within 1 s, per minute (the
               # antiphase oscillation itself; a skid-steered turn in and out is not one)
               'lr_swing_rate_max': float(statistics.median(
                   r['lr_swing_rate_max'] for r in ok)) if ok else None,
               'paper_time_s': paper,
               # the speed-up only means something when the task was solved
               'speedup_vs_paper': paper / plan_t if paper and plan_t > 0 and ok else None}
        if name in PAPER_TABLE1:
            row['paper_table1'] = list(PAPER_TABLE1[name])
        yield row
