"""The obstacle tests skip obstacles by their bounding discs and by the obstacle buckets
(physics/world.py ``obk``). They must skip only what cannot change the result: every test
here compares bit for bit with the same terrain whose bounding discs cover the whole map and
which has no buckets (so nothing is skipped)."""


import numpy as np
from test.physics.physics_helpers import drive_both, random_body_states, with_arrays

from rover_kinoplan.physics import pack_terrain
from rover_kinoplan.physics.world import OBSTACLE_BUCKET, OBSTACLE_QUERY_REACH
from rover_kinoplan.physics.obstacle_contact import body_clearance
from rover_kinoplan.terrain import build_terrain
from rover_kinoplan.types import Pose2D


def _rough_terrain():
    """A rough 10 m × 6 m slope with a post, a wall and a patch of unknown cells."""
    ny, nx, res = 61, 101, 0.1
    X, Y = np.meshgrid(np.arange(nx) * res, np.arange(ny) * res)
    el = 0.25 * X + 0.08 * np.sin(2.3 * X) * np.cos(1.9 * Y)
    el[50:55, 80:90] = np.nan
    obstacles = [{'shape': 'cylinder', 'center': [5.5, 3.0], 'radius': 0.2, 'height': 3.0},
                 {'shape': 'box', 'center': [7.5, 1.2], 'size': [0.4, 1.0], 'yaw': 0.4,
                  'height': 3.0}]
    return pack_terrain(build_terrain(el, res, obstacles=obstacles,
                                      default=dict(name='g', mu_static=0.9, mu_kinetic=0.8)))


def _unbounded(packed):
    """The same terrain with every bounding disc covering the map and no obstacle buckets
    (the kernels then scan every obstacle): nothing is skipped."""
    obs = packed.arrays.obs.copy()
    obs[:, 2] = 1e9
    return with_arrays(packed, obs=obs, obk=np.zeros(0))


def _boulder_field(n=120, seed=3):
    """A rough 12 m × 8 m slope strewn with ``n`` cylinders and boxes (many buckets, many
    obstacles per bucket list)."""
    rng = np.random.default_rng(seed)
    ny, nx, res = 81, 121, 0.1
    X, Y = np.meshgrid(np.arange(nx) * res, np.arange(ny) * res)
    el = 0.1 * X + 0.05 * np.sin(2.3 * X) * np.cos(1.9 * Y)
    obstacles = []
    for k in range(n):
        x, y = rng.uniform(0.5, 11.5), rng.uniform(0.5, 7.5)
        if abs(y - 4.0) < 0.9 and x < 3.5:
            continue                              # keep the start clear
        if k % 3:
            obstacles.append({'shape': 'cylinder', 'center': [x, y],
                              'radius': float(rng.uniform(0.08, 0.3)),
                              'height': float(rng.uniform(0.1, 0.8))})
        else:
            obstacles.append({'shape': 'box', 'center': [x, y],
                              'size': [float(rng.uniform(0.1, 0.5)), float(rng.uniform(0.1, 0.5))],
                              'yaw': float(rng.uniform(-1.5, 1.5)),
                              'height': float(rng.uniform(0.1, 0.8))})
    return pack_terrain(build_terrain(el, res, obstacles=obstacles,
                                      default=dict(name='g', mu_static=0.9, mu_kinetic=0.8)))


def test_every_obstacle_near_a_bucket_is_in_its_list():
    packed = _boulder_field()
    a = packed.arrays
    x0, y0, side, nbx, nby = a.obk
    nbx, nby = int(nbx), int(nby)
    assert nbx == 13 and nby == 9 and side == OBSTACLE_BUCKET
    for q in range(nbx * nby):
        listed = a.obk_list[a.obk_start[q]:a.obk_start[q + 1]]
        assert np.all(np.diff(listed) > 0)                    # ascending, no repeats
        i, j = divmod(q, nbx)
        # distance from each obstacle centre to the bucket square
        dx = np.maximum(0.0, np.maximum(x0 + j * side - a.obs[:, 0],
                                        a.obs[:, 0] - (x0 + (j + 1) * side)))
        dy = np.maximum(0.0, np.maximum(y0 + i * side - a.obs[:, 1],
                                        a.obs[:, 1] - (y0 + (i + 1) * side)))
        near = np.flatnonzero(np.hypot(dx, dy) <= a.obs[:, 2] + OBSTACLE_QUERY_REACH)
        assert set(near) <= set(listed)
    # the lists are short: a bucket sees a few of the obstacles, not all of them
    lengths = np.diff(a.obk_start)
    assert len(a.obs) > 100 and lengths.max() < len(a.obs) / 4


def test_driving_through_a_boulder_field_is_bit_identical_with_and_without_buckets(model):
    """Wheels pushed by boulders and the body grazing them, 6 s: the bucket lists give the
    full scan's forces and clearances to the bit."""
    packed = _boulder_field()
    ref = with_arrays(packed, obk=np.zeros(0))
    t = np.arange(600) * model.physics.control_dt
    u = np.repeat((0.7 * model.rover.u_max * (0.6 + 0.4 * np.cos(2.0 * np.pi * t / 5.0)))
                  [:, None], 6, 1)
    u[:, 1::2] -= 4.0         # right wheels softer: the rover curves through the field
    _, ra = drive_both(model, packed, ref, u, Pose2D(1.5, 4.0, 0.1))
    assert ra.log[-1, 1] > 3.0                     # it drove into the field
    assert 'collision' in ra.violations            # and met the boulders


def test_driving_is_bit_identical_with_and_without_the_bounds(model):
    """Contact, obstacle push and every constraint over 4 s of driving up a rough slope into
    a post (body collision) and back."""
    packed = _rough_terrain()
    ref = _unbounded(packed)
    t = np.arange(400) * model.physics.control_dt
    u = np.repeat((0.6 * model.rover.u_max * np.cos(2.0 * np.pi * t / 8.0))[:, None], 6, 1)
    u[:, ::2] += 3.0          # left wheels harder: the rover turns as well
    _, ra = drive_both(model, packed, ref, u, Pose2D(4.2, 3.0, 0.0))
    assert 'collision' in ra.violations           # the post was reached: clearance evaluated
    assert ra.log[-1, 1] > 4.5                     # and the rover did drive


def test_body_clearance_is_exact_with_the_bounds(model):
    packed = _rough_terrain()
    ref = _unbounded(packed)
    negative = 0
    for xs, Rb in random_body_states(model, packed, 300, 7, [4.0, 0.5], [9.0, 5.5]):
        for cap in (0.0, 0.1):
            a = body_clearance(model.P, packed.arrays, xs, Rb, cap)
            b = body_clearance(model.P, ref.arrays, xs, Rb, cap)
            assert a == b
            negative += a < 0.0
    assert negative > 20                           # collisions were among the cases
