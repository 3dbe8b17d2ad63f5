"""The wheel contact narrows its candidate window, and the body clearance skips its sphere
scan, with the terrain's neighbourhood bounds (highest sphere centre, largest sphere offset
around each sample).  Both must skip only spheres that cannot matter: every test compares
bit for bit with the same terrain with the bounds switched off (``tp[T_BOUND_W] = 0``: every
window is scanned whole)."""

import math

import numpy as np
import pytest
from test.physics.physics_helpers import drive_both, random_body_states, with_arrays

from rover_kinoplan.physics import init, pack_terrain
from rover_kinoplan.physics import layout as L
from rover_kinoplan.physics.contact import wheel_contact
from rover_kinoplan.physics.timestep import make_work, no_violations
from rover_kinoplan.physics.obstacle_contact import body_clearance
from rover_kinoplan.physics.rigid import quat_to_rot, set_quat_from_euler
from rover_kinoplan.physics.world import bound_half_width
from rover_kinoplan.terrain import build_terrain
from rover_kinoplan.types import Pose2D

SAND = {1: dict(name='sand', mu_static=0.7, mu_kinetic=0.6,
                deformable=dict(stiffness=30000.0, damping=800.0, particle_mass=2.0))}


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
    part = packed.arrays.sphi[:, L.SPI_PART].reshape(ny, nx) >= 0
    z = packed.arrays.sph[:, 2].reshape(ny, nx)
    gx = np.arange(nx) * 0.1
    gy = np.arange(ny) * 0.1
    off = np.maximum(np.abs(packed.arrays.sph[:, 0].reshape(ny, nx) - gx[None, :]),
                     np.abs(packed.arrays.sph[:, 1].reshape(ny, nx) - gy[:, None]))
    rng = np.random.default_rng(3)
    for i, j in zip(rng.integers(0, ny, 200), rng.integers(0, nx, 200)):
        sl = (slice(max(0, i - w), i + w + 1), slice(max(0, j - w), j + w + 1))
        v = valid[sl]
        zb = np.inf if (part[sl] & v).any() else (z[sl][v].max() if v.any() else -np.inf)
        assert packed.arrays.sph[i * nx + j, L.SPH_ZB] == zb
        assert packed.arrays.sph[i * nx + j, L.SPH_OFFB] == (off[sl][v].max() if v.any() else 0.0)
    # the slope offsets sphere centres from their samples (what the offset bound is for)
    assert 0.02 < packed.arrays.sph[:, L.SPH_OFFB].max() < 0.25


def _contact(model, packed, xs, xi, w):
    """wheel_contact on copies: (terrain torque, axle force (3,), torque (3,), state)."""
    xs, xi = xs.copy(), xi.copy()
    work = make_work(model.P, packed.arrays, no_violations(), np.zeros(4), np.zeros(0))
    R = np.zeros((3, 3))
    quat_to_rot(xs, L.S_AXLE + L.RB * (w // 2), R)
    F, T = np.zeros(3), np.zeros(3)
    ty = wheel_contact(model.P, packed.arrays, work, xs, xi, w, R, F, T, model.physics.dt)
    return ty, F, T, xs, xi


def _random_wheel_cases(model, packed, n, seed):
    """(xs, xi, wheel): one axle moved so that a wheel stands at a random place with a random
    heading and tilt, mostly resting on the ground (pressed in by up to 4 cm), some lifted."""
    rng = np.random.default_rng(seed)
    s = init(model, packed, Pose2D(2.0, 3.0, 0.0), settle_time=0.01)
    grid = packed.terrain.grid
    ht = model.P[L.P_HALF_TRACK]
    R = np.zeros((3, 3))
    for _ in range(n):
        x, y = rng.uniform([0.5, 0.5], [9.5, 5.5])
        h = grid.height(x, y)
        lift = rng.uniform(-0.04, 0.01) if rng.random() < 0.8 else rng.uniform(0.0, 0.5)
        z = (float(h) if math.isfinite(h) else 2.0) + model.rover.wheel_radius + lift
        xs = s.xs.copy()
        a = int(rng.integers(0, model.n_axles))
        w = 2 * a + int(rng.integers(0, 2))
        o = L.S_AXLE + L.RB * a
        set_quat_from_euler(xs, o, rng.uniform(-math.pi, math.pi), *rng.uniform(-0.3, 0.3, 2))
        quat_to_rot(xs, o, R)
        side = ht if w % 2 == 0 else -ht          # the wheel sits at ±half-track on axle y
        xs[o:o + 3] = np.array([x, y, z]) - side * R[:, 1]
        yield xs, s.xi.copy(), w


def test_wheel_contact_is_exact_with_the_bounds(terrain, model):
    packed, ref = terrain, _unbounded(terrain)
    touching = 0
    for xs, xi, w in _random_wheel_cases(model, packed, 400, 11):
        a = _contact(model, packed, xs, xi, w)
        b = _contact(model, ref, xs, xi, w)
        assert a[0] == b[0]
        for p, q in zip(a[1:], b[1:]):
            assert np.array_equal(p, q)
        touching += a[1][2] != 0.0
    assert touching > 200            # most cases do touch the ground


def test_bounds_sized_for_a_smaller_wheel_stay_exact(model):
    """Bounds sized for a 5 cm wheel cover a smaller neighbourhood than the 20 cm wheel's
    window may need: the window is then bounded by several neighbourhoods, with the same
    result."""
    packed = _terrain()
    small = pack_terrain(packed.terrain, wheel_radius=0.05)
    assert small.arrays.tp[L.T_BOUND_W] < packed.arrays.tp[L.T_BOUND_W]
    ref = _unbounded(packed)
    for xs, xi, w in _random_wheel_cases(model, packed, 100, 13):
        a = _contact(model, small, xs, xi, w)
        b = _contact(model, ref, xs, xi, w)
        assert np.array_equal(a[1], b[1]) and np.array_equal(a[3], b[3])


def test_a_bound_that_is_too_low_is_caught(terrain, model):
    """The comparison above can fail: a z bound 5 cm too low drops spheres that touch."""
    packed, ref = terrain, _unbounded(terrain)
    sph = packed.arrays.sph.copy()
    sph[:, L.SPH_ZB] -= 0.05
    bad = with_arrays(packed, sph=sph)
    differ = 0
    for xs, xi, w in _random_wheel_cases(model, packed, 400, 11):
        differ += not np.array_equal(_contact(model, bad, xs, xi, w)[1],
                                     _contact(model, ref, xs, xi, w)[1])
    assert differ >= 10


def test_driving_over_slope_and_sand_is_bit_identical(terrain, model):
    packed, ref = terrain, _unbounded(terrain)
    t = np.arange(400) * model.physics.control_dt
    u = np.repeat((0.4 * model.rover.u_max * (1.0 + np.cos(2.0 * np.pi * t / 8.0)))[:, None],
                  6, 1)
    u[:, ::2] += 2.0                 # left wheels harder: the rover turns as well
    start = Pose2D(6.0, 1.5, 0.6)
    assert init(model, packed, start).xi[L.I_NACTIVE] > 0     # it starts in the sand, sunk in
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
