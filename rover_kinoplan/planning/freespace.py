"""Planar free space of the rover: inflated occupancy grid, fast footprint lookups, flood fill.

The high level tests every nominal arc against the rover footprint; calling the exact
disc-cover test (:meth:`Terrain.footprint_free`) for every sample would dominate the search,
so the occupancy grid (obstacle footprints ∪ traversability mask ∪ unknown heights) is
inflated once by a Euclidean distance transform and looked up per sample.  The same grid
answers "is the goal connected to the start at all?" by a flood fill (connected-component
labelling), which lets an enclosed goal fail at once instead of after the time limit.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from rover_kinoplan.config.rover import RoverConfig


def footprint_radius(rover: RoverConfig) -> float:
    """Radius of the disc that covers one axle with its two wheels [m].

    The footprint of the rover is covered by one such disc per axle, centred on the axle.

    :param rover: rover parameters
    :return: half the outer wheel-to-wheel width, widened by the wheel radius [m]
    """
    return math.hypot(0.5 * (rover.track + rover.wheel_width), rover.wheel_radius)


def axle_offsets(rover: RoverConfig) -> np.ndarray:
    """Body-frame x of each axle relative to the middle of the wheelbase, front first [m].

    :param rover: rover parameters
    :return: array (n_axles,)
    """
    n = rover.n_axles
    return np.array([(0.5 * (n - 1) - a) * rover.axle_spacing for a in range(n)])


class FreeSpace:
    """Inflated occupancy of a terrain for one rover.

    :param terrain: the terrain (``occupancy``, ``grid``)
    :param rover: rover parameters (footprint)
    """

    def __init__(self, terrain, rover: RoverConfig):
        self.terrain = terrain
        self.grid = terrain.grid
        self.radius = footprint_radius(rover)
        self.offsets = axle_offsets(rover)
        blocked = np.asarray(terrain.occupancy, bool) | ~np.isfinite(self.grid.elevation)
        r = self.grid.resolution
        # distance [m] from each sample to the nearest blocked sample (∞-like if none)
        if blocked.any():
            dist = ndimage.distance_transform_edt(~blocked) * r
        else:
            dist = np.full(blocked.shape, np.inf)
        # A blocked sample stands for a square of side r: subtract half a cell diagonal.
        self.clearance = dist - 0.5 * r * math.sqrt(2.0)
        ny, nx = blocked.shape
        # The map border is a wall for the footprint too.
        ii, jj = np.mgrid[0:ny, 0:nx]
        border = np.minimum.reduce([ii, jj, ny - 1 - ii, nx - 1 - jj]).astype(float) * r
        self.clearance = np.minimum(self.clearance, border)
        self.free = self.clearance >= self.radius
        self._labels, _ = ndimage.label(self.free)

    def index(self, x: float, y: float) -> tuple[int, int] | None:
        """Nearest grid sample (row i, column j) of a position, or None off the grid."""
        fi, fj = self.grid.world_to_index(x, y)
        i, j = int(round(float(fi))), int(round(float(fj)))
        ny, nx = self.free.shape
        if 0 <= i < ny and 0 <= j < nx:
            return i, j
        return None

    def point_free(self, x: float, y: float) -> bool:
        """Whether one footprint disc centred at (x, y) is clear (nearest grid sample).

        :param x: disc centre x [m]
        :param y: disc centre y [m]
        :return: False off the map, near blocked samples or near the map border
        """
        ij = self.index(x, y)
        return ij is not None and bool(self.free[ij])

    def pose_free(self, x: float, y: float, theta: float) -> bool:
        """Whether the rover footprint (one disc per axle) at pose (x, y, θ) is clear."""
        c, s = math.cos(theta), math.sin(theta)
        return all(self.point_free(x + o * c, y + o * s) for o in self.offsets)

    def connected(self, a, b) -> bool:
        """Whether two positions lie in the same connected free component (flood fill).

        :param a: (x, y) [m]
        :param b: (x, y) [m]
        :return: True when a disc path may exist (necessary, not sufficient, condition)
        """
        ia, ib = self.index(a[0], a[1]), self.index(b[0], b[1])
        if ia is None or ib is None:
            return False
        la, lb = self._labels[ia], self._labels[ib]
        return bool(la != 0 and la == lb)
