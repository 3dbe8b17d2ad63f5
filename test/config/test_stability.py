"""The stable-step estimate and check of the config layer (rover_kinoplan/config/stability.py)."""

import dataclasses
import math
import re

import pytest

from rover_kinoplan.config import KinoplanConfig, PhysicsConfig, RoverConfig
from rover_kinoplan.config.schema import fields_of
from rover_kinoplan.config.stability import (SAFETY, check_stable_step, joint_estimates,
                                             stable_step_estimate, step_limit)
from rover_kinoplan.errors import ConfigError, ErrorCode

SPRING_PARAMS = [f.name for f in fields_of(PhysicsConfig)
                 if 'stiffness' in f.name or 'damping' in f.name]


def _grows(omega, gamma, h, steps=4000):
    """Iterate semi-implicit Euler on x'' = -ω² x - γ x' and say whether it diverged."""
    x, v = 1.0, 0.1 / h
    for _ in range(steps):
        v += h * (-omega * omega * x - gamma * v)
        x += h * v
        if abs(x) + abs(v) * h > 1e3:
            return True
    return False


@pytest.mark.parametrize('omega, gamma', [(100.0, 0.0), (100.0, 50.0), (100.0, 400.0),
                                          (10.0, 1000.0), (0.0, 300.0)])
def test_step_limit_is_the_iteration_bound(omega, gamma):
    """h_lim = 4 / (γ + √(γ² + 4ω²)): stable 2 % below it, diverging 2 % above it."""
    h = step_limit(omega, gamma)
    assert not _grows(omega, gamma, 0.98 * h)
    assert _grows(omega, gamma, 1.02 * h)
    if gamma == 0.0:
        assert omega * h == pytest.approx(2.0)
    if omega == 0.0:
        assert gamma * h == pytest.approx(2.0)


def test_estimate_names_every_spring_parameter():
    """One (name, ω, δt_max) per stiffness and damping, with the default step below each."""
    est = stable_step_estimate(RoverConfig(), PhysicsConfig())
    assert sorted(name for name, _, _ in est) == sorted(SPRING_PARAMS)
    for name, omega, dt_max in est:
        assert omega >= 0.0 and PhysicsConfig().dt <= dt_max, name
    # the pitch joint of the default rover: ω² = κ (1/I_axle,yy + 3/I_body,yy)
    rv = RoverConfig()
    w = 1.0 / rv.axle_inertia[1] + 3.0 / rv.body_inertia[1]
    pitch = {n: (o, d) for n, o, d in est}['pitch_stiffness']
    assert pitch[0] == pytest.approx(math.sqrt(3.0e3 * w))
    assert w == pytest.approx(1 / 0.12 + 3 / 5.3125)


@pytest.mark.parametrize('n_axles', [2, 3, 4])
def test_defaults_pass(n_axles):
    check_stable_step(RoverConfig(n_axles=n_axles), PhysicsConfig())
    KinoplanConfig.from_dict({'rover': {'n_axles': n_axles}})


def test_builtin_scenarios_pass():
    from rover_kinoplan.scenario import builtin_names, load_scenario
    for name in builtin_names():
        sc = load_scenario(name)
        check_stable_step(sc.config.rover, sc.config.physics)


BAD = [
    # (physics overrides, blamed parameter, largest stable step [s], largest stable value)
    ({'pitch_stiffness': 1e5}, 'pitch_stiffness', 8.80e-4, 4.58e4),
    ({'roll_stiffness': 1.5e5, 'pitch_stiffness': 1e5, 'pivot_stiffness_v': 2e5},
     'pitch_stiffness', 8.80e-4, 4.58e4),
    ({'contact_stiffness': 1e8}, 'contact_stiffness', 2.82e-4, 6.24e6),
    ({'contact_damping': 1e6}, 'contact_damping', 7.2e-6, 7.03e3),
    ({'pivot_stiffness_h': 1e8}, 'pivot_stiffness_h', 1.95e-4, 1.88e6),
    ({'roll_damping': 1e5}, 'roll_damping', 4.98e-6, 480.0),
    ({'sticky_stiffness': 1e8}, 'sticky_stiffness', 9.0e-5, 2.64e5),
    ({'limit_stiffness': 1e7}, 'limit_stiffness', 1.22e-4, 6.28e4),
]


@pytest.mark.parametrize('overrides, name, dt_max, largest', BAD,
                         ids=[','.join(b[0]) for b in BAD])
def test_check_rejects_with_one_readable_message(overrides, name, dt_max, largest):
    """At load time (KinoplanConfig.from_dict) with INVALID_REQUEST and a message naming the
    parameter, its value, δt, the largest stable step and the largest stable value."""
    with pytest.raises(ConfigError) as exc:
        KinoplanConfig.from_dict({'physics': overrides})
    err = exc.value
    assert err.code == ErrorCode.INVALID_REQUEST
    msg = err.message
    assert msg.startswith(f'physics.{name}: {overrides[name]:.6g} ')
    assert 'physics.dt = 0.001 s' in msg
    step = float(re.search(r'largest stable step is ([0-9.e+-]+) s', msg).group(1))
    value = float(re.search(rf'largest stable {name} at this step: ([0-9.e+-]+)', msg).group(1))
    assert step == pytest.approx(dt_max, rel=0.02)
    assert value == pytest.approx(largest, rel=0.02)
    # the reported value is the boundary: just below it passes, just above it fails
    ph = dataclasses.replace(PhysicsConfig(), **overrides)
    check_stable_step(RoverConfig(), dataclasses.replace(ph, **{name: value * 0.99}))
    with pytest.raises(ConfigError):
        check_stable_step(RoverConfig(), dataclasses.replace(ph, **{name: value * 1.02}))


def test_check_follows_the_step_and_the_masses():
    """The same pitch stiffness passes at a smaller δt and fails on a lighter axle (where the
    load-scaled sticky spring of a braked wheel, estimated at twice the nominal load, is out
    of its stable range too)."""
    ph = dataclasses.replace(PhysicsConfig(), pitch_stiffness=4e4)
    check_stable_step(RoverConfig(), ph)
    with pytest.raises(ConfigError, match='axle pitch joint|sticky contact'):
        check_stable_step(RoverConfig(axle_mass=6.0), ph)
    stiff = dataclasses.replace(PhysicsConfig(), pitch_stiffness=1e5)
    check_stable_step(RoverConfig(), dataclasses.replace(stiff, dt=5e-4, control_dt=0.01))


def test_safety_factor_is_applied():
    e = max(joint_estimates(RoverConfig(), PhysicsConfig()), key=lambda e: e.dt / e.dt_max)
    assert e.dt_max == pytest.approx(SAFETY * e.dt_limit) and SAFETY == 0.6
