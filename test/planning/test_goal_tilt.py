"""Issue 14 item 3 (in part): a goal on a plane too steep to stand on is answered 208 at once."""

import math

import numpy as np
import pytest

from rover_kinoplan.planning import Budget, Planner
from rover_kinoplan.terrain import build_terrain
from rover_kinoplan.errors import ErrorCode
from rover_kinoplan.types import PlannerStatus, Pose2D


def face(slope_deg, bumps=0.0, obstacles=()):
    """9 m × 6 m at 0.1 m: flat for x < 5 m, then a plane rising along x at ``slope_deg``
    up to x = 8.5 m; ``bumps`` [m] adds a checkerboard of that height on the face."""
    x = np.arange(90) * 0.1
    z = np.tile(math.tan(math.radians(slope_deg)) * np.clip(x - 5.0, 0.0, 3.5), (60, 1))
    if bumps:
        z[::2, 1::2] += bumps * (x[1::2] > 5.0)
    return build_terrain(z, 0.1, obstacles=list(obstacles))


def test_the_largest_rest_tilt_is_the_attitude_bounds_plus_the_plane_margin(config):
    pl = Planner(face(0.0), config)
    # cos τ = cos(0.5) cos(0.5), plus atan(2 · 5 mm / 1.2 m wheelbase)
    assert pl.max_rest_tilt() == pytest.approx(math.acos(math.cos(0.5) ** 2)
                                               + math.atan(0.01 / 1.2))
    assert math.degrees(pl.max_rest_tilt()) == pytest.approx(40.11, abs=0.01)


def test_a_goal_on_a_45_deg_plane_is_no_valid_path_before_any_search(config):
    pl = Planner(face(45.0), config)
    goal = Pose2D(7.0, 3.0, 0.0)
    assert pl.goal_plane_tilt(goal, 0.5) == pytest.approx(math.radians(45.0))
    res = pl.plan(Pose2D(2.0, 3.0, 0.0), goal, Budget(30.0, 100_000))
    assert res.status is PlannerStatus.NO_VALID_PATH
    assert int(res.error_code) == int(ErrorCode.NO_VALID_PATH) == 208
    assert res.stats.subgoals_processed == 0 and res.stats.planning_time_s < 5.0
    assert 'tilted 45.0 deg' in res.message


def test_a_standable_or_uneven_face_is_left_to_the_search(config):
    # 30°: a plane, but the rover can stand on it (heading along the contour: pitch 0)
    assert math.degrees(Planner(face(30.0), config).goal_plane_tilt(
        Pose2D(7.0, 3.0, 0.0), 0.5)) == pytest.approx(30.0)
    # 45° with 2 cm bumps: not a plane, so no proof — the pre-check abstains
    assert Planner(face(45.0, bumps=0.02), config).goal_plane_tilt(
        Pose2D(7.0, 3.0, 0.0), 0.5) is None
    # the plane must cover the goal disc plus the rover's reach: 0.5 m + 0.92 m here
    assert Planner(face(45.0), config).goal_plane_tilt(Pose2D(6.0, 3.0, 0.0), 0.5) is None
    # an obstacle within a wheelbase of the goal disc could prop the body: abstain too
    box = {'shape': 'box', 'center': [7.0, 5.3], 'size': [0.4, 0.4], 'yaw': 0.0,
           'height': 1.0}
    assert Planner(face(45.0, obstacles=[box]), config).goal_plane_tilt(
        Pose2D(7.0, 3.0, 0.0), 0.5) is None
