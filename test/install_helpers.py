"""Install the package the way users do (pip into a prefix, colcon into a workspace).

Used by the ``installed_prefix`` fixture, the packaging tests and the black-box node tests.
"""

from __future__ import annotations

import os
import pathlib
import shutil
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
VENV_BIN = pathlib.Path(sys.executable).parent


def source_files() -> list[str]:
    """Tracked and untracked-but-not-ignored files: what a clean clone would contain."""
    out = subprocess.run(['git', 'ls-files', '--cached', '--others', '--exclude-standard'],
                         cwd=ROOT, capture_output=True, text=True, check=True).stdout
    return [p for p in out.splitlines() if (ROOT / p).is_file()]


def copy_source(dest: pathlib.Path) -> pathlib.Path:
    """Copy the package source (as in a clean clone) into ``dest`` and return it."""
    for rel in source_files():
        target = dest / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / rel, target)
    return dest


def prefix_env(prefix: pathlib.Path, base: dict | None = None) -> dict:
    """Environment for running executables installed under ``prefix``.

    :param prefix: install prefix (``<prefix>/lib/python3.11/site-packages`` holds the package)
    :param base: environment to extend (default: ``os.environ``)
    :return: a new environment dict
    """
    env = dict(os.environ if base is None else base)
    site = prefix / 'lib' / f'python{sys.version_info.major}.{sys.version_info.minor}' / \
        'site-packages'
    env['PATH'] = os.pathsep.join([str(prefix / 'bin'), str(VENV_BIN), env.get('PATH', '')])
    env['PYTHONPATH'] = str(site)
    env['AMENT_PREFIX_PATH'] = str(prefix)
    env.setdefault('NUMBA_CACHE_DIR', str(ROOT / '.numba_cache'))
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    env.pop('ROS_LOCALHOST_ONLY', None)
    return env


def pip_install(prefix: pathlib.Path, workdir: pathlib.Path) -> dict:
    """``pip install .`` of a clean copy of the source into ``prefix``.

    :param prefix: where to install
    :param workdir: scratch directory for the source copy
    :return: ``{'prefix', 'env', 'planner_node'}``
    """
    src = copy_source(workdir / 'src')
    # --ignore-installed: otherwise pip first uninstalls the venv's editable install (make venv)
    subprocess.run([sys.executable, '-m', 'pip', 'install', '--quiet', '--no-deps',
                    '--no-build-isolation', '--ignore-installed', '--prefix', str(prefix),
                    str(src)],
                   check=True, capture_output=True, text=True, timeout=300)
    return {'prefix': prefix, 'env': prefix_env(prefix),
            'planner_node': prefix / 'lib' / 'rover_kinoplan' / 'planner_node'}
