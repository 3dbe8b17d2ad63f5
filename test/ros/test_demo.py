"""``python -m rover_kinoplan.demo`` against the installed package (what ``make demo`` runs)."""

import json
import subprocess
import sys

import pytest

# generous: a cold kernel compile of the installed copy takes minutes on a loaded machine
pytestmark = pytest.mark.timeout(900)
KEYS = {'status', 'error_code', 'error_msg', 'planning_time_s', 'trajectory_duration_s',
        'path_length_m', 'goal_reached', 'final_pose', 'stats'}
STATS = {'subgoals_processed', 'subgoals_on_path', 'subgoals_not_reached', 'cells_expanded',
         'sim_steps'}


def _run_demo(args, timeout, env=None) -> subprocess.CompletedProcess:
    """``python -m rover_kinoplan.demo ARGS`` in its own process group.

    On a timeout the whole group is stopped (SIGINT, SIGKILL after 10 s): ``subprocess.run``
    would kill only the demo, and the node it started would stay running on its domain.
    """
    import os
    import signal
    proc = subprocess.Popen([sys.executable, '-m', 'rover_kinoplan.demo', *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env, start_new_session=True)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            out, err = proc.communicate(timeout=10.0)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            out, err = proc.communicate()
        raise AssertionError(f'the demo ran past {timeout} s:\n{out}\n{err}') from None
    finally:
        try:                 # anything of the group still running (the node): gone
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


def _node_log(out) -> str:
    log = out / 'node.log'
    return log.read_text()[-4000:] if log.is_file() else '(no node.log)'


def test_demo_writes_result_and_picture_and_stops_node(installed_prefix, tmp_path):
    out = tmp_path / 'demo'
    # the demo's own --timeout ends a wait for the node well before the subprocess limit, so a
    # node that never answers fails with the demo's error line and the node's log
    p = _run_demo(['--out', str(out), '--prefix', str(installed_prefix['prefix']),
                   '--time-limit', '3', '--timeout', '500'], 700)
    assert p.returncode in (0, 2), p.stdout + p.stderr + '\nnode.log:\n' + _node_log(out)
    data = json.loads((out / 'result.json').read_text())
    assert set(data) == KEYS and set(data['stats']) == STATS
    assert data['error_code'] in (0, 207)
    assert (p.returncode == 0) == (data['error_code'] == 0)
    assert (out / 'plan.png').stat().st_size > 10_000
    assert 'stopped by SIGINT, exit code 0' in p.stdout
    assert 'Traceback' not in (out / 'node.log').read_text()


def test_demo_without_install_fails_with_one_line(tmp_path):
    p = _run_demo(['--out', str(tmp_path / 'o'), '--prefix', str(tmp_path / 'none')], 120)
    assert p.returncode == 1
    assert p.stderr.count('\n') == 1 and 'not found' in p.stderr


def test_demo_refuses_an_answer_from_a_node_it_did_not_start(installed_prefix, domain_id,
                                                             node_process, tmp_path):
    # item 16: a node left running on the domain (as a failed test once left one) must not
    # answer for the demo's own node
    import os
    import pathlib
    import time
    env = dict(installed_prefix['env'], ROS_DOMAIN_ID=str(domain_id),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    env.pop('ROS_LOCALHOST_ONLY', None)
    slow = pathlib.Path(__file__).resolve().parent / 'slow_node.py'
    other = node_process([sys.executable, str(slow), '--ros-args', '-p',
                          'node.default_scenario:=fig5_slippery'], env, name='other')
    end = time.monotonic() + 120.0
    while 'ready:' not in other.log_path.read_text():
        assert other.poll() is None and time.monotonic() < end, other.log_path.read_text()
        time.sleep(0.1)
    out = tmp_path / 'demo'
    p = _run_demo(['--out', str(out), '--prefix', str(installed_prefix['prefix']),
                   '--time-limit', '3', '--timeout', '500', '--domain-id', str(domain_id)],
                  700, env=dict(os.environ, ROS_DOMAIN_ID=str(domain_id)))
    assert p.returncode == 1, p.stdout + p.stderr
    assert p.stderr.count('\n') == 1, p.stderr
    assert 'not only the one started here' in p.stderr, p.stderr
    # normally the other node is heard first (it runs already) and named by its pid
    print(p.stderr)
    assert not (out / 'result.json').exists()
    assert other.poll() is None          # the other node was left alone
