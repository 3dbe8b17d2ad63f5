"""ROS test set-up: LOCALHOST discovery and one unique ROS_DOMAIN_ID per test process."""

import os

import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.pop('ROS_LOCALHOST_ONLY', None)     # deprecated; it disables the variable above


@pytest.fixture(scope='session')
def domain_id():
    """A domain id no other process on this machine uses (held for the whole session)."""
    import domain_coordinator
    with domain_coordinator.domain_id() as d:
        os.environ['ROS_DOMAIN_ID'] = str(d)      # inherited by node subprocesses
        yield d


@pytest.fixture
def other_domain_id(domain_id):
    """A second free domain id, for a node that must not see the module's running node."""
    import domain_coordinator
    cm = domain_coordinator.domain_id()
    d = cm.__enter__()
    try:
        assert d != domain_id
        yield d
    finally:
        cm.__exit__(None, None, None)
