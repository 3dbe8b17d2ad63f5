"""Issue 15 item 15: the installed ``planner_node`` starts and stops quietly.

SIGINT at any moment of start-up from the entry script on (while it still imports rclpy/numba, during rclpy.init,
during the warm-up) exits 0 without a traceback; a normal SIGINT shutdown, also one during a
plan, never prints "Failed to publish log message to rosout" (the context was shut down before
the node); start-up errors go through the logger; every result is logged at INFO.
"""

import signal
import subprocess
import sys
import time

import pytest

from test.ros.harness import pose, request
from test.ros.test_blackbox import HERE, Client, _env

pytestmark = pytest.mark.timeout(400)
ROSOUT_ERROR = 'Failed to publish log message'


def _finish(proc, timeout=60.0):
    """SIGINT, then wait; kill whatever is left (the caller's ``finally``)."""
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=timeout)
    return proc.returncode, out, err


def _kill(proc):
    if proc.poll() is None:
        proc.kill()
        proc.communicate(timeout=30.0)


def _wait_past_interpreter_start(proc, timeout=120.0):
    """Wait until the entry script runs: its first import loads numpy's extension module.

    Why: a SIGINT while CPython itself still starts (importing ``site`` and the ``.pth``
    files) is a "Fatal Python error: init_import_site" before any line of ours runs; on a
    loaded machine 0.2 s after ``Popen`` can be that early. The delays count from here.
    """
    maps = f'/proc/{proc.pid}/maps'
    end = time.monotonic() + timeout
    while time.monotonic() < end and proc.poll() is None:
        try:
            with open(maps) as f:
                if '_multiarray_umath' in f.read():
                    return
        except OSError:
            pass
        time.sleep(0.005)


@pytest.mark.parametrize('delay', [0.2, 0.5, 1.0, 1.5, 3.0])
def test_sigint_during_start_up_exits_0_without_traceback(installed_prefix, domain_id, delay):
    proc = subprocess.Popen([str(installed_prefix['planner_node'])],
                            env=_env(installed_prefix, domain_id), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        _wait_past_interpreter_start(proc)
        time.sleep(delay)            # the stimulus: SIGINT this soon after the start
        rc, out, err = _finish(proc)
    finally:
        _kill(proc)
    both = out + err
    assert rc == 0, both
    assert 'Traceback' not in both and 'KeyboardInterrupt' not in both, both
    assert ROSOUT_ERROR not in both, both


def test_normal_sigint_shutdown_is_quiet_and_results_are_logged(installed_prefix, domain_id):
    proc = subprocess.Popen([str(installed_prefix['planner_node'])],
                            env=_env(installed_prefix, domain_id), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        c = Client(domain_id)
        try:
            c.ready(proc)
            bad = request(pose(1.5, 3.0, frame='odom'), pose(3.5, 3.0))
            fut = c.cli.call_async(bad)
            c.wait(fut.done, 60.0, 'answer to the bad request', proc)
            res = c.result_for(bad, 30.0, proc)
            assert res['error_code'] == 202
        finally:
            c.close()
        rc, out, err = _finish(proc)
    finally:
        _kill(proc)
    both = out + err
    assert rc == 0, both
    assert 'Traceback' not in both and ROSOUT_ERROR not in both, both
    # item 3: every result logged at INFO with code, planning time, duration and length
    line = next(ln for ln in both.splitlines() if f'goal stamp {res["goal_stamp"]}' in ln)
    assert '[INFO]' in line and 'error_code 202' in line, line
    assert 'planning time' in line and 'trajectory' in line and ' m: ' in line, line


def test_sigint_during_a_plan_is_quiet(installed_prefix, domain_id):
    # the cancelled plan reports (and logs) its 253 while the node winds down
    proc = subprocess.Popen([sys.executable, str(HERE / 'slow_node.py')],
                            env=_env(installed_prefix, domain_id), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        c = Client(domain_id)
        try:
            c.ready(proc)
            req = request(pose(3.0, 10.0), pose(17.0, 10.0))
            c.cli.call_async(req)
            c.wait(lambda: len(c.progress) >= 2, 60.0, 'slow plan progress', proc)
        finally:
            c.close()
        rc, out, err = _finish(proc)
    finally:
        _kill(proc)
    both = out + err
    assert rc == 0, both
    assert 'Traceback' not in both and ROSOUT_ERROR not in both, both
    assert 'error_code 253' in both, both


def test_bad_parameter_is_logged_not_printed(installed_prefix, domain_id):
    proc = subprocess.run([str(installed_prefix['planner_node']), '--ros-args', '-p',
                           'rover.u_max:=-1.0'], env=_env(installed_prefix, domain_id),
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1
    line = next(ln for ln in proc.stderr.splitlines() if 'rover.u_max' in ln)
    assert line.startswith('[ERROR]') and '[planner_node]' in line, proc.stderr
    assert 'Traceback' not in proc.stderr + proc.stdout
    assert ROSOUT_ERROR not in proc.stderr + proc.stdout


def test_sigint_stops_a_node_started_with_sigint_ignored(installed_prefix, domain_id):
    # a shell without job control starts background jobs with SIGINT ignored, and children
    # inherit that; Python then installs no KeyboardInterrupt handler. The node must still
    # stop on SIGINT (measured before the fix: it ran on until killed, and answered later
    # tests on its domain)
    proc = subprocess.Popen([str(installed_prefix['planner_node'])],
                            env=_env(installed_prefix, domain_id), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    try:
        c = Client(domain_id)
        try:
            c.ready(proc)
        finally:
            c.close()
        try:
            rc, out, err = _finish(proc)
        except subprocess.TimeoutExpired:
            pytest.fail('the node ignored SIGINT')
    finally:
        _kill(proc)
    assert rc == 0, out + err
    assert 'Traceback' not in out + err, out + err


FAKE_NODE = {
    # a signal that arrives while a module imports: the import must run to its end (a
    # KeyboardInterrupt raised inside an extension module's initialisation aborted the
    # process, seen with OMPL's), then the process exits 0 without starting the node
    'interrupted': ('import os, signal, sys\n'
                    'os.kill(os.getpid(), signal.SIGINT)\n'
                    'for _ in range(1000):\n'
                    '    pass\n'
                    'print("import finished", flush=True)\n'),
    # a real import error, no signal: it must not be swallowed
    'broken': 'raise ImportError("no module named nothing_here")\n',
}


@pytest.mark.parametrize('case', sorted(FAKE_NODE))
def test_entry_script_lets_an_interrupted_import_finish_then_exits_0_and_raises_a_real_import_error(
        tmp_path, case):
    """The entry script itself, with ``rover_kinoplan.ros.node`` replaced by a stand-in
    that reproduces each case deterministically."""
    import os
    import pathlib
    pkg = tmp_path / 'rover_kinoplan'
    (pkg / 'ros').mkdir(parents=True)
    (pkg / '__init__.py').write_text('')
    (pkg / 'ros' / '__init__.py').write_text('')
    (pkg / 'ros' / 'node.py').write_text(FAKE_NODE[case] + 'def main():\n    return 5\n')
    script = pathlib.Path(__file__).resolve().parents[2] / 'scripts' / 'planner_node'
    env = dict(os.environ, PYTHONPATH=str(tmp_path))
    proc = subprocess.run([sys.executable, str(script)], env=env, capture_output=True,
                          text=True, timeout=120)
    if case == 'interrupted':       # main() would return 5
        assert proc.returncode == 0, proc.stderr
        assert proc.stdout == 'import finished\n', proc.stdout
        assert 'Traceback' not in proc.stderr + proc.stdout, proc.stderr
    else:
        assert proc.returncode == 1 and 'no module named nothing_here' in proc.stderr
