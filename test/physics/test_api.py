"""API contract of the physics layer: shapes, copies, errors, logs."""

import numpy as np
import pytest

from rover_kinoplan.errors import KinoplanError
from rover_kinoplan.physics import RoverState, check, init, rollout, step
from rover_kinoplan.types import TRAJECTORY_COLUMNS, Pose2D


def test_init_gives_resting_state_on_the_ground(model, flat):
    s = init(model, flat, Pose2D(4.0, 4.0, 0.3))
    x, y, z, yaw, roll, pitch = s.pose()
    assert abs(x - 4.0) < 0.01 and abs(y - 4.0) < 0.01
    assert abs(yaw - 0.3) < 1e-3 and abs(roll) < 1e-3 and abs(pitch) < 1e-2
    assert s.t == 0.0 and s.v == 0.0 and s.omega == 0.0
    assert s.in_contact.all() and (s.normal_force > 100.0).all()
    assert not s.brakes.any()


def test_copy_is_independent_and_cheap(model, flat):
    s = init(model, flat, Pose2D(4.0, 4.0, 0.0))
    c = s.copy()
    rollout(model, flat, c, np.full((10, 6), 5.0))
    assert c.t > 0.09 and s.t == 0.0
    assert s.nbytes < 2_000      # two small arrays: the terrain holds the soil, no state


def test_step_advances_one_dt(model, flat):
    s = init(model, flat, Pose2D(4.0, 4.0, 0.0))
    step(model, flat, s, np.zeros(6))
    assert s.t == pytest.approx(model.dt)


def test_rollout_log_rows_and_columns(model, flat):
    s = init(model, flat, Pose2D(4.0, 4.0, 0.0))
    U = np.full((20, 6), 3.0)
    r = rollout(model, flat, s, U)
    assert r.log.shape == (21, len(TRAJECTORY_COLUMNS))
    assert np.allclose(np.diff(r.log[:, 0]), model.physics.control_dt)
    assert np.all(r.log[:-1, 9:] == 3.0) and np.all(r.log[-1, 9:] == 0.0)
    assert r.violation is None and r.ticks == 20


def test_bad_inputs_raise_one_line_errors(model, flat):
    s = init(model, flat, Pose2D(4.0, 4.0, 0.0))
    with pytest.raises(KinoplanError, match='torques'):
        rollout(model, flat, s, np.zeros((3, 5)))
    with pytest.raises(KinoplanError, match='off the map'):
        init(model, flat, Pose2D(-3.0, 4.0, 0.0))
    with pytest.raises(KinoplanError, match='NaN'):
        step(model, flat, s, np.array([np.nan] * 6))


def test_torque_constraint_reported(model, flat):
    s = init(model, flat, Pose2D(4.0, 4.0, 0.0))
    v = check(model, flat, s, np.full(6, 2 * model.rover.u_max))
    assert v is not None and v.name == 'torque' and v.limit == model.rover.u_max
    assert check(model, flat, s, np.zeros(6)) is None
    assert isinstance(s, RoverState)


@pytest.mark.parametrize('n_axles', [2, 4])
def test_two_and_four_axle_rovers(flat, n_axles):
    """n_a = 2..4 are supported: settled loads carry the weight, the rover drives forward."""
    from rover_kinoplan.config import RoverConfig
    from rover_kinoplan.physics import build_model
    m = build_model(RoverConfig(n_axles=n_axles))
    s = init(m, flat, Pose2D(4.0, 4.0, 0.0))
    N = s.normal_force
    assert N.shape == (2 * n_axles,) and s.in_contact.all()
    assert N.sum() == pytest.approx(m.total_mass * 9.81, rel=0.01)
    r = rollout(m, flat, s, np.full((30, 2 * n_axles), 3.0))
    assert r.violation is None and s.v > 0.1
    assert r.log.shape == (31, len(TRAJECTORY_COLUMNS))


def test_rebase_carries_the_state_to_another_step(model, flat):
    """rebase: every float carries over, step-counting grace counters are rescaled."""
    import dataclasses
    from rover_kinoplan.config import PhysicsConfig, RoverConfig
    from rover_kinoplan.physics import build_model, layout as L, rebase
    s = init(model, flat, Pose2D(4.0, 4.0, 0.0))
    rollout(model, flat, s, np.full((20, 6), 5.0))
    s.xi[L.I_GRACE_L], s.xi[L.I_GRACE_R] = 40, 7
    half = build_model(RoverConfig(), dataclasses.replace(PhysicsConfig(), dt=model.dt / 2))
    r = rebase(s, half)
    assert r.model is half and np.array_equal(r.xs, s.xs) and r.xs is not s.xs
    assert (r.xi[L.I_GRACE_L], r.xi[L.I_GRACE_R]) == (80, 14)     # same time at half the step
    others = np.setdiff1d(np.arange(len(s.xi)), [L.I_GRACE_L, L.I_GRACE_R])
    assert np.array_equal(r.xi[others], s.xi[others])
    # the rebased state steps at the new δt
    step(half, flat, r, np.zeros(6))
    assert r.t == pytest.approx(s.t + model.dt / 2)
    with pytest.raises(KinoplanError):
        rebase(s, build_model(RoverConfig(n_axles=2), PhysicsConfig()))
