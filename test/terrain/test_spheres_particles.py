"""Sphere model fidelity, regions and particle networks (docs/DESIGN.md §3)."""

import math

import numpy as np
import pytest

from rover_kinoplan.config import TerrainConfig
from rover_kinoplan.errors import TerrainError
from rover_kinoplan.terrain import build_terrain

SAND = {'name': 'sand', 'mu_static': 0.6, 'mu_kinetic': 0.5,
        'deformable': {'stiffness': 3.0e4, 'damping': 800.0, 'particle_mass': 2.0}}


def plane(a, b, ny=30, nx=40, res=0.1):
    i, j = np.mgrid[0:ny, 0:nx]
    return a * j * res + b * i * res


@pytest.mark.parametrize('r', [0.2, 0.25, 0.4])
def test_flat_gap_is_the_cell_centre_sag(r):
    """On a plane z=0 the worst point is a cell centre, h/sqrt2 from four tangent spheres."""
    t = build_terrain(np.zeros((20, 20)), 0.1, config=TerrainConfig(sphere_radius=r))
    expect = r - math.sqrt(r * r - 0.1 ** 2 / 2)
    assert t.spheres.max_gap_m == pytest.approx(expect, abs=1e-9)
    assert t.spheres.centers[:, 2] == pytest.approx(np.full(400, -r))


def test_spheres_tangent_below_a_tilted_plane():
    a, b = 0.3, -0.2
    t = build_terrain(plane(a, b), 0.1)
    r = t.spheres.radius
    c = t.spheres.centers
    n = np.array([-a, -b, 1.0]) / math.sqrt(1 + a * a + b * b)
    # signed distance centre -> plane z = a x + b y is -r (below), for every sphere
    dist = (c[:, 2] - a * c[:, 0] - b * c[:, 1]) / math.sqrt(1 + a * a + b * b)
    assert dist == pytest.approx(np.full(len(c), -r), abs=1e-12)
    # each sphere touches the surface at its own sample: centre + r n is the sample point
    top = c + r * n
    assert top[:, 2] == pytest.approx(a * top[:, 0] + b * top[:, 1], abs=1e-12)
    samples = np.stack(np.meshgrid(np.arange(40) * 0.1, np.arange(30) * 0.1), -1)
    assert top[:, :2] == pytest.approx(samples.reshape(-1, 2))
    # the gap on a 19.6 degree tilt stays below 2 cm at r = 0.25 (grows ~1/cos^3 of the tilt)
    assert 0.0102 < t.spheres.max_gap_m < 0.02


def test_gap_sees_a_spike():
    """A single raised sample opens a large gap: the fidelity is really measured."""
    e = np.zeros((21, 21))
    e[10, 10] = 0.3
    t = build_terrain(e, 0.1)
    assert t.spheres.max_gap_m > 0.05


def test_nan_samples_have_no_sphere():
    e = np.zeros((10, 10))
    e[4, 6] = np.nan
    t = build_terrain(e, 0.1)
    assert not t.spheres.valid[4 * 10 + 6] and t.spheres.valid.sum() == 99
    assert np.isnan(t.spheres.centers[46]).all()
    assert t.occupancy[4, 6] and t.occupancy.sum() == 1


def test_region_arrays_and_errors():
    labels = np.zeros((10, 12), dtype=np.int32)
    labels[2:4, 3:6] = 1
    labels[6:9, 0:2] = 2
    t = build_terrain(np.zeros((10, 12)), 0.1, labels=labels,
                      classes={1: {'name': 'ice', 'mu_static': 0.0, 'mu_kinetic': 0.0,
                                   'sticky': False}, 2: SAND},
                      default={'mu_static': 0.9, 'mu_kinetic': 0.7})
    rg = t.regions
    assert rg.mu_static[3, 4] == 0.0 and rg.mu_kinetic[7, 1] == 0.5 and rg.mu_static[0, 0] == 0.9
    assert not rg.sticky[2, 3] and rg.sticky[0, 0]
    assert rg.deformable_mask.sum() == 6 and rg.slippery_mask.sum() == 6
    with pytest.raises(TerrainError, match='label 2 is not defined'):
        build_terrain(np.zeros((10, 12)), 0.1, labels=labels, classes={1: SAND})
    with pytest.raises(TerrainError, match='shape'):
        build_terrain(np.zeros((10, 12)), 0.1, labels=labels.T, classes={1: SAND, 2: SAND})
    with pytest.raises(TerrainError, match='mu_kinetic'):
        build_terrain(np.zeros((10, 12)), 0.1, labels=labels,
                      classes={1: {'mu_static': 0.2, 'mu_kinetic': 0.5}, 2: SAND})
    with pytest.raises(TerrainError, match="unknown key 'colour'"):
        build_terrain(np.zeros((10, 12)), 0.1, labels=labels,
                      classes={1: {'mu_static': 0.2, 'mu_kinetic': 0.1, 'colour': 3}, 2: SAND})


def test_particle_network_of_a_rectangular_patch():
    a, b = 5, 4                               # patch of 5 rows x 4 columns of sand
    labels = np.zeros((12, 14), dtype=np.int32)
    labels[3:3 + a, 6:6 + b] = 1
    t = build_terrain(np.full((12, 14), 0.2), 0.1, labels=labels, classes={1: SAND})
    pn = t.particles
    assert len(pn) == a * b
    axial = a * (b - 1) + b * (a - 1)
    diag = 2 * (a - 1) * (b - 1)
    assert pn.n_edges == axial + diag
    assert np.sort(pn.edge_rest) == pytest.approx(np.r_[np.full(axial, 0.1),
                                                        np.full(diag, 0.1 * math.sqrt(2))])
    assert pn.mass == pytest.approx(np.full(a * b, 2.0))
    assert pn.anchor_stiffness == pytest.approx(np.full(a * b, 3.0e4))
    assert pn.anchor_damping == pytest.approx(np.full(a * b, 800.0))
    k_of_len = dict(zip(np.round(pn.edge_rest, 6), pn.edge_stiffness))
    assert k_of_len[0.1] == pytest.approx(3.0e4)
    assert k_of_len[round(0.1 * math.sqrt(2), 6)] == pytest.approx(3.0e4 / math.sqrt(2))
    # particles sit on the sphere centres; the map back and forth is consistent
    assert pn.rest == pytest.approx(t.spheres.centers[pn.sphere_index])
    assert (pn.particle_of_sphere[pn.sphere_index] == np.arange(a * b)).all()
    assert (pn.particle_of_sphere >= 0).sum() == a * b
    rows, cols = np.divmod(pn.sphere_index, 14)
    assert rows.min() == 3 and rows.max() == 7 and cols.min() == 6 and cols.max() == 9


def test_no_edges_between_different_deformable_classes():
    labels = np.zeros((6, 6), dtype=np.int32)
    labels[:, :3] = 1
    labels[:, 3:] = 2
    mud = dict(SAND, name='mud')
    t = build_terrain(np.zeros((6, 6)), 0.1, labels=labels, classes={1: SAND, 2: mud})
    pn = t.particles
    cols = pn.sphere_index[pn.edges] % 6
    assert ((cols < 3).all(axis=1) | (cols >= 3).all(axis=1)).all()
    assert pn.n_edges == 2 * (6 * 2 + 3 * 5 + 2 * 5 * 2)
