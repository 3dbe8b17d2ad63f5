"""ROS parameters generated from the configuration schema (``rover_kinoplan.config``).

Every schema field ``section.key`` becomes one node parameter with a
:class:`~rcl_interfaces.msg.ParameterDescriptor` (description with unit and range,
``FloatingPointRange``/``IntegerRange``, ``read_only``).  Start-up values and runtime changes
are validated by the same schema code (:func:`rover_kinoplan.config.check_value` and the
sections' cross-field ``validate``), so a params file and ``ros2 param set`` obey one set of
rules.

Also accepted on both paths, as ROS users write them: an integer for a float parameter
(converted before rclpy's type check), the renamed ``planner.delta_T`` (now
``planner.delta_t``, with a deprecation warning in the log) and the parameters rclpy declares
itself (``use_sim_time``, ``start_type_description_service``: a ``ros2 param dump`` file
loads back).  On a built-in scenario terrain the parameters the user set override the
scenario's own settings (:func:`explicit`, ``TerrainSnapshot.planning_config``), and a change
is checked against the scenario's settings too.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType, SetParametersResult)
from rclpy.node import Node
from rclpy.parameter import Parameter

from rover_kinoplan.config import KinoplanConfig, check_value, iter_fields, range_text
from rover_kinoplan.config.schema import RENAMED
from rover_kinoplan.errors import ConfigError

_TYPES = {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
          float: ParameterType.PARAMETER_DOUBLE, str: ParameterType.PARAMETER_STRING,
          tuple: ParameterType.PARAMETER_STRING_ARRAY}


def parameter_name(section: str, f: dataclasses.Field) -> str:
    """ROS parameter name of a schema field, e.g. ``"rover.u_max"``."""
    return f'{section}.{f.name}'


def descriptor(section: str, f: dataclasses.Field) -> ParameterDescriptor:
    """Build the descriptor of one schema field.

    Open range ends (``lo_open``/``hi_open``) cannot be expressed by the ROS range types; the
    closed range is declared and the schema check rejects the end point itself.

    :param section: config section, e.g. ``"rover"``
    :param f: the schema field
    :return: the descriptor (type, description with unit and range, ranges, read_only)
    """
    m = f.metadata
    kind = type(f.default)
    d = ParameterDescriptor(name=parameter_name(section, f), type=_TYPES[kind],
                            description=f'{m["description"]} [{m["unit"]}]',
                            additional_constraints=f'range {range_text(f)}',
                            read_only=bool(m['read_only']))
    lo, hi = m['lo'], m['hi']
    if kind is float and lo is not None and hi is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi),
                                                     step=0.0)]
    elif kind is int and lo is not None and hi is not None:
        d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
    return d


_FIELDS: dict[str, tuple[str, dataclasses.Field]] = {}


def _fields() -> dict[str, tuple[str, dataclasses.Field]]:
    if not _FIELDS:
        _FIELDS.update({parameter_name(s, f): (s, f) for s, f in iter_fields()})
    return _FIELDS


#: old parameter name -> current one (from the schema's RENAMED)
RENAMED_PARAMETERS = {f'{s}.{old}': f'{s}.{new}' for s, m in RENAMED.items()
                      for old, new in m.items()}


def _renamed_warning(old: str) -> str:
    return (f'parameter {old} is deprecated: it is now {RENAMED_PARAMETERS[old]} (the old '
            'name still works for now)')


def explicit(node: Node) -> frozenset[str]:
    """Names of the schema parameters the user set on ``node``.

    They are the start-up values that differ from the schema default (the shipped params
    file, which holds the defaults, sets none) and every parameter changed at runtime.  On a
    built-in scenario terrain they override the scenario's own settings.
    """
    return frozenset(getattr(node, '_kp_explicit', ()))


def declare(node: Node) -> KinoplanConfig:
    """Declare every schema parameter on ``node`` and build the configuration.

    Overrides (params file, ``-p``) are validated by the schema *before* declaration so a bad
    value stops start-up with the schema's message naming the parameter, instead of an rclpy
    type or range exception.  An integer for a float parameter is taken as that float.

    :param node: the node (created with parameter overrides from its arguments)
    :return: the validated configuration
    :raises ConfigError: naming ``section.key`` of the first bad value
    """
    overrides = dict(getattr(node, '_parameter_overrides', {}) or {})
    for old, new in RENAMED_PARAMETERS.items():
        if old in overrides:
            if new in overrides:
                raise ConfigError(f'parameter {old}: renamed to {new}; give only {new}')
            node.get_logger().warning(_renamed_warning(old))
            overrides[new] = overrides.pop(old)
    nested: dict[str, dict[str, Any]] = {}
    chosen = set()
    for name, (section, f) in _fields().items():
        if name in overrides:
            raw = overrides[name].value
            if raw is None:
                raise ConfigError(f'parameter {name}: no value given')
        else:
            raw = f.default
        value = check_value(section, f, raw)
        node.declare_parameter(name, list(value) if isinstance(value, tuple) else value,
                               descriptor(section, f), ignore_override=True)
        nested.setdefault(section, {})[f.name] = value
        if name in overrides and value != f.default:
            chosen.add(name)
    # rclpy's own parameters (use_sim_time, start_type_description_service, ...) are declared
    # by Node.__init__; qos_overrides.* by the publishers and subscriptions created later
    unknown = sorted(n for n in overrides if not node.has_parameter(n)
                     and not n.startswith('qos_overrides.'))
    if unknown:
        raise ConfigError(f'parameter {unknown[0]}: unknown (not in the rover_kinoplan schema)')
    config = KinoplanConfig.from_dict(nested)
    node._kp_explicit = chosen
    return config


def candidate_config(config: KinoplanConfig, params: list) -> KinoplanConfig:
    """Apply parameter changes to a copy of ``config``, validated by the schema.

    :param config: the current configuration
    :param params: list of :class:`rclpy.parameter.Parameter`
    :return: the new configuration
    :raises ConfigError: naming the bad parameter
    """
    fields = _fields()
    nested: dict[str, dict[str, Any]] = {}
    for p in params:
        if p.name not in fields:
            continue        # e.g. use_sim_time: not ours
        section, f = fields[p.name]
        value = p.value
        if isinstance(value, float) and type(f.default) is float and math.isnan(value):
            raise ConfigError(f'{p.name}: must be finite, got nan')
        nested.setdefault(section, {})[f.name] = check_value(section, f, value)
    return KinoplanConfig.from_dict(nested, base=config)


def _coerce(node: Node, params: list) -> list:
    """Pre-set callback: what a user types, as the declared parameters want it.

    An integer for a float parameter becomes that float (rclpy would refuse the type before
    the schema sees the value); ``planner.delta_T`` becomes ``planner.delta_t`` (logged).
    """
    fields = _fields()
    out = []
    for p in params:
        name = p.name
        if name in RENAMED_PARAMETERS:
            node.get_logger().warning(_renamed_warning(name))
            name = RENAMED_PARAMETERS[name]
            p = Parameter(name, p.type_, p.value)
        if name in fields and type(fields[name][1].default) is float and \
                p.type_ == Parameter.Type.INTEGER:
            p = Parameter(name, Parameter.Type.DOUBLE, float(p.value))
        out.append(p)
    return out


def install_callbacks(node: Node, get_config: Callable[[], KinoplanConfig],
                      set_config: Callable[[KinoplanConfig], None],
                      snapshot: Callable[[], Any] | None = None) -> None:
    """Validate runtime parameter changes with the schema and swap the config on success.

    A change is checked by the schema on the node's configuration and, while a built-in
    scenario is the terrain (``snapshot()`` has a ``scenario_config``), also on the
    configuration a plan there would use, so a value that breaks a cross-field constraint
    with the scenario's settings is rejected too.  A ``terrain.*`` change applies to terrain
    built afterwards; the node logs a warning saying the terrain in use keeps its value
    (rclpy drops the reason of a successful result, so the log is the place).

    :param node: the node whose parameters are watched
    :param get_config: returns the current configuration
    :param set_config: receives the new configuration after a successful change
    :param snapshot: returns the terrain snapshot in use or None (``TerrainSource.peek``)
    """
    pending: dict[str, Any] = {}
    fields = _fields()

    def on_set(params: list) -> SetParametersResult:
        try:
            new = candidate_config(get_config(), params)
            names = {p.name for p in params if p.name in fields}
            chosen = explicit(node) | names
            snap = snapshot() if snapshot is not None else None
            if snap is not None and getattr(snap, 'scenario_config', None) is not None:
                try:
                    snap.planning_config(new, chosen)
                except ConfigError as exc:
                    raise ConfigError(f'{exc.message} (with the settings of the terrain in '
                                      f'use, {snap.source})') from None
            pending['config'], pending['explicit'] = new, chosen
            return SetParametersResult(successful=True)
        except ConfigError as exc:
            return SetParametersResult(successful=False, reason=exc.message)
        except Exception as exc:   # a callback must never raise into rclpy
            return SetParametersResult(successful=False, reason=f'internal error: {exc}')

    def post_set(params: list) -> None:
        new = pending.pop('config', None)
        chosen = pending.pop('explicit', None)
        if new is None:
            return
        node._kp_explicit = set(chosen)
        set_config(new)
        terrain = sorted(p.name for p in params if p.name.startswith('terrain.'))
        snap = snapshot() if snapshot is not None else None
        if terrain and snap is not None:
            where = ('the built-in scenario keeps its own terrain section; they apply from '
                     'the next ~/terrain cloud' if getattr(snap, 'scenario_config', None)
                     is not None else 'they apply from the next ~/terrain cloud; the terrain '
                     'in use keeps the values it was built with')
            node.get_logger().warning(f'{", ".join(terrain)} changed: {where} ({snap.source})')

    node.add_pre_set_parameters_callback(lambda params: _coerce(node, params))
    node.add_on_set_parameters_callback(on_set)
    node.add_post_set_parameters_callback(post_set)
