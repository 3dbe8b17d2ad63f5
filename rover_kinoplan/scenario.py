"""Scenario files, version 1 (docs/DESIGN.md §6), and the built-in scenarios.

A scenario is a YAML file naming a terrain (elevation + optional regions, traversability and
obstacles), optional parameter overrides and a start/goal pose.  Array paths are relative to
the file.  Extensions to docs/DESIGN.md §6 (all optional): a top-level ``description`` line,
``physics:`` overrides beside ``rover:``/``planner:``, ``terrain.traversability`` (a mask file,
values >= 100 = obstacle) and terrain-model parameters (``sphere_radius``, ``disc_levels``, ...
from :class:`~rover_kinoplan.config.TerrainConfig`) inside ``terrain:``.  Every malformed input
raises :class:`~rover_kinoplan.errors.ScenarioError` with one line naming the file and problem.
"""

from __future__ import annotations

import math
import pathlib
from dataclasses import dataclass
from typing import Any, Mapping

import yaml

from rover_kinoplan.config import KinoplanConfig, TerrainConfig, fields_of
from rover_kinoplan.errors import ConfigError, ErrorCode, ScenarioError, TerrainError
from rover_kinoplan.terrain import Terrain, build_terrain, load_elevation, load_labels
from rover_kinoplan.terrain.grid import IMAGE_SUFFIXES, load_image, load_npy
from rover_kinoplan.types import Pose2D

#: directory of the built-in scenario files (installed also to share/rover_kinoplan/scenarios)
BUILTIN_DIR = pathlib.Path(__file__).resolve().parent / 'scenarios' / 'data'

_TOP_KEYS = {'version', 'name', 'description', 'terrain', 'obstacles', 'rover', 'planner',
             'physics', 'start', 'goal'}
_TERRAIN_KEYS = {'elevation', 'elevation_range', 'resolution', 'origin', 'regions',
                 'traversability'}
_TERRAIN_CONFIG_KEYS = {f.name for f in fields_of(TerrainConfig)}
_REGION_KEYS = {'labels', 'default', 'classes'}
_POSE_KEYS = ('x', 'y', 'theta')


@dataclass(frozen=True)
class Scenario:
    """A loaded scenario.

    :param name: scenario name
    :param description: one line saying what it tests (may be empty)
    :param terrain: the built terrain
    :param config: all parameters, with the scenario's overrides applied
    :param start: start sub-configuration (z, roll, pitch follow from settling)
    :param goal: goal sub-configuration
    :param path: the YAML file it came from
    """

    name: str
    description: str
    terrain: Terrain
    config: KinoplanConfig
    start: Pose2D
    goal: Pose2D
    path: pathlib.Path


def builtin_names() -> list[str]:
    """Names of the built-in scenarios, sorted."""
    return sorted(p.stem for p in BUILTIN_DIR.glob('*.yaml'))


def resolve(name_or_path) -> pathlib.Path:
    """Path of a scenario file given a path or a built-in name.

    :raises ScenarioError: when it is neither an existing file nor a built-in name
    """
    p = pathlib.Path(name_or_path)
    if p.is_file():
        return p
    builtin = BUILTIN_DIR / f'{p.name}.yaml'
    if p.suffix == '' and p.name == str(name_or_path) and builtin.is_file():
        return builtin
    raise ScenarioError(f'scenario {str(name_or_path)!r}: no such file or built-in scenario '
                        f'(built-ins: {", ".join(builtin_names())})')


class _Loader:
    """Validation context of one file: every message starts with the file name."""

    def __init__(self, path: pathlib.Path):
        self.path = path
        self.base = path.parent

    def fail(self, msg: str, code: ErrorCode | None = None):
        raise ScenarioError(f'{self.path.name}: {msg}', code)

    def mapping(self, value: Any, where: str, keys: set | None) -> Mapping:
        if not isinstance(value, Mapping):
            self.fail(f'{where}: expected a mapping, got {type(value).__name__}')
        if keys is not None:
            unknown = sorted(set(map(str, value)) - keys)
            if unknown:
                self.fail(f'{where}: unknown key {unknown[0]!r} (known: {", ".join(sorted(keys))})')
        return value

    def number(self, value: Any, where: str) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(f'{where}: expected a number, got {value!r}')
        if not math.isfinite(value):
            self.fail(f'{where}: must be finite, got {value!r}')
        return float(value)

    def file(self, value: Any, where: str) -> pathlib.Path:
        if not isinstance(value, str) or not value:
            self.fail(f'{where}: expected a file name, got {value!r}')
        p = pathlib.Path(value)
        p = p if p.is_absolute() else self.base / p
        if not p.is_file():
            self.fail(f'{where}: file not found: {value}')
        return p

    def pose(self, value: Any, where: str) -> Pose2D:
        if value is None:
            self.fail(f'missing {where}')
        m = self.mapping(value, where, set(_POSE_KEYS))
        missing = [k for k in _POSE_KEYS if k not in m]
        if missing:
            self.fail(f'{where}: missing {missing[0]}')
        return Pose2D(*(self.number(m[k], f'{where}.{k}') for k in _POSE_KEYS))


def _read_yaml(path: pathlib.Path) -> Any:
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f'{path.name}: cannot read: {exc}') from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        where = f' (line {mark.line + 1})' if mark is not None else ''
        raise ScenarioError(f'{path.name}: invalid YAML{where}: '
                            f'{getattr(exc, "problem", None) or exc}') from None


def _terrain_arrays(ld: _Loader, t: Mapping) -> dict:
    """Elevation, labels, traversability and grid geometry of the ``terrain:`` section."""
    if 'elevation' not in t:
        ld.fail('terrain: missing elevation')
    if 'resolution' not in t:
        ld.fail('terrain: missing resolution')
    res = ld.number(t['resolution'], 'terrain.resolution')
    if res <= 0:
        ld.fail(f'terrain.resolution: must be > 0 m, got {res!r}')
    origin = t.get('origin', [0.0, 0.0])
    if not isinstance(origin, (list, tuple)) or len(origin) != 2:
        ld.fail(f'terrain.origin: expected [x, y], got {origin!r}')
    origin = tuple(ld.number(v, 'terrain.origin') for v in origin)
    epath = ld.file(t['elevation'], 'terrain.elevation')
    erange = t.get('elevation_range')
    if epath.suffix.lower() in IMAGE_SUFFIXES and erange is None:
        ld.fail(f'terrain.elevation_range: required for the image {epath.name}')
    elevation = load_elevation(epath, erange)
    out = {'elevation': elevation, 'resolution': res, 'origin': origin}
    regions = t.get('regions')
    if regions is not None:
        rg = ld.mapping(regions, 'terrain.regions', _REGION_KEYS)
        if 'labels' in rg:
            out['labels'] = load_labels(ld.file(rg['labels'], 'terrain.regions.labels'))
        elif rg.get('classes'):
            ld.fail('terrain.regions: classes given without labels')
        if 'default' in rg:
            out['default'] = ld.mapping(rg['default'], 'terrain.regions.default', None)
        classes = rg.get('classes') or {}
        out['classes'] = dict(ld.mapping(classes, 'terrain.regions.classes', None))
    if t.get('traversability') is not None:
        tp = ld.file(t['traversability'], 'terrain.traversability')
        out['traversability'] = (load_npy(tp, what='terrain.traversability', integer=True)
                                 if tp.suffix.lower() == '.npy' else
                                 load_image(tp, what='terrain.traversability')[0])
    return out


def load_scenario(name_or_path, *, overrides: Mapping[str, Any] | None = None) -> Scenario:
    """Load and validate a scenario file (or a built-in by name) and build its terrain.

    :param name_or_path: a YAML file path or a built-in name (see :func:`builtin_names`)
    :param overrides: ``{section: {key: value}}`` applied on top of the file's overrides
    :return: the :class:`Scenario`
    :raises ScenarioError: one clear line on any malformed input
    """
    path = resolve(name_or_path)
    ld = _Loader(path)
    doc = _read_yaml(path)
    if doc is None:
        ld.fail('empty file')
    doc = ld.mapping(doc, 'scenario', _TOP_KEYS)
    if 'version' not in doc:
        ld.fail('missing version (expected version: 1)')
    if doc['version'] != 1 or isinstance(doc['version'], bool):
        ld.fail(f'version: only version 1 is supported, got {doc["version"]!r}')
    name = doc.get('name', path.stem)
    description = doc.get('description', '')
    for key, val in (('name', name), ('description', description)):
        if not isinstance(val, str):
            ld.fail(f'{key}: expected a string, got {val!r}')
    if 'terrain' not in doc:
        ld.fail('missing terrain')
    start = ld.pose(doc.get('start'), 'start')
    goal = ld.pose(doc.get('goal'), 'goal')
    t = ld.mapping(doc['terrain'], 'terrain', _TERRAIN_KEYS | _TERRAIN_CONFIG_KEYS)
    sections = {}
    for sec in ('rover', 'planner', 'physics'):
        if doc.get(sec) is not None:
            sections[sec] = ld.mapping(doc[sec], sec, None)
    sections['terrain'] = {k: v for k, v in t.items() if k in _TERRAIN_CONFIG_KEYS}
    obstacles = doc.get('obstacles') or []
    if not isinstance(obstacles, list):
        ld.fail(f'obstacles: expected a list, got {type(obstacles).__name__}')
    try:
        config = KinoplanConfig.from_dict(sections)
        if overrides:
            config = KinoplanConfig.from_dict(overrides, base=config)
        terrain = build_terrain(obstacles=obstacles, config=config.terrain,
                                **_terrain_arrays(ld, t))
    except (TerrainError, ConfigError) as exc:
        ld.fail(exc.message)
    grid = terrain.grid
    for pose, what, code in ((start, 'start', ErrorCode.START_OUTSIDE_MAP),
                             (goal, 'goal', ErrorCode.GOAL_OUTSIDE_MAP)):
        if not grid.contains(pose.x, pose.y):
            xmin, xmax, ymin, ymax = grid.extent
            ld.fail(f'{what} ({pose.x:g}, {pose.y:g}) is outside the map '
                    f'[{xmin:g}, {xmax:g}] x [{ymin:g}, {ymax:g}] m', code)
    return Scenario(name, description, terrain, config, start, goal, path)


def describe(name_or_path) -> dict:
    """Name, description and grid size of a scenario without building its terrain.

    :param name_or_path: file path or built-in name
    :return: ``{'name', 'description', 'shape' (ny, nx), 'resolution' [m], 'size_m' (sx, sy)}``
    :raises ScenarioError: when the file cannot be read or lacks the basic keys
    """
    import numpy as np

    path = resolve(name_or_path)
    ld = _Loader(path)
    doc = ld.mapping(_read_yaml(path), 'scenario', None)
    t = ld.mapping(doc.get('terrain'), 'terrain', None)
    res = ld.number(t.get('resolution'), 'terrain.resolution')
    epath = ld.file(t.get('elevation'), 'terrain.elevation')
    if epath.suffix.lower() == '.npy':
        shape = tuple(np.load(epath, mmap_mode='r').shape)
    else:
        shape = load_image(epath)[0].shape
    if len(shape) != 2:
        ld.fail(f'terrain.elevation: expected a 2-D array, got shape {shape}')
    return {'name': str(doc.get('name', path.stem)), 'description': str(doc.get('description', '')),
            'shape': shape, 'resolution': res,
            'size_m': ((shape[1] - 1) * res, (shape[0] - 1) * res)}
