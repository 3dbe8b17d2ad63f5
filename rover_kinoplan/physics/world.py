"""Terrain packed into flat arrays for the compiled kernels.

:func:`pack_terrain` reads a :class:`~rover_kinoplan.terrain.Terrain` once and keeps only
contiguous numpy arrays; the kernels never
touch Python objects.  Layout (slot names in :mod:`.layout`):

- ``tp`` (T_SIZE,): x0, y0, resolution, nx, ny, sphere radius, obstacles, bound half-width W
  [samples]
- ``surf`` (ny·nx, 5): the surface the wheels touch, per sample: elevation [m] (NaN =
  unknown; bilinear in between), μ_s, μ_k, soil modulus k_s [N/m³] (0 = rigid), soil damping
  c_s [N·s/m³]
- ``sph`` (ny·nx, 5): sphere centre (3) [m] (the body-clearance distance of the
  ``collision`` constraint), and over the (2W+1) × (2W+1) samples around it: the highest
  valid sphere centre z [m] and the largest horizontal offset of a valid sphere centre from
  its grid point (max of |Δx|, |Δy|) [m]; ``sphi`` (ny·nx, 2) int64: valid, sticky; sample
  k = i·nx + j as in the terrain
- ``obs`` (m, 8): per coarse disc of an obstacle: cx, cy, r [m], top z [m], first fine disc,
  fine disc count, first footprint vertex, vertex count; ``obs_fine`` (f + v, 3): the
  finest-level discs cx, cy, r [m], then the footprint polygon vertices x, y, 0 [m]
- ``obk`` (5,): the obstacle buckets: x0, y0 of the first bucket [m], bucket side [m],
  buckets along x and y; ``obk_start`` (nbx·nby + 1,) int64 and ``obk_list`` int64: the
  obstacles of bucket q are ``obk_list[obk_start[q]:obk_start[q + 1]]``, ascending.  An
  obstacle is in every bucket within :data:`OBSTACLE_QUERY_REACH` of its bounding disc, so
  a wheel or the body, asking from inside one bucket for what may lie within that reach of
  it, reads one short list instead of every obstacle (a step on a map with 400 boulders
  cost 4× one without them); the kernels fall back to every obstacle when they need more
  reach or ask from outside the buckets, so the answer is always the full scan's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy.ndimage import maximum_filter

from rover_kinoplan.config.rover import RoverConfig
from rover_kinoplan.physics import layout as L


class KernelTerrain(NamedTuple):
    """The packed terrain as the compiled kernels read it: one named tuple of arrays (the
    ``ter`` argument of every kernel; shapes and units in the module docstring).

    Read-only for the kernels, so one instance is shared by every thread.
    """

    tp: np.ndarray
    surf: np.ndarray
    sph: np.ndarray
    sphi: np.ndarray
    obs: np.ndarray
    obs_fine: np.ndarray
    obk: np.ndarray
    obk_start: np.ndarray
    obk_list: np.ndarray


#: side of an obstacle bucket [m]
OBSTACLE_BUCKET = 1.0
#: reach a bucket list covers around its bucket [m]: the default wheel radius (0.2 m) and
#: the body footprint's half diagonal plus the clearance cap (0.61 + 0.05 m) are within it
OBSTACLE_QUERY_REACH = 1.0


@dataclass(frozen=True)
class PackedTerrain:
    """A terrain packed for the physics: the kernels' arrays and the terrain they came from.

    :param arrays: what compiled code reads (:class:`KernelTerrain`)
    :param terrain: the :class:`~rover_kinoplan.terrain.Terrain` (for Python-side helpers
        such as placing the rover on the bilinear surface)
    """

    arrays: KernelTerrain
    terrain: object = None

    @property
    def resolution(self) -> float:
        """Grid resolution [m]."""
        return float(self.arrays.tp[L.T_RES])

    @property
    def origin(self) -> tuple[float, float]:
        """World (x, y) of sample [0, 0] [m]."""
        return float(self.arrays.tp[L.T_X0]), float(self.arrays.tp[L.T_Y0])


def bound_half_width(resolution: float, sphere_radius: float, wheel_radius: float) -> int:
    """Half-width W [samples] of the neighbourhood the sphere bounds cover: one neighbourhood
    spans R + r_s each side of its centre; the body-clearance window under the box is covered
    by several.

    :param resolution: grid spacing [m]
    :param sphere_radius: r_s [m]
    :param wheel_radius: R [m]
    """
    return int(math.ceil((wheel_radius + sphere_radius) / resolution)) + 2


def _sphere_bounds(centers, valid, shape, resolution, origin, w):
    """The two neighbourhood bounds of ``sph`` (columns SPH_ZB, SPH_OFFB), each (ny·nx,)."""
    ny, nx = shape
    c = np.asarray(centers, dtype=np.float64).reshape(ny, nx, 3)
    ok = np.asarray(valid, dtype=bool).reshape(ny, nx)
    z = np.where(ok, c[..., 2], -np.inf)
    gx = origin[0] + resolution * np.arange(nx)[None, :]
    gy = origin[1] + resolution * np.arange(ny)[:, None]
    off = np.where(ok, np.maximum(np.abs(c[..., 0] - gx), np.abs(c[..., 1] - gy)), 0.0)
    size = 2 * w + 1
    zb = maximum_filter(z, size=size, mode='constant', cval=-np.inf)
    ob = maximum_filter(off, size=size, mode='constant', cval=0.0)
    return zb.reshape(-1), ob.reshape(-1)


def pack_terrain(terrain, wheel_radius: float | None = None) -> PackedTerrain:
    """Pack a terrain for the kernels.

    :param terrain: :class:`~rover_kinoplan.terrain.Terrain`
    :param wheel_radius: wheel radius R [m] the sphere bounds are sized for (default: the
        default rover's); any other wheel is simulated exactly too, with looser bounds
    :return: the packed terrain
    """
    grid, regions, spheres = terrain.grid, terrain.regions, terrain.spheres
    ny, nx = grid.shape
    n = ny * nx
    tp = np.zeros(L.T_SIZE)
    tp[L.T_X0], tp[L.T_Y0] = grid.origin
    tp[L.T_RES] = grid.resolution
    tp[L.T_NX], tp[L.T_NY] = nx, ny
    tp[L.T_SPHERE_R] = spheres.radius
    surf = np.zeros((n, L.SF_SIZE))
    surf[:, L.SF_Z] = np.asarray(grid.elevation, dtype=np.float64).reshape(-1)
    surf[:, L.SF_MU_S] = np.asarray(regions.mu_static, dtype=np.float64).reshape(-1)
    surf[:, L.SF_MU_K] = np.asarray(regions.mu_kinetic, dtype=np.float64).reshape(-1)
    surf[:, L.SF_SOIL_K] = np.asarray(regions.soil_modulus, dtype=np.float64).reshape(-1)
    surf[:, L.SF_SOIL_C] = np.asarray(regions.soil_damping, dtype=np.float64).reshape(-1)
    sph = np.zeros((n, L.SPH_SIZE))
    sph[:, :3] = np.nan_to_num(np.asarray(spheres.centers, dtype=np.float64), nan=-1e9)
    if wheel_radius is None:
        wheel_radius = RoverConfig().wheel_radius
    w = bound_half_width(grid.resolution, spheres.radius, wheel_radius)
    tp[L.T_BOUND_W] = w
    sph[:, L.SPH_ZB], sph[:, L.SPH_OFFB] = _sphere_bounds(
        sph[:, :3], spheres.valid, (ny, nx), grid.resolution, grid.origin, w)
    sphi = np.zeros((n, 2), dtype=np.int64)
    sphi[:, L.SPI_VALID] = np.asarray(spheres.valid, dtype=bool).reshape(-1)
    sphi[:, L.SPI_STICKY] = np.asarray(regions.sticky, dtype=bool).reshape(-1)
    obs_rows, fine, polys = [], [], []
    for ob in terrain.obstacles:
        centers, radii = ob.cover.levels[0]
        fc, fr = ob.cover.levels[-1]
        top = float(ob.base_z + ob.height)
        first = len(fine)
        for c, r in zip(np.asarray(fc).reshape(-1, 2), np.asarray(fr).reshape(-1)):
            fine.append([c[0], c[1], r])
        poly = np.asarray(ob.footprint, dtype=np.float64).reshape(-1, 2)
        centers = np.asarray(centers).reshape(-1, 2)
        if len(centers) == 1:
            c, r = centers[0], float(np.asarray(radii).reshape(-1)[0])
        else:          # one bounding disc per obstacle: the footprint's bounding-box centre
            c = 0.5 * (poly.min(axis=0) + poly.max(axis=0))
            r = float(np.max(np.hypot(*(poly - c).T)))
        # padded so that the fine discs (which overhang the footprint) stay inside it
        r = max(r, float(np.max(np.hypot(*(np.asarray(fc).reshape(-1, 2) - c).T)
                                + np.asarray(fr).reshape(-1))))
        obs_rows.append([c[0], c[1], r, top, first, len(fr), len(polys), len(poly)])
        polys.extend([p[0], p[1], 0.0] for p in poly)
    obs = np.array(obs_rows, dtype=np.float64).reshape(-1, L.OB_SIZE)
    n_fine = len(fine)
    obs[:, L.OB_POLY] += n_fine
    obs_fine = np.array(fine + polys, dtype=np.float64).reshape(-1, 3)
    tp[L.T_NOBS] = len(obs)
    obk, obk_start, obk_list = _obstacle_buckets(obs, grid)
    return PackedTerrain(KernelTerrain(tp, surf, sph, sphi, obs, obs_fine, obk, obk_start,
                                       obk_list), terrain)


def _obstacle_buckets(obs: np.ndarray, grid) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Buckets of :data:`OBSTACLE_BUCKET` side over the map; obstacle b is listed in every
    bucket whose square comes within its bounding radius + :data:`OBSTACLE_QUERY_REACH` of
    its centre (a box test: a superset, which only lengthens the lists).

    :param obs: the ``obs`` rows (m, 8)
    :param grid: the elevation grid (its extent sets the bucket grid)
    :return: ``(obk (5,), obk_start (nbx·nby + 1,) int64, obk_list (k,) int64)``
    """
    ny, nx = grid.shape
    x0, y0 = grid.origin
    res = grid.resolution
    side = OBSTACLE_BUCKET
    nbx = max(1, int(math.ceil((nx - 1) * res / side)) + 1)
    nby = max(1, int(math.ceil((ny - 1) * res / side)) + 1)
    lists = [[] for _ in range(nbx * nby)]
    for b in range(len(obs)):
        reach = obs[b, 2] + OBSTACLE_QUERY_REACH
        j0 = max(0, int(math.floor((obs[b, 0] - reach - x0) / side)))
        j1 = min(nbx - 1, int(math.floor((obs[b, 0] + reach - x0) / side)))
        i0 = max(0, int(math.floor((obs[b, 1] - reach - y0) / side)))
        i1 = min(nby - 1, int(math.floor((obs[b, 1] + reach - y0) / side)))
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                lists[i * nbx + j].append(b)
    start = np.zeros(nbx * nby + 1, dtype=np.int64)
    start[1:] = np.cumsum([len(q) for q in lists])
    flat = np.array([b for q in lists for b in q], dtype=np.int64)
    return np.array([x0, y0, side, nbx, nby], dtype=np.float64), start, flat
