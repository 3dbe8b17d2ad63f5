"""Constraint evaluation (docs/DESIGN.md §5): collision (cross-checked with fcl), obstacles, map,
contact, speed, yaw rate, slip and torque bounds — each reported by name, time and value."""

import math

import numpy as np
import pytest

from test.physics.physics_helpers import incline
from rover_kinoplan.physics import init, pack_terrain, rollout
from rover_kinoplan.physics import layout as L
from rover_kinoplan.physics.obstacle_contact import body_clearance
from rover_kinoplan.physics.rigid import rotation_matrix, set_quat_from_euler
from rover_kinoplan.terrain import build_terrain
from rover_kinoplan.types import Pose2D


def test_body_clearance_agrees_with_fcl(model):
    """The compiled box–sphere clearance equals fcl's signed distance (±1 mm near contact)."""
    rng = np.random.default_rng(3)
    ny, nx, res = 41, 41, 0.1
    X, Y = np.meshgrid(np.arange(nx) * res, np.arange(ny) * res)
    ter = build_terrain(0.15 * np.sin(1.7 * X) * np.cos(1.3 * Y), res)
    packed = pack_terrain(ter)
    half = np.array([model.P[L.P_BOX_HX], model.P[L.P_BOX_HY], model.P[L.P_BOX_HZ]])
    xs = np.zeros(model.sizes['xs'])
    checked = 0
    for _ in range(150):
        x, y = rng.uniform(1.0, 3.0, 2)
        z = float(ter.grid.height(x, y)) + half[2] + rng.uniform(-0.15, 0.25)
        yaw, roll, pitch = rng.uniform(-math.pi, math.pi), *rng.uniform(-0.3, 0.3, 2)
        xs[L.S_BODY:L.S_BODY + 3] = (x, y, z)
        set_quat_from_euler(xs, L.S_BODY, yaw, roll, pitch)
        Rb = rotation_matrix(xs[L.S_BODY + 3:L.S_BODY + 7])
        mine = body_clearance(model.P, packed.arrays, xs, Rb, 0.1)
        ref = ter.collision.box_distance(xs[L.S_BODY:L.S_BODY + 3], Rb, half, obstacles=False)
        if abs(ref) > 2e-3:
            assert (mine < 0) == (ref < 0), (mine, ref)
        if -0.02 < ref < 0.1:
            assert mine == pytest.approx(ref, abs=1e-3)
            checked += 1
    print(f'collision cross-check: 150 random boxes, sign always equal, {checked} near-contact '
          'values within 1 mm of fcl')
    assert checked > 20


def _flat_with(obstacles):
    el = np.zeros((61, 101))
    return pack_terrain(build_terrain(el, 0.1, obstacles=obstacles,
                                      default=dict(name='g', mu_static=1.0, mu_kinetic=0.9)))


def test_obstacle_between_the_wheels_is_a_body_collision(model):
    """A post between the wheel tracks lets the wheels pass but hits the body box."""
    packed = _flat_with([{'shape': 'cylinder', 'center': [5.0, 3.0], 'radius': 0.2, 'height': 1.0}])
    s = init(model, packed, Pose2D(3.5, 3.0, 0.0))
    r = rollout(model, packed, s, np.full((400, 6), 2.0), stop=False)
    v = r.violations.get('collision')
    print(f'obstacle between wheels: {v}')
    assert v is not None and v.value < 0.0
    # the body front (C_A + body_length/2) had reached the post's surface at that time
    k = int(np.searchsorted(r.log[:, 0], v.t))
    x_front = r.log[k, 1] + model.rover.body_length / 2.0
    assert x_front == pytest.approx(5.0 - 0.2, abs=0.02)


def test_obstacle_in_a_wheel_track_blocks_the_wheel(model):
    """A wheel cannot drive through an obstacle: a wall across the left wheel track (clear of
    the body) stops the left wheels; no wheel footprint point ever gets more than 2 cm into it.
    """
    wall = (5.4, 5.6, 3.3, 3.9)                      # x0, x1, y0, y1 [m]
    packed = _flat_with([{'shape': 'box', 'center': [5.5, 3.6], 'size': [0.2, 0.6], 'yaw': 0.0,
                      'height': 1.0}])
    s = init(model, packed, Pose2D(4.0, 3.0, 0.0))
    R, ht = model.rover.wheel_radius, model.rover.track / 2.0
    deepest = -1.0
    for _ in range(300):
        rollout(model, packed, s, np.full((1, 6), 2.0), check=False, record=False)
        for a in range(model.n_axles):
            ax = s.axle(a)
            Ra = rotation_matrix(ax[3:7])
            f = np.array([Ra[1, 1], -Ra[0, 1]]) / np.hypot(Ra[1, 1], Ra[0, 1])
            for side in (1.0, -1.0):
                c = ax[:2] + side * ht * Ra[:2, 1]
                for p in (c - R * f, c, c + R * f):
                    depth = min(p[0] - wall[0], wall[1] - p[0], p[1] - wall[2], wall[3] - p[1])
                    deepest = max(deepest, depth)
    print(f'wall across the left wheel track: deepest wheel point inside {deepest * 1000:.2f} mm '
          f'after 3 s of 2 N*m; C_A at x={s.position[0]:.3f} m')
    assert deepest < 0.02
    assert s.position[0] < wall[0]


def test_off_map_reported_when_driving_off_the_grid(model, flat):
    s = init(model, flat, Pose2D(7.0, 4.0, 0.0))
    r = rollout(model, flat, s, np.full((300, 6), 5.0), stop=False)
    names = [v.name for v in r.violations.values()]
    print(f'driving off the map: first violation {r.violation}')
    assert 'off_map' in names


def test_contact_lost_on_both_sides_after_the_grace_period(model, flat):
    s = init(model, flat, Pose2D(4.0, 4.0, 0.0))
    for o in [L.S_BODY] + [L.S_AXLE + L.RB * a for a in range(model.n_axles)]:
        s.xs[o + 2] += 0.5           # lift the whole rover: it falls ~0.3 s
    r = rollout(model, flat, s, np.zeros((50, 6)), stop=False)
    grace = model.physics.contact_grace
    left, right = r.violations['contact_left'], r.violations['contact_right']
    print(f'falling rover: {left}; {right}')
    assert left.t == pytest.approx(grace, abs=2 * model.dt)
    assert right.t == pytest.approx(grace, abs=2 * model.dt)


def test_speed_yaw_rate_and_torque_bounds(model, flat):
    s = init(model, flat, Pose2D(2.0, 4.0, 0.0))
    r = rollout(model, flat, s, np.full((200, 6), 10.0))
    assert r.violation.name == 'speed'
    assert r.violation.value > model.rover.v_max + model.physics.speed_tolerance
    s = init(model, flat, Pose2D(4.0, 4.0, 0.0))
    r = rollout(model, flat, s, np.tile([-20.0, 20.0] * 3, (300, 1)), stop=False)
    assert r.violations['yaw_rate'].value > model.rover.yaw_rate_max
    s = init(model, flat, Pose2D(4.0, 4.0, 0.0))
    r = rollout(model, flat, s, np.full((5, 6), model.rover.u_max + 1.0))
    assert r.violation.name == 'torque' and r.violation.t == pytest.approx(model.dt)
    print(f'bounds: speed, yaw_rate ({model.rover.yaw_rate_max:.3f} rad/s) and torque reported')


def test_slip_reported_on_slippery_ground(model):
    packed = incline(0.0, mu_s=0.0, mu_k=0.0, sticky=False, size=(4.0, 3.0))
    s = init(model, packed, Pose2D(2.0, 1.5, 0.0))
    r = rollout(model, packed, s, np.full((50, 6), 5.0))
    print(f'slippery ground with torque: {r.violation}')
    assert r.violation.name == 'slip_long'
    assert abs(r.violation.value) > model.physics.slip_long_max
