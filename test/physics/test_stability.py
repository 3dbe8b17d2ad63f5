"""Stable step and the ``numerical`` violation (docs/DESIGN.md §4 Integration, §5)."""

import dataclasses
import math

import numpy as np
import pytest

from rover_kinoplan.config import PhysicsConfig, RoverConfig
from rover_kinoplan.errors import ConfigError, KinoplanError
from rover_kinoplan.physics import build_model, check, init, rollout
from rover_kinoplan.physics import layout as L
from rover_kinoplan.types import Pose2D
from test.physics.stability_repro import SPRING_PARAMS, edge_config, simulate, top_of_range

START = Pose2D(4.0, 4.0, 0.0)


def test_inertias_are_the_config_layers(model):
    """physics/model.py packs the masses and inertias the stable-step estimate uses."""
    rv = model.rover
    assert tuple(model.P[L.P_BODY_IXX:L.P_BODY_IZZ + 1]) == rv.body_inertia
    assert tuple(model.P[L.P_AXLE_IXX:L.P_AXLE_IZZ + 1]) == rv.axle_inertia
    assert tuple(model.axle_x) == rv.axle_x and model.axle_z == rv.axle_z
    assert rv.body_inertia == pytest.approx((1.5625, 5.3125, 6.25))


@pytest.mark.parametrize('name', SPRING_PARAMS)
def test_top_of_each_range_is_rejected_or_stable(name, flat):
    """Each stiffness/damping at the top of its declared range, default rover and δt: the
    model build rejects it with a message naming it, or the rover settles and drives 3 s with
    a finite state and no ``numerical`` violation."""
    phys = dataclasses.replace(PhysicsConfig(), **{name: top_of_range(name)})
    try:
        build_model(RoverConfig(), phys)
    except ConfigError as err:
        assert err.message.startswith('physics.') and 'physics.dt = 0.001 s' in err.message
        return
    ok, r, state = simulate(phys, flat)
    assert ok and 'numerical' not in r.violations
    assert np.all(np.isfinite(state.xs[L.S_BODY:L.S_AXLE + L.RB * 3]))


def test_every_parameter_at_its_accepted_bound_together_is_stable(flat):
    """The worst accepted combination (each spring raised in turn to the largest value the
    check accepts) simulates 3 s finite."""
    edge = edge_config()
    build_model(RoverConfig(), edge)
    assert edge.pitch_stiffness > 1.1 * PhysicsConfig().pitch_stiffness
    ok, r, _ = simulate(edge, flat)
    assert ok and r.violation is None


@pytest.fixture(scope='module')
def diverging(model):
    """The default model with its pitch stiffness patched to 1e8 N·m/rad after validation
    (ω·δt ≈ 30 for the axle pitch joint)."""
    P = model.P.copy()
    P[L.P_K_PITCH] = 1e8
    return dataclasses.replace(model, P=P)


@pytest.mark.parametrize('stop', [True, False])
def test_divergence_is_reported_unchecked(model, diverging, flat, stop):
    """check=False: the blow-up is a ``numerical`` violation; stop=True ends the rollout at
    the control tick where it appeared."""
    s = init(model, flat, START)
    r = rollout(diverging, flat, s, np.zeros((100, 6)), check=False, stop=stop)
    v = r.violation
    assert v is not None and v.name == 'numerical' and set(r.violations) == {'numerical'}
    assert v.value >= 1.0 and v.limit == 0.0 and 0.0 < v.t < 1.0
    if stop:
        assert r.ticks < 100 and v.t == pytest.approx(r.ticks * 0.01)
        assert not np.all(np.isfinite(r.log[-1]))
    else:
        assert r.ticks == 100


def test_divergence_is_reported_checked(model, diverging, flat):
    """check=True: ``numerical`` is recorded at the first non-finite step (the flying-apart
    rover violated other bounds before, while still finite: off_map with value 1, not NaN)."""
    s = init(model, flat, START)
    r = rollout(diverging, flat, s, np.zeros((100, 6)), check=True, stop=False)
    num = r.violations['numerical']
    assert num.value >= 1.0 and r.violation.t <= num.t
    assert all(math.isfinite(v.value) for k, v in r.violations.items() if k != 'numerical')


@pytest.mark.parametrize('check_on', [True, False])
def test_injected_nan_stops_at_once(model, flat, check_on):
    """A NaN in the body velocity: ``numerical`` within the first tick (at its first step
    with check, at the end of the tick without), and stop=True stops there."""
    s = init(model, flat, START)
    s.xs[L.S_BODY + L.RB_V] = math.nan
    r = rollout(model, flat, s, np.zeros((50, 6)), check=check_on, stop=True)
    assert r.ticks == 1 and r.violation.name == 'numerical'
    assert r.violation.t == pytest.approx(model.dt if check_on else 0.01)
    assert set(r.violations) == {'numerical'}


def test_single_state_check_reports_numerical(model, flat):
    s = init(model, flat, START)
    s.xs[L.S_AXLE + L.RB + L.RB_Q] = math.inf
    v = check(model, flat, s, np.zeros(6))
    assert v is not None and v.name == 'numerical' and v.value == 1.0


def test_init_reports_a_diverging_settle(diverging, flat):
    with pytest.raises(KinoplanError, match='numerical'):
        init(diverging, flat, START)


def test_numerical_is_the_last_code():
    assert L.VIOLATION_NAMES[-1] == 'numerical' and L.V_NUMERICAL == L.N_VIOLATIONS - 1
    assert L.VIOLATION_NAMES[:3] == ('off_map', 'collision', 'roll') and L.V_TORQUE == 10
