"""The body-clearance search skips obstacles by their bounding discs. It must skip only what
cannot change the result: every test here compares bit for bit with the same terrain whose
bounding discs cover the whole map (so nothing is skipped)."""

import dataclasses
import math

import numpy as np

from rover_kinoplan.physics import init, pack_terrain, rollout
from rover_kinoplan.physics import layout as L
from rover_kinoplan.physics.obstacles import body_clearance
from rover_kinoplan.physics.rigid import rotation_matrix, set_quat_from_euler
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


def _unbounded(ta):
    """The same terrain with every bounding disc covering the map: nothing is skipped."""
    obs = ta.obs.copy()
    obs[:, 2] = 1e9
    return dataclasses.replace(ta, obs=obs)


def test_driving_is_bit_identical_with_and_without_the_bounds(model):
    """Contact, obstacle push and every constraint over 4 s of driving up a rough slope into
    a post (body collision) and back."""
    ta = _rough_terrain()
    ref = _unbounded(ta)
    t = np.arange(400) * model.physics.control_dt
    u = np.repeat((0.6 * model.rover.u_max * np.cos(2.0 * np.pi * t / 8.0))[:, None], 6, 1)
    u[:, ::2] += 3.0          # left wheels harder: the rover turns as well
    runs = []
    for arrays in (ta, ref):
        s = init(model, arrays, Pose2D(4.2, 3.0, 0.0))
        runs.append((s, rollout(model, arrays, s, u, stop=False)))
    (sa, ra), (sb, rb) = runs
    assert np.array_equal(ra.log, rb.log)
    assert np.array_equal(sa.xs, sb.xs) and np.array_equal(sa.xi, sb.xi)
    assert {k: v.as_dict() for k, v in ra.violations.items()} == \
        {k: v.as_dict() for k, v in rb.violations.items()}
    assert 'collision' in ra.violations           # the post was reached: clearance evaluated
    assert ra.log[-1, 1] > 4.5                     # and the rover did drive


def test_body_clearance_is_exact_with_the_bounds(model):
    ta = _rough_terrain()
    ref = _unbounded(ta)
    rng = np.random.default_rng(7)
    half_z = model.P[L.P_BOX_HZ]
    xs = np.zeros(model.sizes['xs'])
    negative = 0
    for _ in range(300):
        x, y = rng.uniform([4.0, 0.5], [9.0, 5.5])
        z = float(ta.terrain.grid.height(x, y) if math.isfinite(ta.terrain.grid.height(x, y))
                  else 2.0) + half_z + rng.uniform(-0.1, 0.4)
        xs[L.S_BODY:L.S_BODY + 3] = (x, y, z)
        set_quat_from_euler(xs, L.S_BODY, *rng.uniform(-math.pi, math.pi, 1),
                            *rng.uniform(-0.3, 0.3, 2))
        Rb = rotation_matrix(xs[L.S_BODY + 3:L.S_BODY + 7])
        for cap in (0.0, 0.1):
            a = body_clearance(model.P, ta.tp, ta.sph, ta.sphi, ta.obs, ta.obs_fine, xs, Rb, cap)
            b = body_clearance(model.P, ref.tp, ref.sph, ref.sphi, ref.obs, ref.obs_fine, xs,
                               Rb, cap)
            assert a == b
            negative += a < 0.0
    assert negative > 20                           # collisions were among the cases
