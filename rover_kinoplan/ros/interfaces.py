"""The node's interface contract, loaded from ``msg_config/interfaces.yaml`` and validated.

Topic and service names, message types and QoS profiles used by :mod:`rover_kinoplan.ros.node`
come from this file, so the contract document and the code cannot drift apart.  A value of the
form ``param:section.key`` (a name, a QoS depth or durability) is resolved against the node's
:class:`KinoplanConfig`.
"""

from __future__ import annotations

import importlib
import os
import pathlib
import re
import sys
from dataclasses import dataclass
from typing import Any

import yaml
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from rover_kinoplan.config import KinoplanConfig
from rover_kinoplan.errors import ConfigError

PACKAGE = 'rover_kinoplan'
FILE_NAME = 'interfaces.yaml'
#: every entry the node needs, by section
REQUIRED = {
    'services': ('get_plan', 'cancel', 'execute'),
    'publishers': ('plan', 'wheel_trajectory', 'wheel_effort_trajectory', 'plan_result',
                   'progress', 'diagnostics', 'search_tree'),
    'subscriptions': ('terrain', 'traversability', 'joint_states'),
}
_RELIABILITY = {'reliable': ReliabilityPolicy.RELIABLE,
                'best_effort': ReliabilityPolicy.BEST_EFFORT}
_DURABILITY = {'transient_local': DurabilityPolicy.TRANSIENT_LOCAL,
               'volatile': DurabilityPolicy.VOLATILE}
_NAME_RE = re.compile(r'^(~/|/)?[A-Za-z][A-Za-z0-9_]*(/[A-Za-z][A-Za-z0-9_]*)*$')
_TYPE_RE = re.compile(r'^([a-z][a-z0-9_]*)/(msg|srv)/([A-Z][A-Za-z0-9]*)$')


@dataclass(frozen=True)
class Endpoint:
    """One topic or service of the contract.

    :param key: entry name in the YAML file, e.g. ``"plan"``
    :param name: ROS name, e.g. ``"~/plan"``
    :param type_name: interface type text, e.g. ``"nav_msgs/msg/Path"``
    :param msg_type: the imported message or service class
    :param qos: the resolved QoS profile (history KEEP_LAST)
    """

    key: str
    name: str
    type_name: str
    msg_type: Any
    qos: QoSProfile


@dataclass(frozen=True)
class Interfaces:
    """The whole validated contract: ``services``, ``publishers``, ``subscriptions`` by key."""

    node_name: str
    global_frame: str
    frame_rule: str
    services: dict
    publishers: dict
    subscriptions: dict
    path: pathlib.Path


def find_file() -> pathlib.Path:
    """Locate ``interfaces.yaml``: source checkout first, then the installed share folder.

    :return: path of the file
    :raises ConfigError: when no copy can be found
    """
    candidates = [pathlib.Path(__file__).resolve().parents[2] / 'msg_config' / FILE_NAME]
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if prefix:
            candidates.append(pathlib.Path(prefix) / 'share' / PACKAGE / 'msg_config' / FILE_NAME)
    candidates.append(pathlib.Path(sys.prefix) / 'share' / PACKAGE / 'msg_config' / FILE_NAME)
    for c in candidates:
        if c.is_file():
            return c
    raise ConfigError(f'msg_config: {FILE_NAME} not found (looked in '
                      f'{", ".join(str(c.parent) for c in candidates)})')


def import_type(type_name: str, where: str):
    """Import a ROS interface class from its ``pkg/msg/Name`` text.

    :param type_name: e.g. ``"sensor_msgs/msg/PointCloud2"``
    :param where: entry name for error messages
    :return: the class
    :raises ConfigError: on a malformed or unknown type
    """
    m = _TYPE_RE.match(str(type_name))
    if not m:
        raise ConfigError(f'msg_config {where}: type {type_name!r} is not pkg/msg|srv/Name')
    try:
        mod = importlib.import_module(f'{m.group(1)}.{m.group(2)}')
        return getattr(mod, m.group(3))
    except (ImportError, AttributeError):
        raise ConfigError(f'msg_config {where}: unknown type {type_name!r}') from None


def _resolve(value: Any, config: KinoplanConfig, where: str) -> Any:
    if isinstance(value, str) and value.startswith('param:'):
        section, _, key = value[len('param:'):].partition('.')
        try:
            return getattr(getattr(config, section), key)
        except AttributeError:
            raise ConfigError(f'msg_config {where}: unknown parameter {value[6:]!r}') from None
    return value


def _qos(spec: Any, config: KinoplanConfig, where: str) -> QoSProfile:
    if not isinstance(spec, dict):
        raise ConfigError(f'msg_config {where}: qos must be a mapping')
    unknown = set(spec) - {'depth', 'reliability', 'durability'}
    if unknown:
        raise ConfigError(f'msg_config {where}: unknown qos key {sorted(unknown)[0]!r}')
    depth = _resolve(spec.get('depth'), config, where)
    if isinstance(depth, bool) or not isinstance(depth, int) or depth < 1:
        raise ConfigError(f'msg_config {where}: qos.depth must be an integer >= 1, got {depth!r}')
    rel = _resolve(spec.get('reliability'), config, where)
    dur = _resolve(spec.get('durability'), config, where)
    if rel not in _RELIABILITY:
        raise ConfigError(f'msg_config {where}: qos.reliability {rel!r} not in '
                          f'{sorted(_RELIABILITY)}')
    if dur not in _DURABILITY:
        raise ConfigError(f'msg_config {where}: qos.durability {dur!r} not in '
                          f'{sorted(_DURABILITY)}')
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=_RELIABILITY[rel], durability=_DURABILITY[dur])


def load(config: KinoplanConfig, path: pathlib.Path | None = None) -> Interfaces:
    """Load and validate the contract.

    :param config: the node configuration used to resolve ``param:`` values
    :param path: file to read (default: :func:`find_file`)
    :return: the validated :class:`Interfaces`
    :raises ConfigError: naming the offending entry
    """
    path = pathlib.Path(path) if path is not None else find_file()
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(f'msg_config: cannot read {path}: {exc}') from None
    if not isinstance(data, dict) or data.get('version') != 1:
        raise ConfigError(f'msg_config: {path} must be a mapping with version: 1')
    frames = data.get('frames') or {}
    frame = _resolve(frames.get('global'), config, 'frames.global')
    if not isinstance(frame, str) or not frame:
        raise ConfigError('msg_config frames.global: must resolve to a non-empty frame name')
    sections = {}
    for section, keys in REQUIRED.items():
        entries = data.get(section)
        if not isinstance(entries, dict):
            raise ConfigError(f'msg_config: section {section!r} missing')
        missing = [k for k in keys if k not in entries]
        if missing:
            raise ConfigError(f'msg_config {section}: entry {missing[0]!r} missing')
        out = {}
        for key, spec in entries.items():
            where = f'{section}.{key}'
            if not isinstance(spec, dict) or not {'name', 'type', 'qos'} <= set(spec):
                raise ConfigError(f'msg_config {where}: needs name, type and qos')
            name = _resolve(spec['name'], config, where)     # e.g. param:node.joint_states_topic
            if not isinstance(name, str) or not _NAME_RE.match(name):
                raise ConfigError(f'msg_config {where}: invalid ROS name {name!r}')
            kind = 'srv' if section == 'services' else 'msg'
            if f'/{kind}/' not in str(spec['type']):
                raise ConfigError(f'msg_config {where}: expected a {kind} type, '
                                  f'got {spec["type"]!r}')
            out[key] = Endpoint(key, name, spec['type'], import_type(spec['type'], where),
                                _qos(spec['qos'], config, where))
        sections[section] = out
    return Interfaces(node_name=str(data.get('node', PACKAGE)), global_frame=frame,
                      frame_rule=str(frames.get('rule', '')), path=path, **sections)
