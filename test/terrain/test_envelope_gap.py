"""The sphere-envelope gap kernel (terrain/spheres.py): the sphere-major band scan gives the
same maximum, to the bit, as the definition — every fine point against every sphere."""

import math

import numpy as np
import pytest

from rover_kinoplan.terrain import build_terrain, spheres
from rover_kinoplan.terrain.grid import ElevationGrid


def brute_force_gap(elev, centers, valid, radius, res, oversample):
    """Max |envelope top − bilinear height| over the fine points, every sphere tried at every
    point (numpy, for grids of a few hundred samples)."""
    ny, nx = elev.shape
    fi = np.arange((ny - 1) * oversample + 1)
    fj = np.arange((nx - 1) * oversample + 1)
    gi, gj = fi / oversample, fj / oversample
    py, px = gi * res, gj * res
    c = centers[valid]
    dx = px[None, None, :] - c[:, 0, None, None]
    dy = py[None, :, None] - c[:, 1, None, None]
    d2 = dx * dx + dy * dy
    r2 = radius * radius
    tops = np.where(d2 < r2, c[:, 2, None, None] + np.sqrt(np.maximum(r2 - d2, 0.0)), -np.inf)
    top = tops.max(axis=0)
    i0 = np.minimum(gi.astype(int), ny - 2)[:, None]
    j0 = np.minimum(gj.astype(int), nx - 2)[None, :]
    ty, tx = gi[:, None] - i0, gj[None, :] - j0
    h = ((1 - ty) * ((1 - tx) * elev[i0, j0] + tx * elev[i0, j0 + 1])
         + ty * ((1 - tx) * elev[i0 + 1, j0] + tx * elev[i0 + 1, j0 + 1]))
    known = np.isfinite(h)
    if (top[known] == -np.inf).any():
        return math.inf
    return float(np.abs(top - h)[known].max())


@pytest.mark.parametrize('seed, radius, res, oversample', [
    (0, 0.25, 0.1, 4), (1, 0.2, 0.05, 3), (2, 0.4, 0.1, 2), (3, 0.35, 0.2, 5)])
def test_the_band_scan_equals_the_definition_to_the_bit(seed, radius, res, oversample,
                                                        monkeypatch):
    rng = np.random.default_rng(seed)
    z = np.cumsum(rng.normal(0.0, 0.02, (23, 31)), axis=1)
    z[5, 7] = np.nan                       # an unknown sample: its spheres are left out
    grid = ElevationGrid(z, res)
    centers, valid = spheres.sphere_centers(grid, radius)
    expect = brute_force_gap(z, centers, valid, radius, res, oversample)
    assert math.isfinite(expect) and expect > 0.0
    # the band size does not change the answer (bands of 64 rows, and of 4 rows: 6 bands)
    assert spheres.envelope_gap(grid, centers, valid, radius, oversample) == expect
    monkeypatch.setattr(spheres, 'BAND_ROWS', 4)
    local = centers.copy()
    local[:, :2] -= grid.origin
    reach = int(math.ceil(2.0 * radius / res)) + 1     # more rows than needed: same answer
    assert spheres._envelope_gap.py_func(z, local, valid, radius, res, oversample,
                                         reach) == expect


def test_a_hole_in_the_envelope_is_infinite():
    """Spheres smaller than half a cell diagonal leave fine points no sphere reaches."""
    t = build_terrain(np.zeros((10, 10)), 0.1)
    sp = t.spheres
    assert spheres.envelope_gap(t.grid, sp.centers, sp.valid, 0.05, 4) == math.inf
