"""Sphere model ST of the relief (paper §2.1, docs/DESIGN.md §3) and its measured fidelity.

One sphere of radius r per known sample, tangent to the surface from below at the sample:
centre = surface point - r * n, with n the upward unit normal from central differences of the
grid.  The envelope of the spheres is the upper boundary of their union; its vertical gap to
the bilinear surface, maximised over a sampling finer than the grid, is the fidelity
``max_gap_m`` reported for every terrain.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rover_kinoplan.terrain.grid import ElevationGrid


class SphereModel:
    """Spheres approximating the terrain surface.

    :param centers: (ny*nx, 3) sphere centres, row-major ``k = i*nx + j`` [m]
    :param radius: common radius [m]
    :param valid: (ny*nx,) bool, False where the sample is unknown (NaN)
    :param shape: grid shape (ny, nx)
    :param max_gap_m: max |envelope top - bilinear height| over the fine sampling [m]
    :param oversample: fine samples per grid interval used to measure ``max_gap_m`` [-]
    """

    def __init__(self, centers, radius, valid, shape, max_gap_m, oversample):
        self.centers = centers
        self.radius = float(radius)
        self.valid = valid
        self.shape = tuple(shape)
        self.max_gap_m = float(max_gap_m)
        self.oversample = int(oversample)
        for arr in (self.centers, self.valid):
            arr.setflags(write=False)

    def __len__(self) -> int:
        return len(self.centers)

    def index(self, i, j):
        """Row-major sphere index of sample (i, j)."""
        return np.asarray(i) * self.shape[1] + np.asarray(j)


def sphere_centers(grid: ElevationGrid, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Centres of the tangent spheres.

    :param grid: the elevation grid
    :param radius: sphere radius r [m]
    :return: ``(centers (ny*nx, 3) [m], valid (ny*nx,) bool)``; invalid centres are NaN
    """
    ny, nx = grid.shape
    g = grid.sample_gradient()
    n = np.concatenate([-g, np.ones((ny, nx, 1))], axis=-1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    jj, ii = np.meshgrid(np.arange(nx), np.arange(ny))
    x, y = grid.index_to_world(ii, jj)
    surface = np.stack([x, y, grid.elevation], axis=-1)
    centers = (surface - radius * n).reshape(-1, 3)
    valid = np.isfinite(grid.elevation).reshape(-1)
    centers[~valid] = np.nan
    return np.ascontiguousarray(centers), valid


#: grid rows of one band of :func:`_envelope_gap` (bounds its buffer: band rows × oversample
#: × fine columns floats, 16 MB for 64 rows of a 1000-column grid at oversample 4)
BAND_ROWS = 64


# nogil: on a large received map this loop runs for a second or more in the node's map
# callback; holding the GIL there would stall every other callback (a bad request waited 3.5 s)
@njit(cache=True, nogil=True)
def _envelope_gap(elev, centers, valid, radius, res, oversample, reach):
    """Max |envelope - bilinear| over a fine sampling (``oversample`` points per interval).

    Sphere-major: each sphere raises the envelope top of the fine points within its disc, one
    band of :data:`BAND_ROWS` grid rows at a time (the spheres that reach a band lie within
    ``reach`` rows of it).  Each fine point sees exactly the spheres with d² < r², as a
    point-major scan would, so the maximum is the same to the bit; the work is the spheres'
    disc areas, not the fine points times a (2·reach + 2)² window (16× less at 0.1 m grid
    and 0.2 m spheres).
    """
    ny, nx = elev.shape
    worst = 0.0
    r2 = radius * radius
    n_fy = (ny - 1) * oversample + 1
    n_fx = (nx - 1) * oversample + 1
    step = res / oversample
    band_f = BAND_ROWS * oversample
    top = np.empty((band_f, n_fx))
    # fine-point coordinates, computed once with the point-major scan's arithmetic
    fx = np.empty(n_fx)
    for fj in range(n_fx):
        fx[fj] = (fj / oversample) * res
    for f0 in range(0, n_fy, band_f):
        f1 = min(n_fy, f0 + band_f)
        top[:, :] = -1e300
        g0 = max(0, f0 // oversample - reach)
        g1 = min(ny, (f1 - 1) // oversample + reach + 2)
        for i in range(g0, g1):
            for j in range(nx):
                k = i * nx + j
                if not valid[k]:
                    continue
                cx = centers[k, 0]
                cy = centers[k, 1]
                cz = centers[k, 2]
                lo_i = max(f0, int(math.floor((cy - radius) / step)) - 1)
                hi_i = min(f1 - 1, int(math.ceil((cy + radius) / step)) + 1)
                for fi in range(lo_i, hi_i + 1):
                    dy = (fi / oversample) * res - cy
                    w2 = r2 - dy * dy
                    if w2 <= 0.0:
                        continue
                    # the chord of the disc on this fine row, one point wider on each side
                    # (the d² < r² test below decides, as in a point-major scan)
                    w = math.sqrt(w2)
                    lo_j = max(0, int(math.floor((cx - w) / step)) - 1)
                    hi_j = min(n_fx - 1, int(math.ceil((cx + w) / step)) + 1)
                    for fj in range(lo_j, hi_j + 1):
                        dx = fx[fj] - cx
                        d2 = dx * dx + dy * dy
                        if d2 < r2:
                            zt = cz + math.sqrt(r2 - d2)
                            if zt > top[fi - f0, fj]:
                                top[fi - f0, fj] = zt
        for fi in range(f0, f1):
            gi = fi / oversample
            i0 = min(int(gi), ny - 2)
            ty = gi - i0
            for fj in range(n_fx):
                gj = fj / oversample
                j0 = min(int(gj), nx - 2)
                tx = gj - j0
                z00 = elev[i0, j0]
                z01 = elev[i0, j0 + 1]
                z10 = elev[i0 + 1, j0]
                z11 = elev[i0 + 1, j0 + 1]
                h = (1 - ty) * ((1 - tx) * z00 + tx * z01) + ty * ((1 - tx) * z10 + tx * z11)
                if not math.isfinite(h):
                    continue
                t = top[fi - f0, fj]
                if t == -1e300:
                    return math.inf   # a hole in the envelope: no sphere reaches this point
                gap = abs(t - h)
                if gap > worst:
                    worst = gap
    return worst


def envelope_gap(grid: ElevationGrid, centers: np.ndarray, valid: np.ndarray, radius: float,
                 oversample: int = 4) -> float:
    """Fidelity of the sphere model: max vertical gap envelope vs bilinear surface.

    :param grid: the elevation grid
    :param centers: (ny*nx, 3) sphere centres [m]
    :param valid: (ny*nx,) bool
    :param radius: sphere radius [m]
    :param oversample: fine samples per grid interval (4 = a 4x finer sampling) [-]
    :return: the maximum gap [m] over known cells (inf if the envelope has holes)
    """
    # A sphere reaches points within r of its centre, and its centre sits up to r*sin(slope)
    # sideways of its sample, so only samples that close (+1 cell for the cell corner) matter.
    ny, nx = grid.shape
    jj, ii = np.meshgrid(np.arange(nx), np.arange(ny))
    sx, sy = grid.index_to_world(ii.ravel(), jj.ravel())
    shift = np.hypot(centers[:, 0] - sx, centers[:, 1] - sy)
    shift = float(np.max(shift[valid])) if valid.any() else 0.0
    reach = int(math.ceil((radius + shift) / grid.resolution)) + 1
    local = centers.copy()
    local[:, 0] -= grid.origin[0]
    local[:, 1] -= grid.origin[1]
    return float(_envelope_gap(grid.elevation, local, valid, float(radius),
                               grid.resolution, int(oversample), reach))


def build_spheres(grid: ElevationGrid, radius: float, oversample: int = 4) -> SphereModel:
    """Sphere model of a grid with its fidelity measured.

    :param grid: the elevation grid
    :param radius: sphere radius [m]
    :param oversample: fine samples per grid interval for the fidelity [-]
    :return: the :class:`SphereModel`
    """
    centers, valid = sphere_centers(grid, radius)
    gap = envelope_gap(grid, centers, valid, radius, oversample)
    return SphereModel(centers, radius, valid, grid.shape, gap, oversample)
