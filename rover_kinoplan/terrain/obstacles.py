"""Static obstacles B_i and their hierarchical disc covers DB_i (paper §2.1, docs/DESIGN.md §3).

Shapes: ``cylinder`` (center, radius, height), ``box`` (center, size [sx, sy], yaw, height),
``polygon`` prism (points, height).  Each has a planar footprint polygon and stands on the
terrain: ``base_z`` is the lowest terrain height under its footprint, its top is
``base_z + height``.

Disc cover: level 0 is one disc around the whole footprint; level l >= 1 splits the footprint's
bounding square into 2^l x 2^l cells (the finest level further, down to half the footprint's
short side, for thin shapes), keeps the cells that touch the footprint and covers each by its
circumscribed circle.  Every footprint point lies in a kept (closed) cell, so every level
covers the footprint.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from rover_kinoplan.errors import TerrainError


@dataclass(frozen=True)
class DiscCover:
    """Hierarchical disc cover of a footprint.

    :param levels: list of ``(centers (n, 2) [m], radii (n,) [m])``, coarse -> fine
    :param area_overhead: (area of the finest discs, unions not merged) / footprint area - 1 [-]
    """

    levels: tuple
    area_overhead: float

    @property
    def finest(self) -> tuple[np.ndarray, np.ndarray]:
        """(centers, radii) of the finest level."""
        return self.levels[-1]


@dataclass(frozen=True)
class Obstacle:
    """One static obstacle.

    :param shape: ``'cylinder'``, ``'box'`` or ``'polygon'``
    :param params: the validated shape parameters (center, radius, size, yaw, points)
    :param footprint: (k, 2) counter-clockwise polygon of the planar footprint [m]
    :param height: height above ``base_z`` [m]
    :param base_z: lowest terrain height under the footprint [m]
    :param cover: the disc cover of the footprint
    """

    shape: str
    params: dict
    footprint: np.ndarray
    height: float
    base_z: float
    cover: DiscCover

    @property
    def top_z(self) -> float:
        """World height of the obstacle top [m]."""
        return self.base_z + self.height

    @property
    def area(self) -> float:
        """Footprint area [m^2]."""
        return polygon_area(self.footprint)


_KEYS = {'cylinder': ('center', 'radius', 'height'),
         'box': ('center', 'size', 'yaw', 'height'),
         'polygon': ('points', 'height')}
_OPTIONAL = {'yaw'}


def polygon_area(poly: np.ndarray) -> float:
    """Signed area of a polygon (k, 2), positive when counter-clockwise [m^2]."""
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def points_in_polygon(pts: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Even-odd point-in-polygon test (boundary points may go either way).

    :param pts: (m, 2) query points [m]
    :param poly: (k, 2) polygon vertices [m]
    :return: (m,) bool
    """
    x, y = pts[:, 0:1], pts[:, 1:2]
    ax, ay = poly[:, 0], poly[:, 1]
    bx, by = np.roll(ax, -1), np.roll(ay, -1)
    crosses = (ay > y) != (by > y)
    with np.errstate(divide='ignore', invalid='ignore'):
        xint = ax + (y - ay) * (bx - ax) / (by - ay)
    return np.count_nonzero(crosses & (x < xint), axis=1) % 2 == 1


def _segments_intersect(p1, p2, q1, q2) -> np.ndarray:
    """Closed segment intersection for broadcastable arrays of endpoints (..., 2)."""
    def orient(a, b, c):
        return np.sign((b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1])
                       - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0]))

    def on_seg(a, b, c):   # c collinear with a-b: inside its bounding box?
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        return ((lo[..., 0] <= c[..., 0]) & (c[..., 0] <= hi[..., 0])
                & (lo[..., 1] <= c[..., 1]) & (c[..., 1] <= hi[..., 1]))
    o1, o2 = orient(p1, p2, q1), orient(p1, p2, q2)
    o3, o4 = orient(q1, q2, p1), orient(q1, q2, p2)
    general = (o1 != o2) & (o3 != o4)
    return (general | ((o1 == 0) & on_seg(p1, p2, q1)) | ((o2 == 0) & on_seg(p1, p2, q2))
            | ((o3 == 0) & on_seg(q1, q2, p1)) | ((o4 == 0) & on_seg(q1, q2, p2)))


def squares_touch_polygon(lo: np.ndarray, side: float, poly: np.ndarray) -> np.ndarray:
    """Which closed axis-aligned squares intersect a (closed) polygon.

    :param lo: (n, 2) lower-left corners [m]
    :param side: square side [m]
    :param poly: (k, 2) polygon [m]
    :return: (n,) bool
    """
    corners = np.stack([lo, lo + [side, 0.0], lo + [side, side], lo + [0.0, side]], axis=1)
    hit = points_in_polygon(corners.reshape(-1, 2), poly).reshape(-1, 4).any(axis=1)
    v = poly[None, :, :]
    inside_sq = ((v >= lo[:, None, :]) & (v <= lo[:, None, :] + side)).all(axis=2).any(axis=1)
    a, b = poly, np.roll(poly, -1, axis=0)
    c1 = corners[:, :, None, :]
    c2 = np.roll(corners, -1, axis=1)[:, :, None, :]
    cross = _segments_intersect(c1, c2, a[None, None], b[None, None]).any(axis=(1, 2))
    return hit | inside_sq | cross


def disc_cover(poly: np.ndarray, levels: int) -> DiscCover:
    """Hierarchical disc cover of a footprint polygon.

    :param poly: (k, 2) footprint [m]
    :param levels: number of levels (>= 1); level l >= 1 has up to 4^l discs (more at the
        finest level of a thin footprint)
    :return: the cover
    """
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    mid = 0.5 * (lo + hi)
    out = [(mid[None, :].copy(), np.array([float(np.max(np.linalg.norm(poly - mid, axis=1)))]))]
    side0 = float(np.max(hi - lo))
    corner = mid - 0.5 * side0
    short = float(np.min(hi - lo))
    for level in range(1, levels):
        side = side0 / 2 ** level
        if level == levels - 1:
            # thin shapes (walls): refine the last level down to half the short side, so the
            # finest discs hug the footprint instead of a row of discs far wider than it
            side = min(side, max(0.5 * short, side0 / 64.0))
        n = int(math.ceil(side0 / side - 1e-9))
        ii, jj = np.meshgrid(np.arange(n), np.arange(n), indexing='ij')
        cell_lo = corner + side * np.stack([jj.ravel(), ii.ravel()], axis=1)
        keep = squares_touch_polygon(cell_lo, side, poly)
        centers = cell_lo[keep] + 0.5 * side
        out.append((centers, np.full(len(centers), side * math.sqrt(0.5))))
    area = abs(polygon_area(poly))
    fine_r = out[-1][1]
    overhead = float(np.sum(np.pi * fine_r ** 2) / area - 1.0)
    for c, r in out:
        c.setflags(write=False)
        r.setflags(write=False)
    return DiscCover(tuple(out), overhead)


def _vec(where: str, v: Any, n: int | None = 2) -> np.ndarray:
    try:
        a = np.asarray(v, dtype=np.float64)
    except (TypeError, ValueError):
        raise TerrainError(f'{where}: expected numbers, got {v!r}') from None
    if (n is not None and a.shape != (n,)) or not np.isfinite(a).all():
        raise TerrainError(f'{where}: expected {n} finite numbers, got {v!r}')
    return a


def _positive(where: str, v: Any) -> float:
    if (isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real) or not math.isfinite(v)
            or v <= 0):
        raise TerrainError(f'{where}: expected a positive number [m], got {v!r}')
    return float(v)


def footprint_of(spec: Mapping[str, Any], where: str = 'obstacle',
                 segments: int = 32) -> tuple[str, dict, np.ndarray, float]:
    """Validate an obstacle specification and compute its footprint.

    :param spec: mapping as in the scenario file (``shape`` plus shape keys)
    :param where: prefix for error messages, e.g. ``obstacles[2]``
    :param segments: polygon sides of a cylinder footprint (circumscribed, so it contains the
        circle) [-]
    :return: ``(shape, params, footprint (k, 2) ccw, height)``
    :raises TerrainError: unknown shape/keys, missing or bad values, degenerate polygon
    """
    if not isinstance(spec, Mapping):
        raise TerrainError(f'{where}: expected a mapping, got {spec!r}')
    shape = spec.get('shape')
    if shape not in _KEYS:
        raise TerrainError(f'{where}.shape: expected one of {", ".join(_KEYS)}, got {shape!r}')
    allowed = set(_KEYS[shape]) | {'shape'}
    unknown = sorted(set(map(str, spec)) - allowed)
    if unknown:
        raise TerrainError(f'{where}: unknown key {unknown[0]!r} for a {shape}')
    missing = [k for k in _KEYS[shape] if k not in spec and k not in _OPTIONAL]
    if missing:
        raise TerrainError(f'{where}: missing {missing[0]} for a {shape}')
    height = _positive(f'{where}.height', spec['height'])
    if shape == 'cylinder':
        c = _vec(f'{where}.center', spec['center'])
        r = _positive(f'{where}.radius', spec['radius'])
        a = np.arange(segments) * (2 * math.pi / segments)
        rr = r / math.cos(math.pi / segments)
        poly = c + rr * np.stack([np.cos(a), np.sin(a)], axis=1)
        params = {'center': c, 'radius': r}
    elif shape == 'box':
        c = _vec(f'{where}.center', spec['center'])
        size = _vec(f'{where}.size', spec['size'])
        if (size <= 0).any():
            raise TerrainError(f'{where}.size: both sides must be positive, got {spec["size"]!r}')
        yaw = float(_vec(f'{where}.yaw', [spec.get('yaw', 0.0)], 1)[0])
        half = 0.5 * size
        local = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * half
        cy, sy = math.cos(yaw), math.sin(yaw)
        poly = c + local @ np.array([[cy, sy], [-sy, cy]])
        params = {'center': c, 'size': size, 'yaw': yaw}
    else:
        pts = np.asarray(spec['points'], dtype=object)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 3:
            raise TerrainError(f'{where}.points: expected >= 3 points [x, y], '
                               f'got {spec["points"]!r}')
        poly = _vec(f'{where}.points', spec['points'], None).reshape(-1, 2)
        if _self_intersects(poly):
            raise TerrainError(f'{where}.points: polygon edges cross each other')
        if abs(polygon_area(poly)) < 1e-9:
            raise TerrainError(f'{where}.points: polygon has zero area')
        params = {'points': poly.copy()}
    if polygon_area(poly) < 0:
        poly = poly[::-1].copy()
    return shape, params, np.ascontiguousarray(poly), height


def _self_intersects(poly: np.ndarray) -> bool:
    k = len(poly)
    a, b = poly, np.roll(poly, -1, axis=0)
    hit = _segments_intersect(a[:, None], b[:, None], a[None, :], b[None, :])
    idx = np.arange(k)
    gap = np.abs(idx[:, None] - idx[None, :])
    adjacent = (gap <= 1) | (gap == k - 1)
    return bool((hit & ~adjacent).any())


def make_obstacle(spec: Mapping[str, Any], height_fn, *, levels: int, where: str = 'obstacle',
                  segments: int = 32) -> Obstacle:
    """Build an :class:`Obstacle` standing on the terrain.

    :param spec: shape specification (see :func:`footprint_of`)
    :param height_fn: ``height(x, y)`` of the terrain, vectorised [m]
    :param levels: disc-cover levels
    :param where: prefix for error messages
    :param segments: polygon sides of a cylinder footprint
    :return: the obstacle
    :raises TerrainError: on bad specifications or a footprint off the known map
    """
    shape, params, poly, height = footprint_of(spec, where, segments)
    # terrain under the footprint: its vertices plus a 10 cm lattice of interior points
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    gx, gy = np.meshgrid(np.arange(lo[0], hi[0] + 0.1, 0.1), np.arange(lo[1], hi[1] + 0.1, 0.1))
    inner = np.stack([gx.ravel(), gy.ravel()], axis=1)
    pts = np.concatenate([poly, inner[points_in_polygon(inner, poly)]])
    z = np.asarray(height_fn(pts[:, 0], pts[:, 1]), dtype=np.float64)
    if not np.isfinite(z).all():
        raise TerrainError(f'{where}: footprint reaches outside the map or unknown terrain')
    for v in (poly, *(a for a in params.values() if isinstance(a, np.ndarray))):
        v.setflags(write=False)
    return Obstacle(shape, params, poly, height, float(z.min()), disc_cover(poly, levels))
