"""The one configuration schema of rover_kinoplan.

Sections (each a frozen dataclass in its own module): ``rover``, ``physics``, ``terrain``,
``planner``, ``node``.  :class:`KinoplanConfig` bundles them.  The parameter files under
``params/`` are generated from this schema (:func:`params_yaml`) and a test keeps them in sync.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Iterator, Mapping

from rover_kinoplan.config.node import NodeConfig
from rover_kinoplan.config.physics import PhysicsConfig
from rover_kinoplan.config.planner import PlannerConfig
from rover_kinoplan.config.rover import RoverConfig
from rover_kinoplan.config.schema import (as_dict, check_value, fields_of, from_mapping,
                                          range_text)
from rover_kinoplan.config.stability import check_stable_step, stable_step_estimate
from rover_kinoplan.config.terrain import TerrainConfig
from rover_kinoplan.errors import ConfigError

#: section name -> dataclass, in the order used by parameter files
SECTIONS: dict[str, type] = {
    'rover': RoverConfig,
    'physics': PhysicsConfig,
    'terrain': TerrainConfig,
    'planner': PlannerConfig,
    'node': NodeConfig,
}


def check_cross_section(rover: RoverConfig, planner: PlannerConfig,
                        node: NodeConfig | None = None) -> None:
    """Constraints between sections that no single range expresses: rover/planner
    (``planner.nominal_speed`` <= ``rover.v_max``) and rover/node (one
    ``node.wheel_joint_names`` entry per wheel, 2 * ``rover.n_axles``).

    :raises ConfigError: one line naming both keys and their values
    """
    if node is not None and len(node.joint_names(rover.n_axles)) != 2 * rover.n_axles:
        raise ConfigError(f'node.wheel_joint_names: {len(node.wheel_joint_names)} names for '
                          f'rover.n_axles {rover.n_axles} (one name per wheel: '
                          f'{2 * rover.n_axles})')
    if planner.nominal_speed > rover.v_max:
        raise ConfigError(f'planner.nominal_speed: {planner.nominal_speed:g} m/s exceeds '
                          f'rover.v_max {rover.v_max:g} m/s (every high-level motion would '
                          'violate the speed bound)')


@dataclass(frozen=True)
class KinoplanConfig:
    """All sections together."""

    rover: RoverConfig = field(default_factory=RoverConfig)
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    terrain: TerrainConfig = field(default_factory=TerrainConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    node: NodeConfig = field(default_factory=NodeConfig)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any] | None,
                  base: 'KinoplanConfig | None' = None) -> 'KinoplanConfig':
        """Build from ``{section: {key: value}}``, validating every key.

        :param data: nested overrides; unknown sections or keys are errors
        :param base: config whose values are kept where ``data`` says nothing
        :return: the validated config
        :raises ConfigError: naming the offending ``section.key``, a rover/physics pair the
            physics step cannot integrate stably (:mod:`.stability`), or a rover/planner pair
            :func:`check_cross_section` rejects (``planner.nominal_speed`` > ``rover.v_max``)
        """
        data = data or {}
        if not isinstance(data, Mapping):
            raise ConfigError('config: expected a mapping of sections')
        unknown = sorted(set(map(str, data)) - set(SECTIONS))
        if unknown:
            raise ConfigError(f'config: unknown section {unknown[0]!r} '
                              f'(known: {", ".join(SECTIONS)})')
        base = base or cls()
        parts = {name: from_mapping(sec, data.get(name), name, getattr(base, name))
                 for name, sec in SECTIONS.items()}
        # cross-section: the physics step must integrate this rover's springs stably
        check_stable_step(parts['rover'], parts['physics'])
        check_cross_section(parts['rover'], parts['planner'], parts['node'])
        return cls(**parts)

    def with_overrides(self, **sections: Mapping[str, Any]) -> 'KinoplanConfig':
        """Return a copy with the given sections overridden, e.g. ``planner={'threads': 1}``."""
        return KinoplanConfig.from_dict(sections, base=self)

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """Nested ``{section: {key: value}}`` of every value."""
        return {name: as_dict(getattr(self, name)) for name in SECTIONS}


def iter_fields() -> Iterator[tuple[str, dataclasses.Field]]:
    """Yield ``(section, field)`` for every schema field."""
    for name, sec in SECTIONS.items():
        for f in fields_of(sec):
            yield name, f


def _yaml_scalar(v: Any) -> str:
    if isinstance(v, tuple):
        return '[' + ', '.join(_yaml_scalar(x) for x in v) + ']'
    if isinstance(v, bool):
        return 'true' if v else 'false'
    if isinstance(v, str):
        return f"'{v}'"
    if isinstance(v, float):
        r = repr(v)
        return r if ('.' in r or 'e' in r or 'inf' in r or 'nan' in r) else r + '.0'
    return str(v)


#: the node key of the shipped params file: the wildcard, so that the file still applies when
#: the node is renamed (``--ros-args -r __node:=other``) or put in a namespace
PARAMS_FILE_NODE = '/**'


def params_yaml(node_name: str = PARAMS_FILE_NODE) -> str:
    """Render the defaults as a ROS params file with one comment per key.

    :param node_name: the node key the file applies to (default ``/**``: any node name)
    :return: YAML text (``node: ros__parameters: section: key: value  # comment``)
    """
    lines = ['# rover_kinoplan parameters: generated from rover_kinoplan/config (the schema).',
             '# Regenerate with `python -m rover_kinoplan.config > params/rover_kinoplan.yaml`.',
             '# Each comment: meaning [unit] range.',
             '# /** applies to the node under any name (also after -r __node:=NAME).',
             f'{node_name}:', '  ros__parameters:']
    for name, sec in SECTIONS.items():
        lines.append(f'    {name}:')
        for f in fields_of(sec):
            m = f.metadata
            ro = ', read-only' if m['read_only'] else ''
            lines.append(f'      {f.name}: {_yaml_scalar(f.default)}  # {m["description"]} '
                         f'[{m["unit"]}] {range_text(f)}{ro}')
    return '\n'.join(lines) + '\n'


__all__ = ['KinoplanConfig', 'SECTIONS', 'RoverConfig', 'PhysicsConfig', 'TerrainConfig',
           'PlannerConfig', 'NodeConfig', 'iter_fields', 'params_yaml', 'check_value',
           'from_mapping', 'fields_of', 'range_text', 'as_dict', 'ConfigError',
           'check_stable_step', 'stable_step_estimate', 'check_cross_section',
           'PARAMS_FILE_NODE']
