"""Issue 14 item 5: lateral friction (6) in the yaw-rate bound, coasting over μ = 0 ground."""

import math

import numpy as np
import pytest

from rover_kinoplan import physics
from rover_kinoplan.bench.suite.runner import reversals
from rover_kinoplan.planning import Budget, Planner
from rover_kinoplan.planning.control import accel_bounds, yaw_rate_limit
from rover_kinoplan.planning.motion import coast_frictionless
from rover_kinoplan.terrain import build_terrain
from rover_kinoplan.types import PlannerStatus, Pose2D

M, IZ, R, D, UMAX, G = 96.0, 20.0, 0.2, 0.8, 30.0, 9.81
ROVER = (M, IZ, R, D, UMAX, G)


def lateral_bound(mu, v, rho, roll=0.0):
    """(6)+(7) through accel_bounds, then the yaw-rate bound at speed v (θ̇_max 10 rad/s)."""
    out = np.zeros(6)
    accel_bounds(ROVER, roll, 0.0, v, rho, np.ones(6), np.full(6, M * G / 6), np.asarray(mu),
                 out)
    return out, yaw_rate_limit(v, rho, 10.0, out[4], out[5])


def test_inequality_6_bounds_the_yaw_rate_by_lateral_friction():
    # μ = 0.1 on all wheels, v = 0.5 m/s, ρ = 0.1 m so that curvature (v/ρ = 5 rad/s, a_y
    # 2.5 m/s²) does not bind: |a_y| ≤ Σ μ N / m = 0.1 g = 0.981 m/s², |ω| ≤ 0.981 / 0.5
    out, wl = lateral_bound(np.full(6, 0.1), 0.5, 0.1)
    assert out[5] == pytest.approx(0.981) and out[4] == pytest.approx(-0.981)
    assert wl == pytest.approx(1.962)
    # two of six wheels on μ = 0: two thirds of the lateral capacity
    out, wl = lateral_bound(np.array([0.0, 0.0, 0.1, 0.1, 0.1, 0.1]), 0.5, 0.1)
    assert wl == pytest.approx(1.962 * 4 / 6)
    # all wheels on μ = 0: no yaw rate at all while moving
    assert lateral_bound(np.zeros(6), 0.5, 0.1)[1] == 0.0
    # on rigid ground (μ 0.8) at the nominal speed curvature (7) binds: v/ρ_min
    assert lateral_bound(np.full(6, 0.8), 0.4, 2.5)[1] == pytest.approx(0.4 / 2.5)
    # on a side slope gravity takes part of the capacity: roll 0.1 rad, μ 0.1, the
    # downhill-side bound is (Σ μ N − m g sin φ)/m (normal forces kept at m g / 6 here)
    out, wl = lateral_bound(np.full(6, 0.1), 0.5, 0.1, roll=0.1)
    small = 0.981 - G * math.sin(0.1)
    assert min(-out[4], out[5]) == pytest.approx(small)
    assert wl == pytest.approx(small / 0.5)


def test_a_frictionless_wheel_gets_only_the_torque_that_removes_its_slip():
    contact = np.array([1.0, 1.0, 1.0, 0.0, 1.0, 1.0])
    mu = np.array([0.0, 0.8, 0.0, 0.0, 0.8, 0.0])
    s_long = np.array([0.01, 0.05, -0.02, 0.3, 0.0, 2.0])
    u = np.full(6, 7.0)
    u_prev = np.full(6, 5.0)
    gain = 0.06 / (0.2 * 0.02)          # I_y / (R τ), τ = 2 ticks of 10 ms: 15 N·m·s/m
    coast_frictionless(contact, mu, s_long, gain, 25.0, u, u_prev)
    # wheels 0, 2, 5 on μ = 0: 15 · s (wheel 5 saturated at 25 N·m); 1, 4 grip; 3 in the air
    assert np.allclose(u, [0.15, 7.0, -0.3, 7.0, 7.0, 25.0])
    assert np.allclose(u_prev, [0.15, 5.0, -0.3, 5.0, 5.0, 25.0])


@pytest.fixture(scope='module')
def strip_terrain():
    """9 m × 6 m flat, a full-width μ = 0 strip x ∈ [4.0, 5.6] m (wider than the 1.2 m
    wheelbase: for a while no wheel grips)."""
    x = np.arange(90) * 0.1
    labels = np.zeros((60, 90), np.uint8)
    labels[:, (x >= 4.0 - 1e-9) & (x <= 5.6 + 1e-9)] = 1
    classes = {1: {'name': 'ice', 'mu_static': 0.0, 'mu_kinetic': 0.0, 'sticky': False}}
    return build_terrain(np.zeros((60, 90)), 0.1, labels=labels, classes=classes)


def test_a_mu0_strip_is_crossed_straight_by_coasting(strip_terrain, config):
    start, goal = Pose2D(1.5, 3.0, 0.0), Pose2D(7.5, 3.0, 0.0)
    res = Planner(strip_terrain, config).plan(start, goal, Budget(60.0, 100_000))
    assert res.status is PlannerStatus.SUCCESS, res.message
    traj = res.trajectory
    assert reversals(traj, config.planner.rest_speed) == 0
    # while every wheel stands on the strip (body x ∈ [4.0 + 0.6, 5.6 − 0.6] m, 5 cm
    # margin) no tangential force acts on level ground: speed and heading are constant
    on = (traj[:, 1] >= 4.65) & (traj[:, 1] <= 4.95)
    assert on.sum() > 20
    v, yaw = traj[on, 7], traj[on, 4]
    assert v.min() > 0.1 and np.ptp(v) < 2e-3 and np.ptp(yaw) < 2e-3
    # the planned torques replay with the true model, every constraint met
    model = physics.build_model(config.rover, config.physics)
    packed = physics.pack_terrain(strip_terrain)
    ro = physics.rollout(model, packed, physics.init(model, packed, start), traj[:-1, 9:15])
    assert ro.violation is None
