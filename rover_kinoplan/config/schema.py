"""Machinery of the single configuration schema.

Every tunable value of rover_kinoplan is a field of a frozen dataclass whose metadata holds
its unit, admissible range and description (see :func:`param`).  The CLI, the scenario
loader, the parameter files under ``params/`` and the ROS node all read these dataclasses,
so defaults, units and ranges live in exactly one place.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from typing import Any, Mapping

from rover_kinoplan.errors import ConfigError


def param(default: Any, unit: str, description: str, *, lo: float | None = None,
          hi: float | None = None, lo_open: bool = False, hi_open: bool = False,
          choices: tuple | None = None, read_only: bool = False) -> Any:
    """Declare one schema field.

    :param default: default value; its Python type is the field's type (int, float, bool, str,
        or a tuple of str: a string array, e.g. joint names)
    :param unit: SI unit as text, e.g. ``"m"``, ``"N*m"``, ``"-"`` for dimensionless
    :param description: one line saying what the value means
    :param lo: lower bound of the admissible range, or None
    :param hi: upper bound of the admissible range, or None
    :param lo_open: True if ``lo`` itself is not admissible
    :param hi_open: True if ``hi`` itself is not admissible
    :param choices: admissible values for strings, or None
    :param read_only: True where changing the value on a running node makes no sense
    :return: a :func:`dataclasses.field` carrying the metadata
    """
    meta = dict(unit=unit, description=description, lo=lo, hi=hi, lo_open=lo_open,
                hi_open=hi_open, choices=choices, read_only=read_only)
    return dataclasses.field(default=default, metadata=meta)


def fields_of(cls) -> list[dataclasses.Field]:
    """Return the schema fields of a config dataclass (in declaration order)."""
    return [f for f in dataclasses.fields(cls) if 'unit' in f.metadata]


def range_text(f: dataclasses.Field) -> str:
    """Human-readable admissible range of a field, e.g. ``(0, 10]`` or ``{a, b}``."""
    m = f.metadata
    if m['choices']:
        return '{' + ', '.join(str(c) for c in m['choices']) + '}'
    if isinstance(f.default, tuple):
        return 'string array'
    if isinstance(f.default, bool):
        return '{true, false}'
    if m['lo'] is None and m['hi'] is None:
        return 'any'
    lo = '-inf' if m['lo'] is None else _num(m['lo'])
    hi = 'inf' if m['hi'] is None else _num(m['hi'])
    return ('(' if m['lo_open'] or m['lo'] is None else '[') + f'{lo}, {hi}' + \
        (')' if m['hi_open'] or m['hi'] is None else ']')


def _num(v: float) -> str:
    return str(int(v)) if float(v).is_integer() and abs(v) < 1e15 else repr(float(v))


def check_value(section: str, f: dataclasses.Field, value: Any) -> Any:
    """Validate and coerce one value against its field.

    :param section: section name used in error messages, e.g. ``"rover"``
    :param f: the schema field
    :param value: the raw value (from YAML, ROS parameters or code)
    :return: the value coerced to the field's type
    :raises ConfigError: naming ``section.key`` when the type or range is wrong
    """
    key = f'{section}.{f.name}'
    kind = type(f.default)
    m = f.metadata
    if kind is bool:
        if not isinstance(value, bool):
            raise ConfigError(f'{key}: expected true/false, got {value!r}')
        return value
    if kind is tuple:
        if isinstance(value, str) or not isinstance(value, (list, tuple)) or \
                not all(isinstance(v, str) for v in value):
            raise ConfigError(f'{key}: expected a list of strings, got {value!r}')
        return tuple(value)
    if kind is str:
        if not isinstance(value, str):
            raise ConfigError(f'{key}: expected a string, got {value!r}')
        if m['choices'] and value not in m['choices']:
            raise ConfigError(f'{key}: {value!r} is not one of {range_text(f)}')
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f'{key}: expected a number [{m["unit"]}], got {value!r}')
    if kind is int:
        if isinstance(value, float):
            if not value.is_integer():
                raise ConfigError(f'{key}: expected an integer, got {value!r}')
            value = int(value)
    else:
        value = float(value)
    if not math.isfinite(value):
        raise ConfigError(f'{key}: must be finite, got {value!r}')
    lo, hi = m['lo'], m['hi']
    if lo is not None and (value < lo or (m['lo_open'] and value == lo)):
        raise ConfigError(f'{key}: {value!r} {m["unit"]} outside {range_text(f)}')
    if hi is not None and (value > hi or (m['hi_open'] and value == hi)):
        raise ConfigError(f'{key}: {value!r} {m["unit"]} outside {range_text(f)}')
    return value


#: keys removed from the schema that older scenario and config files may still carry:
#: accepted with a warning and ignored, ``{section: {key: why}}``
_NO_PARTICLES = 'soil is a per-wheel model per unit area now, without particles'
RETIRED = {'planner': {'seed': 'planning is deterministic, nothing random to seed'},
           'physics': {**{k: _NO_PARTICLES for k in ('particle_capacity', 'particle_wake_force',
                                                     'particle_rest_disp',
                                                     'particle_rest_speed')},
                       'stick_speed': 'sticky friction is elastic-plastic now: a contact '
                                      'sticks whenever its spring force is inside the cone '
                                      '(see physics.stribeck_speed)'},
           'node': {'particle_mass': _NO_PARTICLES}}

#: keys renamed in the schema, ``{section: {old: new}}``: files that carry the old name still
#: load (the value goes to the new key) with a FutureWarning; both names at once is an error
RENAMED = {'planner': {'delta_T': 'delta_t'},
           'node': {'terrain_qos': 'terrain_durability'}}


def renamed_key(section: str, key: str) -> str | None:
    """The current name of a renamed key of ``section``, or None when ``key`` is not one."""
    return RENAMED.get(section, {}).get(key)


def from_mapping(cls, data: Mapping[str, Any] | None, section: str, base=None):
    """Build a config dataclass from a mapping of overrides, validating every key.

    :param cls: the config dataclass
    :param data: overrides ``{key: value}``; None or empty means all defaults
    :param section: section name for error messages
    :param base: an instance whose values are used for keys not given (default: defaults)
    :return: a validated instance of ``cls``
    :raises ConfigError: on an unknown key or a bad value (the message names the key)
    """
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise ConfigError(f'{section}: expected a mapping of parameters, got {type(data).__name__}')
    known = {f.name: f for f in fields_of(cls)}
    for key in sorted(set(map(str, data)) & set(RETIRED.get(section, {}))):
        # keys of files written for an older release still load; they have no effect now
        warnings.warn(f'{section}.{key} is ignored: {RETIRED[section][key]}', FutureWarning,
                      stacklevel=3)
    data = {k: v for k, v in data.items() if str(k) not in RETIRED.get(section, {})}
    for old, new in RENAMED.get(section, {}).items():
        if old in data:
            if new in data:
                raise ConfigError(f'{section}.{old}: renamed to {section}.{new}; give only '
                                  f'{section}.{new}')
            warnings.warn(f'{section}.{old} is renamed to {section}.{new}; the old name still '
                          'works but will be removed', FutureWarning, stacklevel=3)
            data = {(new if k == old else k): v for k, v in data.items()}
    unknown = sorted(set(map(str, data)) - set(known))
    if unknown:
        raise ConfigError(f'{section}: unknown key {unknown[0]!r} (known: {", ".join(known)})')
    values = {name: getattr(base, name) if base is not None else f.default
              for name, f in known.items()}
    for k, v in data.items():
        values[k] = check_value(section, known[k], v)
    inst = cls(**values)
    check = getattr(inst, 'validate', None)
    if check is not None:
        check()
    return inst


def as_dict(inst) -> dict[str, Any]:
    """Return ``{key: value}`` of a config instance (schema fields only)."""
    return {f.name: getattr(inst, f.name) for f in fields_of(type(inst))}
