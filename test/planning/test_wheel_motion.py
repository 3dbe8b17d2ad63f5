"""The simulated wheel spin of a plan (what ~/wheel_trajectory sends as velocities)."""

import numpy as np
import pytest

from rover_kinoplan.config import KinoplanConfig, PlannerConfig
from rover_kinoplan.planning import Budget, Planner
from rover_kinoplan.planning.wheel_motion import wheel_motion
from rover_kinoplan.terrain import build_terrain
from rover_kinoplan.types import TRAJECTORY_COLUMNS, Pose2D

COL = {n: i for i, n in enumerate(TRAJECTORY_COLUMNS)}


@pytest.fixture(scope='module')
def plan():
    terrain = build_terrain(np.zeros((60, 90)), 0.1)
    planner = Planner(terrain, KinoplanConfig())
    start = Pose2D(2.0, 3.0, 0.0)
    res = planner.plan(start, Pose2D(5.0, 3.0, 0.0),
                       budget=Budget(120.0, PlannerConfig().max_iterations))
    assert res.success, res.message
    return planner, start, res.trajectory


def test_rerun_reproduces_the_plan_and_reads_the_wheels(plan):
    planner, start, traj = plan
    angles, rates, xy = wheel_motion(planner.model, planner.packed, start, traj)
    n = len(traj)
    assert angles.shape == rates.shape == (n, 6) and xy.shape == (n, 2)
    # deterministic physics, same model and start: the re-run is the planned run
    np.testing.assert_allclose(xy, traj[:, [COL['x'], COL['y']]], atol=1e-9)
    assert np.all(angles[0] == 0.0)
    # on flat rigid ground a straight 3 m run: every wheel turned about 3 m / R (the front
    # wheels slip most at the start: measured 9 % more on the front left), and the spin
    # rates integrate to the angles (trapezoid over the 10 ms ticks)
    radius = KinoplanConfig().rover.wheel_radius
    dist = traj[-1, COL['x']] - traj[0, COL['x']]
    np.testing.assert_allclose(angles[-1], dist / radius, rtol=0.12)
    assert np.all(angles[-1] >= 0.99 * dist / radius)       # a driven wheel never turns less
    t = traj[:, COL['t']]
    integ = np.sum(0.5 * (rates[1:] + rates[:-1]) * np.diff(t)[:, None], axis=0)
    np.testing.assert_allclose(integ, angles[-1], rtol=0.02)


def test_empty_trajectory(plan):
    planner, start, _ = plan
    a, r, xy = wheel_motion(planner.model, planner.packed, start,
                            np.zeros((0, len(TRAJECTORY_COLUMNS))))
    assert a.shape == (0, 6) and r.shape == (0, 6) and xy.shape == (0, 2)
