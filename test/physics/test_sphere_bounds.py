"""The body clearance of the ``collision`` constraint skips its sphere scan with the terrain's
neighbourhood bounds (highest sphere centre, largest sphere offset around each sample).  It
must skip only spheres that cannot matter: every test compares bit for bit with the same
terrain with the bounds switched off (``tp[T_BOUND_W] = 0``: every window is scanned
whole).  (The wheels do not use the spheres: they touch the bilinear surface.)"""

import numpy as np
import pytest
from test.physics.physics_helpers import drive_both, random_body_states, with_arrays

from rover_kinoplan.physics import init, pack_terrain
from rover_kinoplan.physics import layout as L
from rover_kinoplan.physics.obstacle_contact import body_clearance
from rover_kinoplan.physics.world import bound_half_width
from rover_kinoplan.terrain import build_terrain
from rover_kinoplan.types import Pose2D

SAND = {1: dict(name='sand', mu_static=0.7, mu_kinetic=0.6,
                deformable=dict(modulus=3.0e6, damping=8.0e4))}


def _terrain():
    """10 m × 6 m: flat for x < 4 m, y < 3 m (where the bounds are tight), elsewhere a rough
    slope (up to ~20°), with unknown cells and a patch of sand on the slope."""
    ny, nx, res = 61, 101, 0.1
    X, Y = np.meshgrid(np.arange(nx) * res, np.arange(ny) * res)
    el = 0.25 * np.maximum(X - 4.0, 0.0) + np.where(
        Y > 3.0, 0.08 * np.sin(2.3 * X) * np.cos(1.9 * Y) + 0.1 * np.sin(3.0 * Y), 0.0)
    el[50:55, 80:90] = np.nan
    labels = np.zeros((ny, nx), dtype=int)
    labels[10:30, 60:75] = 1
    return pack_terrain(build_terrain(el, res, labels=labels, classes=SAND,
                                      default=dict(name='g', mu_static=0.9, mu_kinetic=0.8)))


def _unbounded(packed):
    tp = packed.arrays.tp.copy()
    tp[L.T_BOUND_W] = 0
    return with_arrays(packed, tp=tp)


@pytest.fixture(scope='module')
def terrain():
    return _terrain()


def test_the_bounds_are_the_neighbourhood_maxima(terrain, model):
    packed = terrain
    w = int(packed.arrays.tp[L.T_BOUND_W])
    assert w == bound_half_width(0.1, 0.25, 0.2) == 7
    ny, nx = int(packed.arrays.tp[L.T_NY]), int(packed.arrays.tp[L.T_NX])
    valid = packed.arrays.sphi[:, L.SPI_VALID].reshape(ny, nx) == 1
    z = packed.arrays.sph[:, 2].reshape(ny, nx)
    gx = np.arange(nx) * 0.1
    gy = np.arange(ny) * 0.1
    off = np.maximum(np.abs(packed.arrays.sph[:, 0].reshape(ny, nx) - gx[None, :]),
                     np.abs(packed.arrays.sph[:, 1].reshape(ny, nx) - gy[:, None]))
    rng = np.random.default_rng(3)
    for i, j in zip(rng.integers(0, ny, 200), rng.integers(0, nx, 200)):
        sl = (slice(max(0, i - w), i + w + 1), slice(max(0, j - w), j + w + 1))
        v = valid[sl]
        zb = z[sl][v].max() if v.any() else -np.inf
        assert packed.arrays.sph[i * nx + j, L.SPH_ZB] == zb
        assert packed.arrays.sph[i * nx + j, L.SPH_OFFB] == (off[sl][v].max() if v.any() else 0.0)
    # the slope offsets sphere centres from their samples (what the offset bound is for)
    assert 0.02 < packed.arrays.sph[:, L.SPH_OFFB].max() < 0.25


def test_driving_over_slope_and_sand_is_bit_identical(terrain, model):
    """Driving with the collision constraint checked every step: the same run bit for bit."""
    packed, ref = terrain, _unbounded(terrain)
    t = np.arange(400) * model.physics.control_dt
    u = np.repeat((0.4 * model.rover.u_max * (1.0 + np.cos(2.0 * np.pi * t / 8.0)))[:, None],
                  6, 1)
    u[:, ::2] += 2.0                 # left wheels harder: the rover turns as well
    start = Pose2D(6.0, 1.5, 0.6)
    assert packed.terrain.regions.class_at(15, 60).deformable      # it starts in the sand
    sa, ra = drive_both(model, packed, ref, u, start)
    assert np.hypot(*(ra.log[-1, 1:3] - ra.log[0, 1:3])) > 1.0


def _clearance(model, packed, xs, Rb, cap):
    return body_clearance(model.P, packed.arrays, xs, Rb, cap)


def test_body_clearance_skips_only_windows_that_cannot_touch(terrain, model):
    """The body test skips its sphere scan when the neighbourhood bounds put every sphere
    top farther below the box than the best clearance: the result is the same bit for bit,
    and a bound 30 cm too low changes it."""
    packed, ref = terrain, _unbounded(terrain)
    sph = packed.arrays.sph.copy()
    sph[:, L.SPH_ZB] -= 0.3
    bad = with_arrays(packed, sph=sph)
    negative = differ = 0
    for xs, Rb in random_body_states(model, packed, 300, 21, [0.5, 0.5], [9.5, 5.5]):
        for cap in (0.0, 0.1):
            a = _clearance(model, packed, xs, Rb, cap)
            assert a == _clearance(model, ref, xs, Rb, cap)
            differ += _clearance(model, bad, xs, Rb, cap) != a
            negative += a < 0.0
    assert negative > 20                           # collisions were among the cases
    assert differ > 10


def test_bounds_sized_for_a_smaller_wheel_stay_exact(model):
    """Bounds sized for a 5 cm wheel cover a smaller neighbourhood: the body window is then
    bounded by more neighbourhoods, with the same clearance."""
    packed = _terrain()
    small = pack_terrain(packed.terrain, wheel_radius=0.05)
    assert small.arrays.tp[L.T_BOUND_W] < packed.arrays.tp[L.T_BOUND_W]
    ref = _unbounded(packed)
    for xs, Rb in random_body_states(model, packed, 100, 23, [0.5, 0.5], [9.5, 5.5]):
        assert _clearance(model, small, xs, Rb, 0.0) == _clearance(model, ref, xs, Rb, 0.0)
