"""``plan`` / ``replay`` command line: files, formats, exit codes."""

import csv
import json

import numpy as np
import pytest
import yaml

from rover_kinoplan.cli import main
from rover_kinoplan.results import RESULT_KEYS, read_trajectory_csv
from rover_kinoplan.types import TRAJECTORY_COLUMNS
from rover_kinoplan.errors import KinoplanError


@pytest.fixture(scope='module')
def planned(tiny_scenario, tmp_path_factory):
    out = tmp_path_factory.mktemp('plan')
    rc = main(['plan', str(tiny_scenario), '--out', str(out), '--time-limit', '30'])
    return rc, out


def test_plan_writes_the_three_files(planned, capsys):
    rc, out = planned
    assert rc == 0
    res = json.loads((out / 'result.json').read_text())
    assert tuple(res) == RESULT_KEYS + ('compile_time_s',)      # plan adds the compile time
    assert res['compile_time_s'] >= 0
    assert res['status'] == 'SUCCESS' and res['error_code'] == 0 and res['goal_reached']
    assert set(res['final_pose']) == {'x', 'y', 'theta'}
    assert set(res['stats']) == {'subgoals_processed', 'subgoals_on_path',
                                 'subgoals_not_reached', 'cells_expanded', 'sim_steps',
                                 'shortcuts_tried', 'shortcuts_taken'}
    with open(out / 'trajectory.csv') as f:
        rows = list(csv.reader(f))
    assert tuple(rows[0]) == TRAJECTORY_COLUMNS
    data = np.array(rows[1:], dtype=float)
    assert data.shape[1] == 15
    assert res['trajectory_duration_s'] == pytest.approx(data[-1, 0])
    assert np.allclose(np.diff(data[:, 0]), 0.01, atol=1e-9)      # one row per control tick
    assert (out / 'plan.png').stat().st_size > 10_000


def test_replay_reaches_the_goal_and_reports_json(planned, tiny_scenario, capsys):
    _, out = planned
    capsys.readouterr()
    rc = main(['replay', str(tiny_scenario), str(out / 'trajectory.csv')])
    rep = json.loads(capsys.readouterr().out)
    assert rc == 0 and rep['goal_reached'] and rep['violations'] == []
    assert rep['final_pose_error']['xy'] <= 0.5 and set(rep['final_pose_error']) == {'xy',
                                                                                      'theta'}
    rc = main(['replay', str(tiny_scenario), str(out / 'trajectory.csv'), '--dt-scale', '0.5'])
    rep = json.loads(capsys.readouterr().out)
    # a halved physics step re-simulates the same torques: close to the plan, not identical
    assert rep['final_pose_error']['xy'] <= 1.0 and rep['final_pose_error']['xy'] > 1e-6
    assert rep['dt'] == 0.0005 and rc == (0 if rep['goal_reached'] and not rep['violations']
                                          else 1)


def test_windowed_replay(planned, tiny_scenario, capsys):
    """--window: at the planned step every window restarts from the same state, so it is the
    plain replay exactly; at δt/2 each 1 s window starts from the δt state."""
    _, out = planned
    traj = str(out / 'trajectory.csv')
    capsys.readouterr()
    assert main(['replay', str(tiny_scenario), traj]) == 0
    plain = json.loads(capsys.readouterr().out)
    rc = main(['replay', str(tiny_scenario), traj, '--window', '1'])
    rep = json.loads(capsys.readouterr().out)
    assert rc == 0 and rep['mode'] == 'windowed'
    assert rep['final_pose'] == plain['final_pose'] and rep['violations'] == []
    n = len(read_trajectory_csv(traj)) - 1
    win = rep['windows']
    assert win == {'window_s': 1.0, 'count': -(-n // 100), 'violating': [],
                   'peak_over_limit': plain['peak_over_limit'],
                   'reference_peak_over_limit': plain['peak_over_limit'],
                   'worst_drift_m': 0.0}
    assert rep['peak_over_limit'] == plain['peak_over_limit']
    assert 0.0 < max(plain['peak_over_limit'].values()) <= 1.0
    rc = main(['replay', str(tiny_scenario), traj, '--window', '0.5', '--dt-scale', '0.5'])
    rep = json.loads(capsys.readouterr().out)
    win = rep['windows']
    assert win['count'] == -(-n // 50) and rep['dt'] == 0.0005
    # within half a second the two steps stay close, but not identical
    assert 1e-9 < win['worst_drift_m'] < 0.05
    assert win['reference_peak_over_limit'] == plain['peak_over_limit']
    for name in ('slip_long', 'slip_lat'):      # tick-mean peaks are what the bounds judge
        over = win['peak_over_limit'][name] > 1.0
        assert over == any(v['name'] == name for v in rep['violations'])
    assert rc == (0 if rep['goal_reached'] and not rep['violations'] else 1)
    for bad in (['--window', '0'], ['--window', 'nan'], ['--window', '1', '--closed-loop']):
        assert main(['replay', str(tiny_scenario), traj, *bad]) == 1
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and 'window' in err[0]


def test_replay_of_a_truncated_trajectory_misses_the_goal(planned, tiny_scenario, tmp_path,
                                                          capsys):
    _, out = planned
    lines = (out / 'trajectory.csv').read_text().splitlines()
    (tmp_path / 'short.csv').write_text('\n'.join(lines[:60]) + '\n')
    capsys.readouterr()
    rc = main(['replay', str(tiny_scenario), str(tmp_path / 'short.csv')])
    rep = json.loads(capsys.readouterr().out)
    assert rc == 1 and not rep['goal_reached'] and rep['final_pose_error']['xy'] > 1.0


def test_bad_inputs_exit_1_with_one_line(tiny_scenario, tmp_path, capsys):
    assert main(['plan', str(tmp_path / 'missing.yaml'), '--out', str(tmp_path)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'error' in err[0]
    spec = yaml.safe_load(tiny_scenario.read_text())
    spec['goal'] = {'x': 50.0, 'y': 3.0, 'theta': 0.0}
    spec['terrain']['elevation'] = str(tiny_scenario.parent / 'elev.npy')
    bad = tmp_path / 'bad.yaml'
    bad.write_text(yaml.safe_dump(spec))
    capsys.readouterr()
    assert main(['plan', str(bad), '--out', str(tmp_path / 'o')]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'outside' in err[0]
    assert main(['replay', str(tiny_scenario), str(tmp_path / 'nope.csv')]) == 1
    (tmp_path / 'hdr.csv').write_text('a,b\n1,2\n')
    with pytest.raises(KinoplanError):
        read_trajectory_csv(tmp_path / 'hdr.csv')


def test_no_plan_exits_2(tiny_scenario, tmp_path, capsys):
    spec = yaml.safe_load(tiny_scenario.read_text())
    spec['terrain']['elevation'] = str(tiny_scenario.parent / 'elev.npy')
    spec['goal'] = {'x': 7.0, 'y': 3.0, 'theta': 3.1}
    p = tmp_path / 'turn.yaml'
    p.write_text(yaml.safe_dump(spec))
    rc = main(['plan', str(p), '--out', str(tmp_path / 'o'), '--time-limit', '0.5',
               '--no-png'])
    assert rc == 2
    res = json.loads((tmp_path / 'o' / 'result.json').read_text())
    assert res['status'] in ('TIMEOUT', 'NO_VALID_PATH') and not res['goal_reached']


def test_peak_ratios_are_largest_values_over_the_bounds():
    from rover_kinoplan.config import KinoplanConfig
    from rover_kinoplan.replay import peak_ratios
    cfg = KinoplanConfig()
    rv, ph = cfg.rover, cfg.physics
    yaw_limit = rv.yaw_rate_max * (1.0 + ph.speed_tolerance / rv.v_max)
    out = peak_ratios(cfg, {'tick_mean_long': 0.3 * ph.slip_long_max, 'tick_mean_lat':
                            1.2 * ph.slip_lat_max, 'per_step_long': 9.0},
                      np.array([0.0, -0.5 * yaw_limit, 0.25 * yaw_limit]))
    assert out == pytest.approx({'slip_long': 0.3, 'slip_lat': 1.2, 'yaw_rate': 0.5},
                                rel=1e-12)
    assert peak_ratios(cfg, {}, np.zeros(0)) == {'slip_long': 0.0, 'slip_lat': 0.0,
                                                 'yaw_rate': 0.0}


def test_seed_is_still_accepted_but_hidden_and_has_no_effect(planned, tiny_scenario, tmp_path,
                                                             capsys):
    _, out = planned
    capsys.readouterr()
    rc = main(['plan', str(tiny_scenario), '--out', str(tmp_path), '--time-limit', '30',
               '--seed', '7', '--no-png'])
    err = capsys.readouterr().err.splitlines()
    assert rc == 0
    assert [line for line in err if '--seed' in line] == [
        'rover-kinoplan plan: --seed has no effect (planning is deterministic)']
    assert (tmp_path / 'trajectory.csv').read_text() == (out / 'trajectory.csv').read_text()
    with pytest.raises(SystemExit):
        main(['plan', '--help'])
    assert '--seed' not in capsys.readouterr().out
