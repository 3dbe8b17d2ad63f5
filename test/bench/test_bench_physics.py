"""``bench physics`` row format (docs/DESIGN.md §7): the ``rigid_flat`` row with its MuJoCo
columns, one run. Structure and columns only; no timing asserts."""

import pytest

from rover_kinoplan.bench import mujoco_twin
from rover_kinoplan.bench import physics as bench
from rover_kinoplan.errors import KinoplanError

#: the keys every bench physics row has (docs/DESIGN.md §7)
KEYS = ['bench', 'case', 'steps_per_s', 'real_time_factor', 'cold_start_s', 'warm_start_s',
        'state_bytes', 'scenario', 'runs', 'sim_seconds']
MUJOCO_KEYS = ['grid_resolution_m', 'mujoco_steps_per_s', 'ratio_to_mujoco', 'mujoco_version']


@pytest.fixture
def no_fresh_processes(monkeypatch):
    """Skip the cold/warm start measurement (a fresh process compiling into an empty cache)."""
    monkeypatch.setattr(bench, 'start_times', lambda: (0.0, 0.0))


def test_rigid_flat_row_has_the_design_keys_and_the_mujoco_columns(no_fresh_processes):
    logs = []
    rows = list(bench.run(runs=1, cases=['rigid_flat'], log=logs.append))
    assert len(rows) == 1
    row = rows[0]
    assert list(row) == KEYS + MUJOCO_KEYS
    assert row['bench'] == 'physics' and row['case'] == 'rigid_flat' and row['runs'] == 1
    assert row['scenario'] is None and row['grid_resolution_m'] == 0.1
    assert row['sim_seconds'] == bench.SIM_SECONDS
    assert row['steps_per_s'] > 0 and row['mujoco_steps_per_s'] > 0
    assert row['ratio_to_mujoco'] == pytest.approx(
        row['steps_per_s'] / row['mujoco_steps_per_s'], rel=1e-2)
    assert row['mujoco_version'] == mujoco_twin.mujoco_version()
    assert sum('MuJoCo twin run' in m for m in logs) == 1


def test_rigid_flat_without_mujoco_still_measures_ours(no_fresh_processes, monkeypatch):
    import sys
    monkeypatch.setitem(sys.modules, 'mujoco', None)         # import mujoco -> ImportError
    logs = []
    row = next(bench.run(runs=1, cases=['rigid_flat'], log=logs.append))
    assert row['steps_per_s'] > 0
    assert all(row[k] is None for k in ('mujoco_steps_per_s', 'ratio_to_mujoco',
                                        'mujoco_version'))
    assert any('no MuJoCo comparison' in m for m in logs)


def test_scenario_rows_keep_their_columns(no_fresh_processes):
    row = next(bench.run(runs=1, cases=['slippery'], log=lambda m: None))
    assert list(row) == KEYS and row['scenario'] == 'fig5_slippery'


def test_unknown_case_names_the_known_ones():
    with pytest.raises(KinoplanError, match='rigid_flat'):
        list(bench.run(runs=1, cases=['nope']))
