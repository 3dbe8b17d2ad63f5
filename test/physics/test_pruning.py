"""The body-clearance search skips obstacles by their bounding discs. It must skip only what
cannot change the result: every test here compares bit for bit with the same terrain whose
bounding discs cover the whole map (so nothing is skipped)."""


import numpy as np
from test.physics.physics_helpers import drive_both, random_body_states, with_arrays

from rover_kinoplan.physics import pack_terrain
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
    """The same terrain with every bounding disc covering the map: nothing is skipped."""
    obs = packed.arrays.obs.copy()
    obs[:, 2] = 1e9
    return with_arrays(packed, obs=obs)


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
