"""The planner's final body check against the obstacles' true shapes (planning/body_check.py).

Hand-made trajectories drive the body box into a box and a cylinder (first penetrating row
and depth against the analytic values), past a non-convex polygon that its disc cover would
flag, and over a terrain without obstacles (no fcl object is ever built); a real plan over a
post whose disc cover is wrong on purpose is answered NO_VALID_PATH (208).
"""

import dataclasses
import math
import re

import numpy as np
import pytest

from rover_kinoplan import physics
from rover_kinoplan.config import KinoplanConfig
from rover_kinoplan.planning.body_check import (PENETRATION_TOLERANCE, body_half_extents,
                                                body_rotations, check_trajectory)
from rover_kinoplan.planning.budget import Budget
from rover_kinoplan.planning.low_level import state_row
from rover_kinoplan.planning.planner import Planner
from rover_kinoplan.terrain import DiscCover, build_terrain
from rover_kinoplan.terrain.obstacles import make_obstacle
from rover_kinoplan.types import PlannerStatus, Pose2D

from .conftest import flat

CONFIG = KinoplanConfig()
MODEL = physics.build_model(CONFIG.rover, CONFIG.physics)
HX, HY, HZ = body_half_extents(MODEL)
DT = CONFIG.physics.control_dt


def drive(p0, heading, speed, duration, z, *, roll=0.0, pitch=0.0):
    """Rows of a straight drive of the body centre from ``p0`` (x, y) along ``heading``."""
    t = np.arange(int(round(duration / DT)) + 1) * DT
    traj = np.zeros((len(t), 15))
    traj[:, 0] = t
    traj[:, 1] = p0[0] + speed * t * math.cos(heading)
    traj[:, 2] = p0[1] + speed * t * math.sin(heading)
    traj[:, 3] = z
    traj[:, 4:7] = heading, roll, pitch
    traj[:, 7] = speed
    return traj


def first_tick_after(t):
    """Time of the first control tick strictly after ``t`` [s]."""
    return (math.floor(t / DT + 1e-9) + 1) * DT


def test_body_box_is_the_physics_box():
    """Half extents = rover body / 2, and the rows' ZYX angles give the state's rotation."""
    assert (HX, HY, HZ) == pytest.approx((0.5 * CONFIG.rover.body_length,
                                          0.5 * CONFIG.rover.body_width,
                                          0.5 * CONFIG.rover.body_height))
    yy, xx = np.mgrid[0:60, 0:90] * 0.1
    ter = build_terrain(0.15 * xx + 0.15 * yy, 0.1)       # rolled, pitched and yawed at rest
    packed = physics.pack_terrain(ter, CONFIG.rover.wheel_radius)
    state = physics.init(MODEL, packed, Pose2D(4.5, 3.0, 0.4))
    w, x, y, z = state.quaternion
    quat = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    row = state_row(state)
    assert abs(row[5]) > 0.03 and abs(row[6]) > 0.03            # a real tilt
    assert body_rotations(row[None])[0] == pytest.approx(quat, abs=1e-12)
    assert row[1:4] == pytest.approx(state.position)             # rows hold the box centre


def test_drive_into_a_pitched_box_obstacle():
    yaw = 0.3
    u = np.array([math.cos(yaw), math.sin(yaw)])
    c = np.array([5.0, 3.0])
    ter = flat(obstacles=[{'shape': 'cylinder', 'center': [1.0, 5.0], 'radius': 0.3,
                           'height': 1.0},
                          {'shape': 'box', 'center': list(c), 'size': [1.0, 1.2], 'yaw': yaw,
                           'height': 1.0}])
    pitch, v = 0.1, 0.5
    traj = drive(c - 3.0 * u, yaw, v, 6.0, 0.5, pitch=pitch)
    hit = check_trajectory(ter, MODEL, traj)
    # the box face 0.5 m from the centre along u; the pitched body reaches hx·cos + hz·sin
    reach = HX * math.cos(pitch) + HZ * math.sin(pitch)
    t_contact = (3.0 - 0.5 - reach) / v
    expected_t = first_tick_after(t_contact + PENETRATION_TOLERANCE / v)
    assert hit is not None and (hit.obstacle, hit.shape) == (1, 'box')
    assert abs(hit.t - expected_t) <= DT + 1e-9
    assert hit.depth == pytest.approx(v * (hit.t - t_contact), abs=0.01)
    assert hit.depth > PENETRATION_TOLERANCE
    assert hit.t == traj[hit.row, 0] and (hit.x, hit.y) == tuple(traj[hit.row, 1:3])
    assert 'obstacles[1] (box)' in hit.message and '\n' not in hit.message
    # every row before it is clear or merely touching
    world = ter.obstacle_world
    R = body_rotations(traj)
    assert all(world.box_distance(traj[k, 1:4], R[k], (HX, HY, HZ)) >= -PENETRATION_TOLERANCE
               for k in range(hit.row - 30, hit.row))


def test_drive_into_a_cylinder():
    ter = flat(obstacles=[{'shape': 'cylinder', 'center': [5.0, 3.0], 'radius': 0.4,
                           'height': 0.8}])
    v = 0.4
    traj = drive((2.0, 3.0), 0.0, v, 8.0, 0.45, roll=0.08)
    hit = check_trajectory(ter, MODEL, traj)
    t_contact = (5.0 - 0.4 - HX - 2.0) / v                       # front face meets the side
    assert hit is not None and (hit.obstacle, hit.shape) == (0, 'cylinder')
    assert abs(hit.t - first_tick_after(t_contact + PENETRATION_TOLERANCE / v)) <= DT + 1e-9
    assert hit.depth == pytest.approx(v * (hit.t - t_contact), abs=0.01)
    # above the cylinder top (0.8 m) the same drive is clear
    assert check_trajectory(ter, MODEL, drive((2.0, 3.0), 0.0, v, 8.0, 0.8 + HZ + 0.01)) is None


U_SHAPE = [[4.0, 1.5], [7.0, 1.5], [7.0, 4.5], [4.0, 4.5],
           [4.0, 3.3], [6.0, 3.3], [6.0, 2.7], [4.0, 2.7]]     # notch 0.6 m wide, 2 m deep


def _disc_clearance(traj, centers, radii):
    """Smallest signed distance of the rows' yaw-only body footprints to discs (the physics'
    disc-cover test, physics.obstacle_contact._disc_clearance)."""
    best = np.inf
    for row in traj:
        c, s = math.cos(row[4]), math.sin(row[4])
        d = centers - row[1:3]
        u, w = d @ [c, s], d @ [-s, c]
        ou, ow = np.maximum(np.abs(u) - HX, 0), np.maximum(np.abs(w) - HY, 0)
        inside = (ou == 0) & (ow == 0)
        dist = np.where(inside, -np.minimum(HX - np.abs(u), HY - np.abs(w)), np.hypot(ou, ow))
        best = min(best, float(np.min(dist - radii)))
    return best


def test_clears_a_non_convex_polygon_its_discs_would_flag():
    ter = flat(nx=90, ny=60, obstacles=[{'shape': 'polygon', 'points': U_SHAPE,
                                         'height': 0.8}])
    ob = ter.obstacles[0]
    # into the notch: 5 cm from both side walls (y 2.75..3.25) and from its end (x 6.0)
    traj = drive((2.0, 3.0), 0.0, 0.5, (6.0 - 0.05 - HX - 2.0) / 0.5, 0.5)
    assert traj[-1, 1] + HX == pytest.approx(5.95)
    assert ter.obstacle_world.n_shapes > 1                       # split into convex prisms
    assert check_trajectory(ter, MODEL, traj) is None
    R = body_rotations(traj)
    clear = min(ter.obstacle_world.box_distance(traj[k, 1:4], R[k], (HX, HY, HZ))
                for k in range(len(traj)))
    assert clear == pytest.approx(0.05, abs=1e-3)
    # the bounding disc and even the finest disc cover would call it a body collision
    assert _disc_clearance(traj, *ob.cover.levels[0]) < -0.5
    assert _disc_clearance(traj, *ob.cover.finest) < 0.0
    # 6 cm farther in, the body is 1 cm inside the notch end
    pushed = traj[-1:].copy()
    pushed[0, 1] += 0.06
    hit = check_trajectory(ter, MODEL, pushed)
    assert hit is not None and (hit.obstacle, hit.shape) == (0, 'polygon')
    assert hit.depth == pytest.approx(0.01, abs=1e-3)


def test_no_obstacles_never_builds_fcl_objects(monkeypatch, config):
    from rover_kinoplan.terrain import collision

    class NoFcl:
        def __getattr__(self, name):
            raise AssertionError(f'fcl.{name} used on a terrain without obstacles')
    monkeypatch.setattr(collision, 'fcl', NoFcl())
    ter = flat()
    assert check_trajectory(ter, MODEL, drive((2.0, 3.0), 0.0, 0.5, 4.0, 0.5)) is None
    res = Planner(ter, config).plan(Pose2D(2.0, 3.0, 0.0), Pose2D(3.5, 3.0, 0.0),
                                    Budget.from_config(config.planner))
    assert res.status is PlannerStatus.SUCCESS, res.message
    assert 'obstacle_world' not in ter.__dict__ and 'collision' not in ter.__dict__


def test_plan_through_a_post_its_discs_miss_is_no_valid_path(config):
    """A thin post under the body between the wheels, its disc cover moved away on purpose:
    the search (discs) drives over it, the fcl check (true shape) rejects the plan."""
    base = flat()
    post = make_obstacle({'shape': 'box', 'center': [3.55, 3.05], 'size': [0.04, 0.04],
                          'height': 0.45}, base.grid.height, levels=4)
    far = (np.array([[0.5, 0.5]]), np.array([0.01]))
    wrong = dataclasses.replace(post, cover=DiscCover((far,), 0.0))
    ter = build_terrain(np.zeros((60, 90)), 0.1, obstacles=[wrong])
    assert not ter.occupancy.any()                  # between the samples: the grid misses it
    start, goal = Pose2D(2.0, 3.0, 0.0), Pose2D(5.0, 3.0, 0.0)
    res = Planner(ter, config).plan(start, goal, Budget.from_config(config.planner))
    assert res.status is PlannerStatus.NO_VALID_PATH and res.error_code == 208
    m = re.fullmatch(r'final body check \(fcl\): the body box penetrates obstacles\[0\] \(box\) '
                     r'by ([\d.]+) mm at t = ([\d.]+) s \(x [\d.]+, y [\d.]+\); .*', res.message)
    assert m, res.message
    # the search itself had reached the goal: only the check turned it down
    assert res.final_pose.distance(goal) <= config.planner.goal_tolerance_xy
    depth, t = float(m.group(1)) / 1000.0, float(m.group(2))
    row = res.trajectory[np.argmin(np.abs(res.trajectory[:, 0] - t))]
    # there the body bottom is below the post top, and seen from above the yawed body
    # overlaps the post's square by the depth (the shallowest way out is sideways)
    assert depth > PENETRATION_TOLERANCE
    assert row[3] - HZ < 0.45 - 0.03
    overlap = _rect_overlap(row[1:3], row[4], (HX, HY), (3.55, 3.05), 0.0, (0.02, 0.02))
    assert depth == pytest.approx(overlap, abs=1e-3)


def _rect_overlap(c1, yaw1, h1, c2, yaw2, h2):
    """Planar penetration depth of two rectangles (separating axis test; <= 0: apart)."""
    def corners(c, yaw, h):
        u, w = np.array([math.cos(yaw), math.sin(yaw)]), np.array([-math.sin(yaw), math.cos(yaw)])
        return np.array([c + a * h[0] * u + b * h[1] * w for a in (-1, 1) for b in (-1, 1)]), (u, w)
    p1, axes1 = corners(np.asarray(c1), yaw1, h1)
    p2, axes2 = corners(np.asarray(c2), yaw2, h2)
    best = np.inf
    for ax in (*axes1, *axes2):
        a, b = p1 @ ax, p2 @ ax
        best = min(best, min(a.max() - b.min(), b.max() - a.min()))
    return best
