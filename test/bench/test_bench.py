"""``bench planner`` row format (docs/DESIGN.md §7) on a tiny scenario, one run; bench replay."""

import numpy as np
import pytest

from rover_kinoplan.bench import planner as bench
from rover_kinoplan.bench import replay as rbench

KEYS = {'bench', 'scenario', 'runs', 'success', 'planning_time_s', 'trajectory_duration_s',
        'subgoals_processed', 'subgoals_on_path', 'subgoals_not_reached', 'sim_steps_per_s',
        'search_overhead', 'peak_rss_mb'}


def test_bench_row_has_the_design_keys(tiny_scenario):
    logs = []
    rows = list(bench.run(runs=1, cases=[str(tiny_scenario)], log=logs.append,
                          time_limit=30.0))
    assert len(rows) == 1 and len(logs) == 1
    row = rows[0]
    assert KEYS <= set(row)
    assert row['bench'] == 'planner' and row['runs'] == 1 and row['success'] == 1
    assert row['sim_steps_per_s'] > 1000 and row['search_overhead'] >= 1.0
    assert 10 < row['peak_rss_mb'] < 4096
    assert row['speedup_vs_paper'] is None        # not one of the paper's tasks


def test_replay_gap_helpers_exact():
    a = np.zeros((5, 15))
    b = np.zeros((6, 15))
    b[:5, 1] = [0.0, 0.003, 0.0, 0.03, 0.5]
    b[:5, 2] = [0.0, 0.004, 0.0, 0.04, 0.0]
    gap = rbench.xy_gap(a, b)
    assert gap.shape == (5,) and gap == pytest.approx([0.0, 0.005, 0.0, 0.05, 0.5], abs=1e-15)
    assert rbench.first_time_over(gap, 0.01, 0.01) == pytest.approx(0.03)
    assert rbench.first_time_over(gap, 0.01, 1.0) is None
    # 5 rows of 1 s: the 2 s checkpoint, then the last row (4 s); 5 s and later not reached
    assert rbench.at_checkpoints(gap, 1.0) == {'2': 0.0, '4.0': 0.5}


def test_replay_bench_row_on_tiny_scenario(tiny_scenario):
    logs = []
    rows = list(rbench.run(cases=[str(tiny_scenario)], log=logs.append))
    assert len(rows) == 1 and len(logs) == 2
    row = rows[0]
    assert row['bench'] == 'replay' and row['plan_status'] == 'SUCCESS'
    assert row['goal_reached_dt_x1'] is True and row['final_error_m_dt_x1'] < 0.5
    assert 0.0 < max(row['peak_over_limit_dt_x1'].values()) <= 1.0
    closed = row['closed_loop_dt_x0.5']
    assert closed['goal_reached'] is True and closed['final_error_m'] < 0.5
    peak = closed['peak_over_limit']
    for name in ('slip_long', 'slip_lat'):
        assert (peak[name] > 1.0) == (name in closed['violations'])
    # the yaw rate is sampled once per tick, the bound is checked every step
    assert peak['yaw_rate'] <= 1.0 or 'yaw_rate' in closed['violations']
    win = row['windows_dt_x0.5']
    assert win['window_s'] == 1.0 and win['count'] >= 1 and win['worst_drift_m'] > 0.0
    assert bool(win['violating']) == bool(win['violations'])
    assert set(win['peak_over_limit']) == {'slip_long', 'slip_lat', 'yaw_rate'}
    assert max(win['reference_peak_over_limit'].values()) <= 1.0   # the plan itself holds
    for key in ('t_1cm_dt_eighth_s', 't_1cm_perturbed_dt_x0.25_s',
                't_1cm_perturbed_dt_x0.125_s'):
        assert row[key] is None or 0.0 <= row[key] <= row['trajectory_duration_s']
    for key in ('dt_half', 'dt_quarter', 'perturbed'):
        gaps = row[f'{key}_gap_m']
        assert gaps and all(v >= 0.0 for v in gaps.values())
        # the last entry is the end of the trajectory
        assert float(list(gaps)[-1]) == pytest.approx(row['trajectory_duration_s'], abs=0.06)


def test_perturbed_replay_starts_exactly_one_micrometre_apart(tiny_scenario):
    from rover_kinoplan.scenario import load_scenario
    sc = load_scenario(tiny_scenario)
    traj = np.zeros((51, 15))
    traj[:, 9:15] = 4.0                         # 0.5 s straight, equal torques
    a = rbench.open_loop_log(sc, traj)
    b = rbench.open_loop_log(sc, traj, shift_x=rbench.PERTURBATION_M)
    assert len(a) == len(b) == 51
    gap = rbench.xy_gap(a, b)
    assert gap[0] == pytest.approx(1e-6, abs=1e-12)
    assert b[0, 1] - a[0, 1] == pytest.approx(1e-6, abs=1e-12) and b[0, 2] == a[0, 2]
    # on flat ground, straight and for half a second, the shift neither vanishes nor explodes
    assert 1e-7 < gap[-1] < 1e-4
