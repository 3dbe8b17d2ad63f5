"""``bench planner`` row format (DESIGN §7) on a tiny scenario, one run."""

from rover_kinoplan.bench import planner as bench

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
