"""``rover-kinoplan verify`` on the command line: files, the shipped law, bad input."""

import json

import pytest

from rover_kinoplan.cli import main
from rover_kinoplan.config.tracking import LAW_PARAMETERS
from rover_kinoplan.scenario import load_scenario


@pytest.fixture(scope='module')
def plan_dir(tiny_scenario, tmp_path_factory):
    d = tmp_path_factory.mktemp('plan')
    assert main(['plan', str(tiny_scenario), '--out', str(d), '--no-png']) == 0
    return d


def test_result_json_ships_the_configs_tracking_law(tiny_scenario, plan_dir):
    law = json.loads((plan_dir / 'result.json').read_text())['tracking_law']
    pc = load_scenario(tiny_scenario).config.planner
    assert law['name'] == 'kanayama_pi_v4' and 'DESIGN.md' in law['equations']
    assert list(law['gains']) == [p[0] for p in LAW_PARAMETERS]
    for key in ('track_gain_x', 'track_gain_y', 'track_gain_theta', 'speed_gain',
                'speed_gain_i', 'yaw_gain', 'yaw_gain_i', 'integral_leak_time'):
        assert law['gains'][key]['value'] == getattr(pc, key)
    assert law['gains']['track_gain_y']['unit'] == '1/m^2'


def test_verify_writes_its_files(tiny_scenario, plan_dir, capsys):
    rc = main(['verify', str(tiny_scenario), str(plan_dir), '--trials', '2', '--jobs', '1'])
    out = json.loads(capsys.readouterr().out)
    rep = json.loads((plan_dir / 'verify.json').read_text())
    assert (plan_dir / 'verify.png').stat().st_size > 0
    assert rep['summary']['trials'] == 2 == out['trials'] and len(rep['trials']) == 2
    for k in ('success_rate', 'hard_violation_rate', 'soft_peak_ratio', 'tracking_error'):
        assert k in rep['summary']
    assert rc == (0 if rep['summary']['success_rate'] == 1.0 else 3)
    assert rep['tracking_law'] == json.loads((plan_dir / 'result.json').read_text())[
        'tracking_law']


def _copy(src, dst, skip=()):
    dst.mkdir(exist_ok=True)
    for name in ('result.json', 'trajectory.csv'):
        if name not in skip:
            (dst / name).write_bytes((src / name).read_bytes())
    return dst


@pytest.mark.parametrize('case', ['no_dir', 'no_csv', 'no_result', 'columns', 'no_law',
                                  'other_start', 'trials0', 'trials_neg', 'jobs0'])
def test_bad_input_is_one_line_and_exit_1(case, tiny_scenario, plan_dir, tmp_path, capsys):
    scn, d, extra = str(tiny_scenario), tmp_path / 'p', []
    if case == 'no_dir':
        d = tmp_path / 'nowhere'
    elif case == 'no_csv':
        _copy(plan_dir, d, skip=('trajectory.csv',))
    elif case == 'no_result':
        _copy(plan_dir, d, skip=('result.json',))
    elif case == 'columns':
        _copy(plan_dir, d)
        lines = (d / 'trajectory.csv').read_text().splitlines()
        (d / 'trajectory.csv').write_text('\n'.join([lines[0].replace('yaw', 'heading')]
                                                    + lines[1:]) + '\n')
    elif case == 'no_law':
        _copy(plan_dir, d)
        res = json.loads((d / 'result.json').read_text())
        del res['tracking_law']
        (d / 'result.json').write_text(json.dumps(res))
    elif case == 'other_start':
        _copy(plan_dir, d)
        lines = (d / 'trajectory.csv').read_text().splitlines()
        row = lines[1].split(',')
        row[1] = repr(float(row[1]) + 0.05)
        (d / 'trajectory.csv').write_text('\n'.join([lines[0], ','.join(row)] + lines[2:])
                                          + '\n')
    else:
        _copy(plan_dir, d)
        extra = {'trials0': ['--trials', '0'], 'trials_neg': ['--trials', '-3'],
                 'jobs0': ['--jobs', '0']}[case]
    rc = main(['verify', scn, str(d), '--jobs', '1', *extra] if case != 'jobs0'
              else ['verify', scn, str(d), *extra])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 1
    assert len(err) == 1 and err[0].startswith('rover-kinoplan verify: error: '), err
    expect = {'no_dir': 'does not exist', 'no_csv': 'trajectory.csv', 'no_result': 'result.json',
              'columns': 'header', 'no_law': 'tracking_law', 'other_start': 'settled start',
              'trials0': '--trials', 'trials_neg': '--trials', 'jobs0': '--jobs'}[case]
    assert expect in err[0]


def test_progress_counts_the_sweep_points_apart_from_the_trials(capsys):
    from rover_kinoplan.cli.verify import _Progress
    p = _Progress(2)
    for i, outcome in ((0, 'success'), (1, 'hard_violation'), (0, 'success'), (3, 'crashed')):
        rec = {'index': i, 'outcome': outcome}
        if outcome == 'crashed':
            rec['error'] = 'ValueError: x'
        p(rec)
    p.close()
    lines = capsys.readouterr().err.splitlines()
    assert [ln.split(' [')[0] for ln in lines] == [
        'verify: trial 0 success', 'verify: trial 1 hard_violation',
        'verify: sweep trial 0 success', 'verify: sweep trial 3 crashed (ValueError: x)']
    assert lines[1].split(' [')[1].startswith('2/2,')
    assert lines[2].split(' [')[1].startswith('1,') and lines[3].split(' [')[1].startswith('2,')
