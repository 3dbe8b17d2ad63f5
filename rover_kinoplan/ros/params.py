"""ROS parameters generated from the configuration schema (``rover_kinoplan.config``).

Every schema field ``section.key`` becomes one node parameter with a
:class:`~rcl_interfaces.msg.ParameterDescriptor` (description with unit and range,
``FloatingPointRange``/``IntegerRange``, ``read_only``).  Start-up values and runtime changes
are validated by the same schema code (:func:`rover_kinoplan.config.check_value` and the
sections' cross-field ``validate``), so a params file and ``ros2 param set`` obey one set of
rules.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType, SetParametersResult)
from rclpy.node import Node

from rover_kinoplan.config import KinoplanConfig, check_value, iter_fields, range_text
from rover_kinoplan.errors import ConfigError

_TYPES = {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
          float: ParameterType.PARAMETER_DOUBLE, str: ParameterType.PARAMETER_STRING}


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


def _fields() -> dict[str, tuple[str, dataclasses.Field]]:
    return {parameter_name(s, f): (s, f) for s, f in iter_fields()}


def declare(node: Node) -> KinoplanConfig:
    """Declare every schema parameter on ``node`` and build the configuration.

    Overrides (params file, ``-p``) are validated by the schema *before* declaration so a bad
    value stops start-up with the schema's message naming the parameter, instead of an rclpy
    type or range exception.

    :param node: the node (created with parameter overrides from its arguments)
    :return: the validated configuration
    :raises ConfigError: naming ``section.key`` of the first bad value
    """
    overrides = getattr(node, '_parameter_overrides', {}) or {}
    nested: dict[str, dict[str, Any]] = {}
    for name, (section, f) in _fields().items():
        if name in overrides:
            raw = overrides[name].value
            if raw is None:
                raise ConfigError(f'parameter {name}: no value given')
        else:
            raw = f.default
        value = check_value(section, f, raw)
        node.declare_parameter(name, value, descriptor(section, f), ignore_override=True)
        nested.setdefault(section, {})[f.name] = value
    unknown = sorted(n for n in overrides if n not in _fields() and not n.startswith('qos_')
                     and n != 'use_sim_time')
    if unknown:
        raise ConfigError(f'parameter {unknown[0]}: unknown (not in the rover_kinoplan schema)')
    return KinoplanConfig.from_dict(nested)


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


def install_callbacks(node: Node, get_config: Callable[[], KinoplanConfig],
                      set_config: Callable[[KinoplanConfig], None]) -> None:
    """Validate runtime parameter changes with the schema and swap the config on success.

    :param node: the node whose parameters are watched
    :param get_config: returns the current configuration
    :param set_config: receives the new configuration after a successful change
    """
    pending: dict[str, KinoplanConfig] = {}

    def on_set(params: list) -> SetParametersResult:
        try:
            pending['config'] = candidate_config(get_config(), params)
            return SetParametersResult(successful=True)
        except ConfigError as exc:
            return SetParametersResult(successful=False, reason=exc.message)
        except Exception as exc:   # a callback must never raise into rclpy
            return SetParametersResult(successful=False, reason=f'internal error: {exc}')

    def post_set(params: list) -> None:
        new = pending.pop('config', None)
        if new is not None:
            set_config(new)

    node.add_on_set_parameters_callback(on_set)
    node.add_post_set_parameters_callback(post_set)
