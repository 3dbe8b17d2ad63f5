"""Terrain regions T_i (docs/DESIGN.md §3): a label per cell and a table of physical properties.

Label 0 (or any cell whose label has no class) is not allowed silently: every label that
appears in the array must be 0 (the default class) or a declared class.
"""

from __future__ import annotations

import math
import numbers
import warnings
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from rover_kinoplan.errors import TerrainError

#: label of cells outside any declared class
DEFAULT_LABEL = 0


@dataclass(frozen=True)
class Deformable:
    """Visco-elastic soil of a deformable region, per unit area (a Winkler bed of
    Kelvin–Voigt columns: pressure p = k_s·z + c_s·ż, docs/DESIGN.md §4).

    :param modulus: soil modulus k_s: pressure per sinkage [N/m³]
    :param damping: soil damping c_s: pressure per sinking speed [N·s/m³]
    """

    modulus: float
    damping: float


@dataclass(frozen=True)
class RegionClass:
    """Physical properties of one region class.

    :param name: human-readable name
    :param mu_static: static Coulomb friction coefficient [-]
    :param mu_kinetic: kinetic Coulomb friction coefficient [-], <= mu_static
    :param sticky: True = bounded tangential spring contact, False = purely kinetic friction
    :param deformable: soil properties, or None for rigid ground
    """

    name: str
    mu_static: float
    mu_kinetic: float
    sticky: bool = True
    deformable: Deformable | None = None

    @property
    def slippery(self) -> bool:
        """True for (near) frictionless ground, mu_static < 0.05."""
        return self.mu_static < 0.05


_CLASS_KEYS = {'name', 'mu_static', 'mu_kinetic', 'sticky', 'deformable'}
_DEFORM_KEYS = ('modulus', 'damping')
#: the retired per-particle form (stiffness [N/m], damping [N·s/m] per grid sample)
_LEGACY_DEFORM_KEYS = ('stiffness', 'damping', 'particle_mass')


def _deformable(deform: Mapping[str, Any], where: str, resolution: float | None) -> Deformable:
    """Validate a ``deformable`` mapping; the retired per-particle form is converted."""
    keys = set(map(str, deform))
    legacy = 'modulus' not in keys and keys & {'stiffness', 'particle_mass'}
    expected = _LEGACY_DEFORM_KEYS if legacy else _DEFORM_KEYS
    unknown = sorted(keys - set(expected))
    if unknown:
        raise TerrainError(f'{where}.deformable: unknown key {unknown[0]!r} '
                           f'(known: {", ".join(_DEFORM_KEYS)})')
    missing = [k for k in expected if k not in deform]
    if missing:
        raise TerrainError(f'{where}.deformable: missing {missing[0]}')
    vals = {k: _number(f'{where}.deformable.{k}', deform[k], positive=(k != 'damping'))
            for k in expected}
    if not legacy:
        return Deformable(vals['modulus'], vals['damping'])
    if resolution is None:
        raise TerrainError(f'{where}.deformable: the per-particle form {{stiffness, damping, '
                           'particle_mass}} needs the grid resolution; give {modulus, damping} '
                           'per unit area instead')
    # one particle stood for one sample, i.e. an area r² of soil
    area = resolution * resolution
    soil = Deformable(vals['stiffness'] / area, vals['damping'] / area)
    warnings.warn(f'{where}.deformable: {{stiffness, damping, particle_mass}} per particle is '
                  f'retired; read as modulus = stiffness / r² = {soil.modulus:.6g} N/m³ and '
                  f'damping = {soil.damping:.6g} N·s/m³ at r = {resolution:g} m '
                  '(particle_mass is ignored); write {modulus, damping} instead',
                  FutureWarning, stacklevel=2)
    return soil


def _number(where: str, value: Any, *, positive: bool = False) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TerrainError(f'{where}: expected a number, got {value!r}')
    v = float(value)
    if not math.isfinite(v) or v < 0 or (positive and v == 0):
        raise TerrainError(f'{where}: must be a finite {"positive" if positive else "non-negative"}'
                           f' number, got {value!r}')
    return v


def region_class(spec: Mapping[str, Any] | RegionClass, where: str, name: str,
                 resolution: float | None = None) -> RegionClass:
    """Validate one class specification.

    :param spec: mapping with ``mu_static``, ``mu_kinetic`` and optional ``name``, ``sticky``,
        ``deformable: {modulus [N/m³], damping [N·s/m³]}``; or a ready :class:`RegionClass`
    :param where: prefix of error messages, e.g. ``regions.classes.2``
    :param name: name used when ``spec`` has none
    :param resolution: grid spacing [m]; converts the retired per-particle ``deformable``
        form ``{stiffness [N/m], damping [N·s/m], particle_mass}`` (with a FutureWarning)
    :return: the class
    :raises TerrainError: on unknown keys or bad values
    """
    if isinstance(spec, RegionClass):
        return spec
    if not isinstance(spec, Mapping):
        raise TerrainError(f'{where}: expected a mapping, got {spec!r}')
    unknown = sorted(set(map(str, spec)) - _CLASS_KEYS)
    if unknown:
        raise TerrainError(f'{where}: unknown key {unknown[0]!r} '
                           f'(known: {", ".join(sorted(_CLASS_KEYS))})')
    for key in ('mu_static', 'mu_kinetic'):
        if key not in spec:
            raise TerrainError(f'{where}: missing {key}')
    mu_s = _number(f'{where}.mu_static', spec['mu_static'])
    mu_k = _number(f'{where}.mu_kinetic', spec['mu_kinetic'])
    if mu_k > mu_s:
        raise TerrainError(f'{where}: mu_kinetic {mu_k} exceeds mu_static {mu_s}')
    sticky = spec.get('sticky', True)
    if isinstance(sticky, np.bool_):
        sticky = bool(sticky)
    if not isinstance(sticky, bool):
        raise TerrainError(f'{where}.sticky: expected true/false, got {sticky!r}')
    deform = spec.get('deformable')
    if deform is not None:
        if isinstance(deform, Deformable):
            pass
        elif not isinstance(deform, Mapping):
            raise TerrainError(f'{where}.deformable: expected a mapping, got {deform!r}')
        else:
            deform = _deformable(deform, where, resolution)
    return RegionClass(str(spec.get('name', name)), mu_s, mu_k, sticky, deform)


class RegionTable:
    """Region label per sample and the per-sample property arrays derived from it.

    :param labels: int array (ny, nx), or None (everything default)
    :param classes: ``{label: RegionClass or mapping}`` for labels != 0
    :param default: class of label 0 (a mapping or RegionClass)
    :param shape: grid shape (ny, nx) the labels must have
    :param resolution: grid spacing [m] (converts retired ``deformable`` forms)
    :raises TerrainError: on a shape mismatch, a negative or undefined label
    """

    def __init__(self, labels, classes, default: RegionClass, shape: tuple[int, int],
                 resolution: float | None = None):
        if labels is None:
            labels = np.zeros(shape, dtype=np.int32)
        labels = np.asarray(labels)
        if not np.issubdtype(labels.dtype, np.integer):
            raise TerrainError(f'regions.labels: must hold integers, got dtype {labels.dtype}')
        if labels.shape != tuple(shape):
            raise TerrainError(f'regions.labels: shape {labels.shape} differs from elevation shape '
                               f'{tuple(shape)}')
        table: dict[int, RegionClass] = {DEFAULT_LABEL: region_class(default, 'regions.default',
                                                                     'default', resolution)}
        for key, spec in (classes or {}).items():
            try:
                label = int(key)
            except (TypeError, ValueError):
                raise TerrainError(f'regions.classes: label {key!r} is not an integer') from None
            if label <= 0 or label > np.iinfo(np.int32).max:
                raise TerrainError(f'regions.classes: label {label} must be a positive integer '
                                   '(0 is the default class)')
            table[label] = region_class(spec, f'regions.classes.{label}', f'class{label}',
                                        resolution)
        present = np.unique(labels)
        undefined = [int(v) for v in present if int(v) not in table]
        if undefined:
            raise TerrainError(f'regions.labels: label {undefined[0]} is not defined in '
                               f'regions.classes')
        self.labels = np.ascontiguousarray(labels, dtype=np.int32)
        self.classes = table
        keys = np.array(sorted(table))
        idx = np.searchsorted(keys, self.labels)
        pick = lambda f: np.array([f(table[int(k)]) for k in keys])[idx]  # noqa: E731
        self.mu_static = pick(lambda c: c.mu_static).astype(np.float64)
        self.mu_kinetic = pick(lambda c: c.mu_kinetic).astype(np.float64)
        self.sticky = pick(lambda c: c.sticky).astype(bool)
        self.deformable_mask = pick(lambda c: c.deformable is not None).astype(bool)
        self.soil_modulus = pick(lambda c: c.deformable.modulus if c.deformable else 0.0
                                 ).astype(np.float64)
        self.soil_damping = pick(lambda c: c.deformable.damping if c.deformable else 0.0
                                 ).astype(np.float64)
        for arr in (self.labels, self.mu_static, self.mu_kinetic, self.sticky,
                    self.deformable_mask, self.soil_modulus, self.soil_damping):
            arr.setflags(write=False)

    @property
    def slippery_mask(self) -> np.ndarray:
        """(ny, nx) bool: cells of slippery classes."""
        return np.isin(self.labels, [k for k, c in self.classes.items() if c.slippery])

    def class_at(self, i: int, j: int) -> RegionClass:
        """Class of sample (i, j)."""
        return self.classes[int(self.labels[i, j])]

    def cell_counts(self) -> dict[int, int]:
        """Number of samples per label, for every declared class."""
        return {k: int(np.count_nonzero(self.labels == k)) for k in self.classes}
