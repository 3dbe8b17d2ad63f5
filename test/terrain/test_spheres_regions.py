"""Sphere model fidelity and regions with their soil (docs/DESIGN.md §3)."""

import math

import numpy as np
import pytest

from rover_kinoplan.config import TerrainConfig
from rover_kinoplan.errors import TerrainError
from rover_kinoplan.terrain import build_terrain

SAND = {'name': 'sand', 'mu_static': 0.6, 'mu_kinetic': 0.5,
        'deformable': {'modulus': 3.0e6, 'damping': 8.0e4}}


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


def test_soil_properties_per_sample():
    """Every sample of a deformable class carries its modulus and damping per unit area; rigid
    samples carry 0."""
    labels = np.zeros((12, 14), dtype=np.int32)
    labels[3:8, 6:10] = 1
    t = build_terrain(np.full((12, 14), 0.2), 0.1, labels=labels, classes={1: SAND})
    r = t.regions
    assert r.soil_modulus[labels == 1] == pytest.approx(np.full(20, 3.0e6))
    assert r.soil_damping[labels == 1] == pytest.approx(np.full(20, 8.0e4))
    assert (r.soil_modulus[labels == 0] == 0).all() and (r.soil_damping[labels == 0] == 0).all()
    assert (r.deformable_mask == (labels == 1)).all()


@pytest.mark.parametrize('res', [0.05, 0.1])
def test_retired_per_particle_soil_is_converted_by_the_cell_area(res):
    """The retired form {stiffness [N/m], damping [N·s/m], particle_mass} meant one particle per
    sample, an area r² of soil: it loads as modulus = stiffness / r², damping = damping / r²,
    with a FutureWarning that names the new values."""
    old = dict(SAND, deformable={'stiffness': 3.0e4, 'damping': 800.0, 'particle_mass': 2.0})
    labels = np.ones((6, 6), dtype=np.int32)
    with pytest.warns(FutureWarning, match='modulus = stiffness / r'):
        t = build_terrain(np.zeros((6, 6)), res, labels=labels, classes={1: old})
    soil = t.regions.classes[1].deformable
    assert soil.modulus == pytest.approx(3.0e4 / res ** 2)
    assert soil.damping == pytest.approx(800.0 / res ** 2)


@pytest.mark.parametrize('deformable, message', [
    ({'modulus': 3e6}, 'missing damping'),
    ({'modulus': 0.0, 'damping': 1.0}, 'positive'),
    ({'modulus': 3e6, 'damping': -1.0}, 'non-negative'),
    ({'modulus': 3e6, 'damping': 1.0, 'particle_mass': 2.0}, "unknown key 'particle_mass'"),
    ({'stiffness': 3e4, 'damping': 800.0}, 'missing particle_mass'),
])
def test_bad_soil_is_rejected(deformable, message):
    labels = np.ones((4, 4), dtype=np.int32)
    with pytest.raises(TerrainError, match=message):
        build_terrain(np.zeros((4, 4)), 0.1, labels=labels,
                      classes={1: dict(SAND, deformable=deformable)})
