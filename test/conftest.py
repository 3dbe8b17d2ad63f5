"""Shared pytest set-up: numba cache inside the workspace, headless matplotlib, the planner
kernels compiled once per session, and the fixtures several test folders use."""

import os
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]
os.environ.setdefault('NUMBA_CACHE_DIR', str(ROOT / '.numba_cache'))
os.environ.setdefault('MPLBACKEND', 'Agg')

import pytest  # noqa: E402


@pytest.fixture(scope='session')
def installed_prefix(tmp_path_factory):
    """The package pip-installed into a temporary prefix (once per test session).

    :return: dict with ``prefix`` (Path), ``env`` (environment for subprocesses: PATH,
        PYTHONPATH, AMENT_PREFIX_PATH) and ``planner_node`` (Path of the installed executable)
    """
    from test.install_helpers import pip_install
    base = tmp_path_factory.mktemp('install')
    return pip_install(base / 'prefix', base)


@pytest.fixture(scope='session')
def tiny_scenario(tmp_path_factory):
    """A 9 m × 6 m flat scenario file: straight 3 m drive."""
    import numpy as np
    import yaml
    d = tmp_path_factory.mktemp('scn')
    np.save(d / 'elev.npy', np.zeros((60, 90)))
    spec = {'version': 1, 'name': 'tiny_flat',
            'terrain': {'elevation': 'elev.npy', 'resolution': 0.1, 'origin': [0.0, 0.0]},
            'start': {'x': 2.0, 'y': 3.0, 'theta': 0.0},
            'goal': {'x': 5.0, 'y': 3.0, 'theta': 0.0}}
    p = d / 'tiny_flat.yaml'
    p.write_text(yaml.safe_dump(spec))
    return p


@pytest.fixture(scope='session', autouse=True)
def compiled_planner():
    """Compile (or load) the planner kernels once, before any test: a cold numba cache (a
    fresh clone, or any edit of a compiled module) would otherwise spend the first planning
    test's time limit on compiling, and the nodes that ROS tests start load the kernels from
    the same cache."""
    from rover_kinoplan.planning.warmup import warm_up
    warm_up()
