"""The assembled workspace model W (paper §2.1): :class:`Terrain` and :func:`build_terrain`."""

from __future__ import annotations

import math
from functools import cached_property

import numpy as np

from rover_kinoplan.config.terrain import TerrainConfig
from rover_kinoplan.errors import TerrainError
from rover_kinoplan.terrain.grid import ElevationGrid
from rover_kinoplan.terrain.obstacles import Obstacle, make_obstacle, points_in_polygon
from rover_kinoplan.terrain.regions import RegionClass, RegionTable
from rover_kinoplan.terrain.spheres import SphereModel, build_spheres


class Terrain:
    """Immutable terrain + workspace (built by :func:`build_terrain`; the node swaps whole
    terrains by reference).

    :ivar grid: :class:`~.grid.ElevationGrid`: ``elevation`` (ny, nx) [m], NaN = unknown,
        ``resolution`` [m], ``origin`` (x0, y0) [m]; bilinear ``height(x, y)``, ``normal``,
        ``slope`` [rad], ``contains``, ``world_to_index``, ``extent``
    :ivar regions: :class:`~.regions.RegionTable`: ``labels`` (ny, nx), ``classes``
        {label: RegionClass(name, mu_static, mu_kinetic, sticky, deformable)}, per-cell
        ``mu_static`` / ``mu_kinetic`` (ny, nx), ``deformable_mask``, ``soil_modulus``
        [N/m³] / ``soil_damping`` [N·s/m³] (ny, nx), 0 on rigid ground
    :ivar spheres: :class:`~.spheres.SphereModel`: one sphere per sample (k = i·nx + j),
        ``centers`` (ny·nx, 3) [m], ``radius`` [m], ``valid`` (ny·nx,), ``max_gap_m``
    :ivar obstacles: tuple of :class:`~.obstacles.Obstacle` (shape, footprint (k, 2),
        height above the terrain [m], base_z, disc ``cover``)
    :ivar occupancy: (ny, nx) bool: obstacle footprints ∪ traversability mask
    """

    def __init__(self, grid: ElevationGrid, regions: RegionTable, spheres: SphereModel,
                 obstacles: tuple[Obstacle, ...],
                 blocked: np.ndarray, occupancy: np.ndarray, config: TerrainConfig):
        self.grid = grid
        self.regions = regions
        self.spheres = spheres
        self.obstacles = obstacles
        self._blocked = blocked          # traversability mask ∪ unknown samples (no obstacles)
        self.occupancy = occupancy
        self.config = config

    @cached_property
    def obstacle_world(self):
        """The obstacles alone as fcl shapes
        (:class:`~rover_kinoplan.terrain.collision.ObstacleWorld`), built on first use — by
        the planner's final body check, and only on terrains with obstacles."""
        from rover_kinoplan.terrain.collision import ObstacleWorld
        return ObstacleWorld(self.obstacles)

    @cached_property
    def collision(self):
        """The fcl :class:`~rover_kinoplan.terrain.collision.CollisionWorld`, obstacles and
        terrain spheres (built lazily; the tests' distance oracle, unused by planning)."""
        from rover_kinoplan.terrain.collision import CollisionWorld
        return CollisionWorld(self.obstacle_world, self.spheres)

    @property
    def blocked(self) -> np.ndarray:
        """(ny, nx) bool: traversability-mask and unknown samples (obstacles excluded)."""
        return self._blocked

    def is_known(self, x, y):
        """True where (x, y) is on the map and its surrounding four samples are known."""
        return self.grid.is_known(x, y)

    @property
    def max_gap_m(self) -> float:
        """Sphere-model fidelity [m] (see :class:`SphereModel`)."""
        return self.spheres.max_gap_m

    def footprint_free(self, x: float, y: float, radius: float) -> bool:
        """Whether a disc of ``radius`` at (x, y) is clear of obstacles and blocked cells.

        Obstacles are tested level by level on their disc covers (a miss at any level clears
        that obstacle; a hit at the finest level blocks).  Blocked samples (traversability mask,
        unknown heights) count as squares of side r around the sample.

        :param x: disc centre x [m]
        :param y: disc centre y [m]
        :param radius: disc radius [m], >= 0
        :return: False when the disc leaves the map or touches anything occupied
        """
        if not bool(self.grid.contains(x, y)):
            return False
        p = np.array([x, y], dtype=np.float64)
        for ob in self.obstacles:
            for centers, radii in ob.cover.levels:
                d = np.hypot(centers[:, 0] - p[0], centers[:, 1] - p[1])
                if not (d < radii + radius).any():
                    break
            else:
                return False
        return not self._blocked_near(p, radius)

    def _blocked_near(self, p: np.ndarray, radius: float) -> bool:
        g = self.grid
        r = g.resolution
        fi, fj = g.world_to_index(p[0], p[1])
        reach = radius / r + 1.0
        ny, nx = g.shape
        i0, i1 = max(0, int(math.floor(fi - reach))), min(ny, int(math.ceil(fi + reach)) + 1)
        j0, j1 = max(0, int(math.floor(fj - reach))), min(nx, int(math.ceil(fj + reach)) + 1)
        win = self._blocked[i0:i1, j0:j1]
        if not win.any():
            return False
        ii, jj = np.nonzero(win)
        sx, sy = g.index_to_world(ii + i0, jj + j0)
        # distance from the disc centre to each blocked sample's square of side r
        dx = np.maximum(np.abs(sx - p[0]) - 0.5 * r, 0.0)
        dy = np.maximum(np.abs(sy - p[1]) - 0.5 * r, 0.0)
        return bool((np.hypot(dx, dy) < radius).any())

    def summary(self) -> dict:
        """Numbers describing the terrain (for ``show`` and benchmarks)."""
        ny, nx = self.grid.shape
        xmin, xmax, ymin, ymax = self.grid.extent
        return {
            'shape': (ny, nx), 'resolution_m': self.grid.resolution,
            'size_m': (xmax - xmin, ymax - ymin),
            'z_range_m': (float(np.nanmin(self.grid.elevation)),
                          float(np.nanmax(self.grid.elevation))),
            'regions': {k: (c.name, n) for (k, c), n in
                        zip(self.regions.classes.items(), self.regions.cell_counts().values())},
            'obstacles': len(self.obstacles),
            'sphere_radius_m': self.spheres.radius, 'max_gap_m': self.spheres.max_gap_m,
            'cover_overhead': [ob.cover.area_overhead for ob in self.obstacles],
        }


def _traversability_mask(traversability, shape) -> np.ndarray:
    if traversability is None:
        return np.zeros(shape, dtype=bool)
    t = np.asarray(traversability)
    if t.shape != tuple(shape):
        raise TerrainError(f'traversability: shape {t.shape} differs from elevation shape '
                           f'{tuple(shape)}')
    if t.dtype == bool:
        return t.copy()
    if not np.issubdtype(t.dtype, np.number):
        raise TerrainError(f'traversability: expected bool or occupancy values, '
                           f'got dtype {t.dtype}')
    return t >= 100     # OccupancyGrid convention: 100 = obstacle, -1 = unknown, 0 = free


def build_terrain(elevation, resolution: float, origin=(0.0, 0.0), *, labels=None,
                  classes=None, default=None, obstacles=(), traversability=None,
                  config: TerrainConfig = TerrainConfig()) -> Terrain:
    """Assemble a :class:`Terrain` from arrays.

    :param elevation: heights (ny, nx) [m], NaN = unknown
    :param resolution: grid spacing [m]
    :param origin: world (x, y) of sample [0, 0] [m]
    :param labels: region labels (ny, nx) int, or None (all default)
    :param classes: ``{label: {name, mu_static, mu_kinetic, sticky?, deformable?}}``
    :param default: class of label 0 (mapping or RegionClass); default from ``config``
    :param obstacles: obstacle specifications (mappings as in the scenario file)
    :param traversability: (ny, nx) bool mask or occupancy values (>= 100 = obstacle)
    :param config: terrain parameters (sphere radius, disc levels, ...)
    :return: the terrain
    :raises TerrainError: on any inconsistent input
    """
    grid = ElevationGrid(elevation, resolution, origin)
    if grid.elevation.size > config.max_cells:
        raise TerrainError(f'elevation: {grid.elevation.size} cells exceed terrain.max_cells '
                           f'{config.max_cells}')
    if not np.isfinite(grid.elevation).any():
        raise TerrainError('elevation: every sample is unknown (NaN)')
    if default is None:
        default = RegionClass('default', config.mu_static, config.mu_kinetic)
    regions = RegionTable(labels, classes, default, grid.shape, grid.resolution)
    spheres = build_spheres(grid, config.sphere_radius, config.gap_oversample)
    if isinstance(obstacles, (str, bytes)) or not hasattr(obstacles, '__iter__'):
        raise TerrainError(f'obstacles: expected a list, got {obstacles!r}')
    obs = tuple(ob if isinstance(ob, Obstacle) else
                make_obstacle(ob, grid.height, levels=config.disc_levels,
                              where=f'obstacles[{n}]', segments=config.cylinder_segments)
                for n, ob in enumerate(obstacles))
    blocked = _traversability_mask(traversability, grid.shape) | ~np.isfinite(grid.elevation)
    occupancy = blocked.copy()
    ny, nx = grid.shape
    jj, ii = np.meshgrid(np.arange(nx), np.arange(ny))
    sx, sy = grid.index_to_world(ii, jj)
    x0, y0 = grid.origin
    res = grid.resolution
    for ob in obs:
        lo, hi = ob.footprint.min(axis=0), ob.footprint.max(axis=0)
        # the samples of the footprint's bounding box, found in the rows and columns around
        # it (one sample wider each side against rounding) instead of over the whole map
        j0 = max(0, int(math.floor((lo[0] - x0) / res)) - 1)
        j1 = min(nx, int(math.ceil((hi[0] - x0) / res)) + 2)
        i0 = max(0, int(math.floor((lo[1] - y0) / res)) - 1)
        i1 = min(ny, int(math.ceil((hi[1] - y0) / res)) + 2)
        if j1 <= j0 or i1 <= i0:
            continue
        wx, wy = sx[i0:i1, j0:j1], sy[i0:i1, j0:j1]
        box = (wx >= lo[0]) & (wx <= hi[0]) & (wy >= lo[1]) & (wy <= hi[1])
        pts = np.stack([wx[box], wy[box]], axis=1)
        occupancy[i0:i1, j0:j1][box] |= points_in_polygon(pts, ob.footprint)
    blocked.setflags(write=False)
    occupancy.setflags(write=False)
    return Terrain(grid, regions, spheres, obs, blocked, occupancy, config)
