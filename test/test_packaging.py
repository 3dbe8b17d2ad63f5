"""The package installs as users install it: `pip install .` and `colcon build`.

Both must put the node at ``<prefix>/lib/rover_kinoplan/planner_node`` (what ``ros2 run``
executes) and the share files under ``<prefix>/share/rover_kinoplan/``.
"""

import os
import pathlib
import re
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

from test.install_helpers import ROOT, VENV_BIN, copy_source, prefix_env


def _check_layout(prefix: pathlib.Path):
    lib = prefix / 'lib' / 'rover_kinoplan'
    node = lib / 'planner_node'
    assert node.is_file() and os.access(node, os.X_OK), f'{node} missing or not executable'
    cli = lib / 'rover-kinoplan'
    assert cli.is_file() and os.access(cli, os.X_OK)
    share = prefix / 'share' / 'rover_kinoplan'
    assert (share / 'package.xml').is_file()
    assert (share / 'params' / 'rover_kinoplan.yaml').is_file()
    assert (prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' /
            'rover_kinoplan').is_file()
    for rel in (ROOT / 'msg_config').iterdir():
        assert (share / 'msg_config' / rel.name).is_file()
    data = ROOT / 'rover_kinoplan' / 'scenarios' / 'data'
    if data.is_dir():
        for f in data.glob('*.yaml'):
            assert (share / 'scenarios' / f.name).is_file(), f'scenario {f.name} not installed'


def test_package_xml_is_format3_ament_python():
    root = ET.parse(ROOT / 'package.xml').getroot()
    assert root.get('format') == '3'
    assert root.findtext('name') == 'rover_kinoplan'
    assert root.find('export').findtext('build_type') == 'ament_python'
    deps = {e.text for e in root if e.tag.endswith('depend')}
    for dep in ('rclpy', 'nav_msgs', 'trajectory_msgs', 'sensor_msgs', 'diagnostic_msgs',
                'visualization_msgs', 'std_srvs', 'geometry_msgs'):
        assert dep in deps


@pytest.mark.timeout(600)
def test_pip_install_layout_and_entry_points(installed_prefix):
    prefix = installed_prefix['prefix']
    _check_layout(prefix)
    env = installed_prefix['env']
    for cmd in ([str(prefix / 'bin' / 'rover-kinoplan'), '--help'],
                [str(prefix / 'lib' / 'rover_kinoplan' / 'rover-kinoplan'), '--version'],
                [sys.executable, '-m', 'rover_kinoplan', '--version']):
        out = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120,
                             cwd=prefix)
        assert out.returncode == 0, (cmd, out.stderr)
    # the installed copy (not the source tree) is what runs
    out = subprocess.run([sys.executable, '-c', 'import rover_kinoplan; print(rover_kinoplan.__file__)'],
                         env=env, capture_output=True, text=True, cwd=prefix, timeout=60)
    assert str(prefix) in out.stdout


def readme_colcon_line() -> str:
    """The README's ``colcon build ...`` line (ROS usage section), as written there."""
    text = (ROOT / 'README.md').read_text()
    section = re.search(r'^## ROS usage.*?\n(.*?)(?=^## )', text, re.M | re.S).group(1)
    block = re.search(r'```bash\n(.*?)```', section, re.S).group(1)
    lines = [ln.strip() for ln in block.splitlines() if ln.strip().startswith('colcon build')]
    assert len(lines) == 1, block
    return lines[0]


@pytest.mark.timeout(600)
def test_colcon_build_layout(tmp_path):
    """The README's ``colcon build --packages-select rover_kinoplan && source
    install/setup.bash``, run as written by bash in a fresh workspace with only the pinned
    colcon packages of requirements.txt (the venv's bin first on PATH)."""
    line = readme_colcon_line()
    assert 'source install/setup.bash' in line
    ws = tmp_path / 'ws'
    copy_source(ws / 'src' / 'rover_kinoplan')
    env = dict(os.environ)
    env['PATH'] = os.pathsep.join([str(VENV_BIN), env.get('PATH', '')])
    env.pop('AMENT_PREFIX_PATH', None)
    out = subprocess.run(['bash', '-c', f'set -e; {line}; echo "AMENT_PREFIX_PATH=$AMENT_PREFIX_PATH"'],
                         cwd=ws, env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    prefix = ws / 'install' / 'rover_kinoplan'
    # sourcing install/setup.bash put the package on the ament path
    assert f'AMENT_PREFIX_PATH={prefix}' in out.stdout, out.stdout[-2000:]
    listing = subprocess.run([str(VENV_BIN / 'colcon'), 'list'], cwd=ws, env=env,
                             capture_output=True, text=True, timeout=120).stdout
    assert 'rover_kinoplan' in listing and 'ament_python' in listing, listing
    _check_layout(prefix)
    run = subprocess.run([str(prefix / 'lib' / 'rover_kinoplan' / 'rover-kinoplan'),
                          '--version'], env=prefix_env(prefix), capture_output=True,
                         text=True, timeout=120, cwd=ws)
    assert run.returncode == 0, run.stderr


def test_setup_py_has_no_deprecated_keywords():
    """`tests_require` makes setuptools warn on every build (colcon, pip)."""
    out = subprocess.run([sys.executable, 'setup.py', '--name'], cwd=ROOT, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.strip().endswith('rover_kinoplan'), out.stderr
    assert 'tests_require' not in out.stderr, out.stderr
