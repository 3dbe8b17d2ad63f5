"""Traversability grids <-> masks: ``nav_msgs/OccupancyGrid`` (100 = obstacle).

Decoding validates the grid and raises :class:`~rover_kinoplan.errors.TerrainError` with one
line naming the problem; :meth:`OccupancyMask.on_grid` resamples onto the terrain grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from nav_msgs.msg import MapMetaData, OccupancyGrid

from rover_kinoplan.errors import TerrainError
from rover_kinoplan.ros.conversions.cloud import check_bound, check_frame, check_resolution

#: occupancy value marking an obstacle (nav_msgs convention)
OBSTACLE = 100


@dataclass(frozen=True)
class OccupancyMask:
    """A decoded traversability grid: ``blocked[i, j]`` at world (ox + j*r, oy + i*r)."""

    blocked: np.ndarray
    resolution: float
    origin: tuple[float, float]

    def on_grid(self, shape: tuple[int, int], resolution: float,
                origin: tuple[float, float]) -> np.ndarray:
        """Resample onto a terrain grid (nearest cell; outside the mask = free).

        :return: (ny, nx) bool, True = obstacle
        """
        ny, nx = shape
        xs = origin[0] + resolution * np.arange(nx)
        ys = origin[1] + resolution * np.arange(ny)
        # cell (i, j) covers [o + j r, o + (j + 1) r); the epsilon keeps samples lying on a
        # cell border (up to rounding) in the cell they start
        j = np.floor((xs - self.origin[0]) / self.resolution + 1e-9).astype(np.int64)
        i = np.floor((ys - self.origin[1]) / self.resolution + 1e-9).astype(np.int64)
        mh, mw = self.blocked.shape
        vj, vi = (j >= 0) & (j < mw), (i >= 0) & (i < mh)
        out = np.zeros(shape, dtype=bool)
        sub = self.blocked[np.clip(i, 0, mh - 1)][:, np.clip(j, 0, mw - 1)]
        out[:] = sub & vi[:, None] & vj[None, :]
        return out


def occupancy_to_mask(msg: OccupancyGrid, frame: str, max_cells: int) -> OccupancyMask:
    """Decode and validate a traversability grid (100 = obstacle, -1 unknown, 0..99 free).

    The resolution must lie within :data:`~.cloud.RESOLUTION_RANGE`, the origin within
    :data:`~.cloud.COORD_LIMIT` of zero.

    :raises TerrainError: one line naming the problem
    """
    check_frame(msg.header.frame_id, frame, 'traversability grid')
    info = msg.info
    r = float(info.resolution)
    check_resolution('traversability grid', 'info.resolution', r)
    if info.width == 0 or info.height == 0:
        raise TerrainError(f'traversability grid: zero size ({info.height} x {info.width})')
    if info.width * info.height > max_cells:
        raise TerrainError(f'traversability grid: {info.height} x {info.width} cells exceed '
                           f'node.max_terrain_cells = {max_cells}')
    if len(msg.data) != info.width * info.height:
        raise TerrainError(f'traversability grid: data length {len(msg.data)} != '
                           f'{info.height} x {info.width}')
    o = info.origin
    vals = (o.position.x, o.position.y, o.orientation.z, o.orientation.w)
    if not all(math.isfinite(v) for v in vals):
        raise TerrainError('traversability grid: non-finite origin')
    check_bound('traversability grid', 'info.origin.position.x', o.position.x)
    check_bound('traversability grid', 'info.origin.position.y', o.position.y)
    if abs(o.orientation.x) > 1e-6 or abs(o.orientation.y) > 1e-6 or \
            abs(o.orientation.z) > 1e-6 or abs(abs(o.orientation.w) - 1.0) > 1e-6:
        raise TerrainError('traversability grid: rotated origins are not supported '
                           '(orientation must be identity)')
    data = np.asarray(msg.data, dtype=np.int16).reshape(info.height, info.width)
    if ((data < -1) | (data > 100)).any():
        raise TerrainError('traversability grid: values must lie in -1..100')
    return OccupancyMask(data >= OBSTACLE, r, (float(o.position.x), float(o.position.y)))


def mask_to_occupancy(blocked: np.ndarray, resolution: float, origin=(0.0, 0.0), *,
                      frame: str = 'map') -> OccupancyGrid:
    """Encode a bool mask as an OccupancyGrid (True -> 100, False -> 0)."""
    b = np.asarray(blocked, dtype=bool)
    msg = OccupancyGrid()
    msg.header.frame_id = frame
    msg.info = MapMetaData(resolution=float(resolution), width=b.shape[1], height=b.shape[0])
    msg.info.origin.position.x, msg.info.origin.position.y = float(origin[0]), float(origin[1])
    msg.info.origin.orientation.w = 1.0
    msg.data = np.where(b, OBSTACLE, 0).astype(np.int8).ravel().tolist()
    return msg
