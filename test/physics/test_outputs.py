"""The compiled accessors of a state (physics.outputs) read what RoverState's views read."""

import numpy as np
import pytest

from rover_kinoplan.physics import init, rollout
from rover_kinoplan.physics.outputs import (body_attitude, body_planar, wheel_in_contact,
                                            wheel_kinetic_grip, wheel_outputs, wheel_slip)
from rover_kinoplan.types import Pose2D


@pytest.fixture
def moving(model, flat):
    """A rover 1 s into a left-turning drive: every output non-trivial."""
    s = init(model, flat, Pose2D(3.0, 3.0, 0.3))
    u = np.tile([14.0, 8.0] * (model.n_wheels // 2), (100, 1))
    rollout(model, flat, s, u, check=False, record=False)
    return s


def test_body_accessors_match_the_state_views(model, moving):
    s = moving
    x, y, _, yaw, roll, pitch = s.pose()
    assert body_planar(model.P, s.xs) == (x, y, yaw, s.v, s.omega)
    assert body_attitude(model.P, s.xs) == (roll, pitch)
    assert abs(s.v) > 0.05 and abs(s.omega) > 1e-3


def test_wheel_accessors_match_the_state_views(model, moving):
    s, nw = moving, model.n_wheels
    arrays = [np.zeros(nw) for _ in range(6)]
    wheel_outputs(model.P, s.xs, *arrays)
    contact, normal, mu_s, ty, rate, slat = arrays
    assert np.array_equal(contact > 0.5, s.in_contact)
    assert np.array_equal(normal, s.normal_force) and np.array_equal(mu_s, s.mu_static)
    assert np.array_equal(ty, s.terrain_torque) and np.array_equal(rate, s.wheel_rate)
    assert np.array_equal(slat, s.slip_lat)
    for w in range(nw):
        assert wheel_in_contact(model.P, s.xs, w) == bool(s.in_contact[w])
        assert wheel_slip(model.P, s.xs, w) == (s.slip_long[w], s.slip_lat[w])
        want = s.mu_kinetic[w] * s.normal_force[w] if s.in_contact[w] else 0.0
        assert wheel_kinetic_grip(model.P, s.xs, w) == want
    assert s.in_contact.all() and (s.normal_force > 50.0).all()
