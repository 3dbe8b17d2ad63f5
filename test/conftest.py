"""Shared pytest set-up: numba cache inside the workspace, headless matplotlib."""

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
    import sys
    sys.path.insert(0, str(ROOT / 'test'))
    from install_helpers import pip_install
    base = tmp_path_factory.mktemp('install')
    return pip_install(base / 'prefix', base)
