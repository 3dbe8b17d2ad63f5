"""ROS test set-up: LOCALHOST discovery and one unique ROS_DOMAIN_ID per test process."""

import os

import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.pop('ROS_LOCALHOST_ONLY', None)     # deprecated; it disables the variable above


@pytest.fixture(scope='session')
def domain_id():
    """A domain id no other process on this machine holds and no node runs on (a node left
    running by another, killed session would answer these tests; held for the session)."""
    from rover_kinoplan.ros.client import free_domain_id
    with free_domain_id() as d:
        os.environ['ROS_DOMAIN_ID'] = str(d)      # inherited by node subprocesses
        yield d


@pytest.fixture
def other_domain_id(domain_id):
    """A second free domain id, for a node that must not see the module's running node."""
    from rover_kinoplan.ros.client import free_domain_id
    with free_domain_id() as d:
        assert d != domain_id
        yield d


def stop_process(proc, grace: float = 20.0) -> tuple[int, float, bool]:
    """Stop a node subprocess: SIGINT (its clean shutdown path), SIGKILL after ``grace`` [s].

    :return: (exit code, seconds from the SIGINT to the exit, whether it had to be killed)
    """
    import signal
    import subprocess
    import time
    t0 = time.monotonic()
    killed = False
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=grace)
        except subprocess.TimeoutExpired:
            killed = True
            proc.kill()
            proc.wait(timeout=30.0)
    return proc.returncode, time.monotonic() - t0, killed


@pytest.fixture
def node_process(tmp_path):
    """``start(cmd, env, name='node')`` runs a node subprocess logging to ``tmp_path/name.log``
    (a file, not a pipe: a full pipe nobody reads would block the node) and returns the Popen
    with ``log_path`` set.  Whatever the test does, teardown stops every process it started
    (SIGINT, kill after a grace period), so no node outlives its test to answer the next ones
    on the same domain."""
    import subprocess
    started = []

    def start(cmd, env, name='node'):
        path = tmp_path / f'{name}.log'
        log = path.open('w')
        try:
            proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT,
                                    text=True)
        except BaseException:
            log.close()
            raise
        proc.log_path = path
        started.append((proc, log))
        return proc
    yield start
    for proc, log in started:
        try:
            stop_process(proc, grace=10.0)
        finally:
            log.close()
