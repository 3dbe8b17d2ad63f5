"""Elevation grid (docs/DESIGN.md §3): index convention, bilinear height, normals, loaders."""

import math

import numpy as np
import pytest
from PIL import Image

from rover_kinoplan.errors import TerrainError
from rover_kinoplan.terrain import ElevationGrid, load_elevation, load_labels

RES = 0.5
ORIGIN = (2.0, -1.0)
NY, NX = 7, 11          # deliberately non-square: a transposed map has the wrong shape


def ramp(x, y):
    """Asymmetric ramp: rises 0.04 per metre along x, 0.3 per metre along y."""
    return 1.0 + 0.04 * (x - ORIGIN[0]) + 0.3 * (y - ORIGIN[1])


def ramp_array():
    i, j = np.mgrid[0:NY, 0:NX]
    return ramp(ORIGIN[0] + j * RES, ORIGIN[1] + i * RES)


def test_index_convention_row_is_y_column_is_x():
    g = ElevationGrid(ramp_array(), RES, ORIGIN)
    assert g.shape == (NY, NX)
    assert g.extent == pytest.approx((2.0, 7.0, -1.0, 2.0))
    # sample [i, j] sits at (x0 + j r, y0 + i r)
    assert g.height(2.0 + 3 * RES, -1.0 + 5 * RES) == pytest.approx(g.elevation[5, 3], abs=1e-12)
    assert g.height(2.0 + 3 * RES, -1.0 + 5 * RES) == pytest.approx(1.0 + 0.04 * 1.5 + 0.3 * 2.5)


def test_mirrored_or_transposed_ramp_is_detected():
    """The checks above must fail for the wrong orientation (guards the test itself)."""
    good = ElevationGrid(ramp_array(), RES, ORIGIN)
    x, y = 6.6, 1.7
    assert good.height(x, y) == pytest.approx(ramp(x, y), abs=1e-12)
    for bad in (np.flipud(ramp_array()), np.fliplr(ramp_array())):
        assert abs(ElevationGrid(bad, RES, ORIGIN).height(x, y) - ramp(x, y)) > 0.05
    t = ElevationGrid(ramp_array().T, RES, ORIGIN)
    assert t.shape == (NX, NY)
    assert abs(t.height(2.2, 1.9) - ramp(2.2, 1.9)) > 0.05


def test_bilinear_interpolation_at_known_points():
    e = np.array([[0.0, 1.0], [2.0, 5.0]])     # z00, z01 / z10, z11
    g = ElevationGrid(e, 1.0)
    assert g.height(0.5, 0.5) == pytest.approx(2.0)                 # mean of the corners
    assert g.height(0.25, 0.0) == pytest.approx(0.25)
    assert g.height(0.0, 0.75) == pytest.approx(1.5)
    assert g.height(1.0, 1.0) == pytest.approx(5.0)                 # far corner, edge included
    # f(x, y) = x + 2y + 2xy for these corners
    xs, ys = np.array([0.1, 0.7, 0.9]), np.array([0.3, 0.2, 0.95])
    assert g.height(xs, ys) == pytest.approx(xs + 2 * ys + 2 * xs * ys, abs=1e-12)
    assert np.isnan(g.height(1.01, 0.5)) and np.isnan(g.height(-0.01, 0.5))


def test_plane_normal_and_slope():
    a, b = 0.2, -0.35
    i, j = np.mgrid[0:6, 0:9]
    g = ElevationGrid(a * j * 0.1 + b * i * 0.1, 0.1)
    n = g.normal(np.array([0.33, 0.51]), np.array([0.12, 0.27]))
    expect = np.array([-a, -b, 1.0]) / math.sqrt(1 + a * a + b * b)
    assert n.shape == (2, 3)
    assert n == pytest.approx(np.vstack([expect, expect]), abs=1e-12)
    assert g.slope(0.4, 0.3) == pytest.approx(math.atan(math.hypot(a, b)), abs=1e-12)
    assert np.linalg.norm(g.normal(0.2, 0.2)) == pytest.approx(1.0)


def test_nan_is_unknown():
    e = np.zeros((4, 4))
    e[2, 2] = np.nan
    g = ElevationGrid(e, 1.0)
    assert np.isnan(g.height(1.5, 1.5)) and np.isnan(g.height(2.5, 2.5))
    assert g.height(0.5, 0.5) == 0.0
    assert g.is_known(0.5, 0.5) and not g.is_known(2.2, 1.8)


@pytest.mark.parametrize('bad, msg', [
    (np.zeros(5), '2-D'), (np.zeros((1, 5)), '2 x 2'), (np.array([[0, np.inf], [0, 0]]), 'inf'),
    (np.array([['a', 'b'], ['c', 'd']]), 'numeric')])
def test_bad_arrays_rejected(bad, msg):
    with pytest.raises(TerrainError, match=msg):
        ElevationGrid(bad, 0.1)


@pytest.mark.parametrize('res', [0.0, -0.1, float('nan')])
def test_bad_resolution_rejected(res):
    with pytest.raises(TerrainError, match='resolution'):
        ElevationGrid(np.zeros((3, 3)), res)


def test_npy_loader(tmp_path):
    p = tmp_path / 'e.npy'
    np.save(p, ramp_array().astype(np.float32))
    g = ElevationGrid(load_elevation(p), RES, ORIGIN)
    assert g.height(4.3, 0.7) == pytest.approx(ramp(4.3, 0.7), abs=1e-6)
    np.save(tmp_path / 'i.npy', np.zeros((3, 3), dtype=np.int32))
    with pytest.raises(TerrainError, match='floats'):
        load_elevation(tmp_path / 'i.npy')
    np.save(tmp_path / 'c.npy', np.zeros((3, 3, 2)))
    with pytest.raises(TerrainError, match='2-D'):
        load_elevation(tmp_path / 'c.npy')
    with pytest.raises(TerrainError, match='not found'):
        load_elevation(tmp_path / 'missing.npy')


@pytest.mark.parametrize('suffix, bits', [('.png', 8), ('.png', 16), ('.pgm', 8), ('.pgm', 16),
                                          ('.tif', 16), ('.tiff', 8)])
def test_image_loaders_flip_rows_and_scale(tmp_path, suffix, bits):
    zmin, zmax = -0.5, 2.5
    z = ramp_array()
    full = 255 if bits == 8 else 65535
    gray = np.round((z - zmin) / (zmax - zmin) * full)
    # pixel row 0 is the TOP of the picture = max y, so the file holds the rows reversed
    pixels = np.flipud(gray).astype(np.uint8 if bits == 8 else np.uint16)
    p = tmp_path / f'e{suffix}'
    Image.fromarray(pixels).save(p)
    g = ElevationGrid(load_elevation(p, (zmin, zmax)), RES, ORIGIN)
    tol = (zmax - zmin) / full
    for x, y in ((6.6, 1.7), (4.3, 0.7), (2.0, -1.0), (7.0, 2.0), (6.1, -0.4)):
        assert g.height(x, y) == pytest.approx(ramp(x, y), abs=tol)
    with pytest.raises(TerrainError, match='elevation_range'):
        load_elevation(p)


def test_colour_image_rejected(tmp_path):
    p = tmp_path / 'rgb.png'
    Image.fromarray(np.zeros((4, 4, 3), dtype=np.uint8)).save(p)
    with pytest.raises(TerrainError, match='gray'):
        load_elevation(p, (0, 1))


def test_label_image_is_flipped(tmp_path):
    labels = np.zeros((4, 5), dtype=np.uint8)
    labels[3, 0] = 2                     # top row of the map (max y), first column
    p = tmp_path / 'l.png'
    Image.fromarray(np.flipud(labels)).save(p)
    out = load_labels(p)
    assert out[3, 0] == 2 and out.sum() == 2
    np.save(tmp_path / 'f.npy', labels.astype(float))
    with pytest.raises(TerrainError, match='integers'):
        load_labels(tmp_path / 'f.npy')
