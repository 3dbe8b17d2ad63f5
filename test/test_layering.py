"""Layering rules of docs/DESIGN.md §2, checked on the source text of every module."""

import ast
import pathlib

import pytest

PKG = pathlib.Path(__file__).resolve().parents[1] / 'rover_kinoplan'
ROS_MODULES = {'rclpy', 'std_msgs', 'std_srvs', 'geometry_msgs', 'nav_msgs', 'sensor_msgs',
               'trajectory_msgs', 'visualization_msgs', 'diagnostic_msgs', 'builtin_interfaces',
               'rosidl_runtime_py', 'ament_index_python', 'domain_coordinator'}
#: layer of each sub-package; a module may import only its own layer or lower ones
LAYERS = {'config': 0, 'types': 0, 'errors': 0, 'results': 0, 'terrain': 1, 'scenario': 1,
          'scenarios': 1, 'physics': 2, 'planning': 3, 'replay': 4, 'ros': 4}
#: front ends on top of the core that must not touch ROS either
NO_ROS = {'cli', 'bench', 'plotting', 'replay'}


def _imports(path):
    tree = ast.parse(path.read_text(), str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module


SOURCES = sorted(PKG.rglob('*.py'))


def _part(path):
    return path.relative_to(PKG).parts[0].removesuffix('.py')


@pytest.mark.parametrize('path', SOURCES, ids=lambda p: str(p.relative_to(PKG)))
def test_module_respects_layers(path):
    part = _part(path)
    for mod in _imports(path):
        top = mod.split('.')[0]
        if top in ROS_MODULES:
            assert part == 'ros', f'{path}: ROS import {mod} outside rover_kinoplan/ros'
        if top == 'fcl':
            assert path.parent.name == 'terrain' and path.name == 'collision.py', \
                f'{path}: fcl imported outside terrain/collision.py'
        if top == 'ompl':
            assert path.parent.name == 'planning' and path.name == 'ompl_adapter.py', \
                f'{path}: ompl imported outside planning/ompl_adapter.py'
        if top == 'mujoco':
            assert path.parent.name == 'bench' and path.name == 'mujoco_twin.py', \
                f'{path}: mujoco (test/bench-only) imported outside bench/mujoco_twin.py'
        if mod.startswith('rover_kinoplan.') and part in LAYERS:
            target = mod.split('.')[1]
            if target in LAYERS:
                assert LAYERS[target] <= LAYERS[part], f'{path}: imports upward ({mod})'
                assert not (part == 'ros' and target == 'replay'), \
                    f'{path}: the node does not replay plans ({mod})'
        if mod.startswith('rover_kinoplan.ros') and part in NO_ROS:
            raise AssertionError(f'{path}: front end imports the ROS layer ({mod})')


def test_core_imports_without_ros():
    """Importing the whole core must not pull in rclpy."""
    import subprocess
    import sys
    code = ('import sys, importlib, pkgutil, rover_kinoplan\n'
            'for m in pkgutil.walk_packages(rover_kinoplan.__path__, "rover_kinoplan."):\n'
            '    if ".ros" in m.name or m.name.endswith("__main__") or m.name.endswith("demo"):\n'
            '        continue\n'
            '    importlib.import_module(m.name)\n'
            'assert "rclpy" not in sys.modules, "rclpy imported by the core"\n'
            'print("ok")\n')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         cwd=PKG.parent, timeout=300)
    assert out.returncode == 0 and 'ok' in out.stdout, out.stderr
