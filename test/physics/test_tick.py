"""The control tick (physics.tick): the slip bound on its mean (physics.constraints), alone and
inside a rollout, and the tick itself: its steps, its filter and slip means, when it stops."""

import math

import numpy as np
import pytest

from rover_kinoplan.physics.layout import N_VIOLATIONS, V_SLIP_LAT, V_SLIP_LONG
from rover_kinoplan.physics.constraints import slip_tick_excess, tick_slip_check


def _sums(long_steps, lat_steps):
    """(3, n_w) tick sums from per-step slips (NaN = wheel not in contact that step)."""
    lo, la = np.asarray(long_steps, float), np.asarray(lat_steps, float)
    c = ~np.isnan(lo)
    return np.array([np.where(c, lo, 0).sum(0), np.where(c, la, 0).sum(0), c.sum(0)], float)


def test_oscillating_per_step_slip_passes_on_its_mean():
    # wheel 0 oscillates ±0.1 m/s per step (over a 0.08 m/s bound) around a zero mean
    acc = _sums([[0.1, 0.0], [-0.1, 0.0], [0.1, 0.0], [-0.1, 0.0]], [[0.0, 0.0]] * 4)
    out = np.zeros(2)
    assert slip_tick_excess(acc, 0.08, 0.08, out) == -1
    assert out[0] == 0.0 and np.all(acc == 0.0)          # sums are reset for the next tick


def test_lasting_slip_and_steps_without_contact():
    # wheel 1 slips sideways 0.09 m/s on the 2 steps it touches; its lost-contact steps
    # do not dilute the mean
    acc = _sums([[0.0, 0.01], [0.0, np.nan], [0.0, 0.01], [0.0, np.nan]],
                [[0.0, 0.09], [0.0, 0.0], [0.0, 0.09], [0.0, 0.0]])
    out = np.zeros(2)
    assert slip_tick_excess(acc, 0.08, 0.08, out) == V_SLIP_LAT
    assert math.isclose(out[1], 0.09) and math.isclose(out[0], 0.01)
    acc = _sums([[-0.085, 0.0]] * 3, [[0.1, 0.0]] * 3)
    assert slip_tick_excess(acc, 0.08, 0.08, out) == V_SLIP_LONG   # long reported first


def test_tick_check_records_first_violations_and_peaks():
    viol = np.zeros((N_VIOLATIONS, 3))
    viol[:, 0] = -1.0
    peak, mean = np.zeros(4), np.zeros(2)
    acc = _sums([[0.05, 0.0]] * 2, [[0.0, 0.02]] * 2)
    assert tick_slip_check(acc, 0.08, 0.08, 0.01, mean, viol, peak) == -1
    assert (viol[:, 0] < 0).all() and math.isclose(peak[0], 0.05)
    acc = _sums([[0.1, 0.0]] * 2, [[0.0, 0.09]] * 2)
    assert tick_slip_check(acc, 0.08, 0.08, 0.02, mean, viol, peak) == V_SLIP_LONG
    assert viol[V_SLIP_LONG].tolist() == [0.02, 0.1, 0.08]
    assert viol[V_SLIP_LAT].tolist() == [0.02, 0.09, 0.08]      # both recorded
    acc = _sums([[0.2, 0.0]] * 2, [[0.0, 0.0]] * 2)
    tick_slip_check(acc, 0.08, 0.08, 0.03, mean, viol, peak)
    assert viol[V_SLIP_LONG, 0] == 0.02 and math.isclose(peak[0], 0.2)   # first one kept


# ---- the control tick itself (physics.tick.control_tick) --------------------------------

def _settled(model, flat):
    from rover_kinoplan.physics import init
    from rover_kinoplan.types import Pose2D
    return init(model, flat, Pose2D(4.0, 4.0, 0.0))


def _work(model, flat, tyf):
    from rover_kinoplan.physics.timestep import make_work, no_violations
    return make_work(model.P, no_violations(), np.zeros(4), tyf)


def test_a_tick_is_its_steps_with_the_filter_and_slip_means_of_those_steps(model, flat):
    """One tick == steps_per_tick single steps; the T_y low-pass and the per-wheel mean
    longitudinal slip are those of the same steps, bit for bit."""
    from rover_kinoplan.physics import layout as L
    from rover_kinoplan.physics.timestep import LIM_TY_GAIN, step_core
    from rover_kinoplan.physics.tick import control_tick
    s = _settled(model, flat)
    ref = s.copy()
    u = np.full(model.n_wheels, 12.0)
    nw, alpha = model.n_wheels, 0.3
    tyf = np.full(nw, 1.0)
    work = _work(model, flat, tyf)
    work.limits[LIM_TY_GAIN] = alpha
    assert control_tick(model.P, flat.arrays, work, s.xs, s.xi, u, True, False) == -1

    rw = _work(model, flat, np.zeros(0))
    want = np.full(nw, 1.0)
    slip, n = np.zeros(nw), np.zeros(nw)
    for _ in range(model.steps_per_tick):
        step_core(model.P, flat.arrays, rw, ref.xs, ref.xi, u)
        want += alpha * (ref.terrain_torque - want)
        slip += np.where(ref.in_contact, ref.slip_long, 0.0)
        n += ref.in_contact
    assert np.array_equal(s.xs, ref.xs)
    assert np.array_equal(tyf, want)
    assert np.all(n == model.steps_per_tick)
    np.testing.assert_allclose(work.tick_slip_long, slip / n, rtol=1e-12, atol=1e-15)
    assert np.all(work.acc == 0.0)                 # the tick sums are reset for the next tick
    assert s.t == pytest.approx(ref.t) and ref.xi[L.I_GRACE_L] == 0


@pytest.mark.parametrize('stop', [True, False])
def test_a_violating_step_ends_the_tick_only_when_asked(model, flat, stop):
    """A torque above u_max violates ``torque`` at the first step: with ``stop`` the tick ends
    after that step, without it the tick runs to its end; both report the code and record
    the first violation at the first step's time."""
    from rover_kinoplan.physics.layout import V_TORQUE
    from rover_kinoplan.physics.tick import control_tick
    s = _settled(model, flat)
    t0 = s.t
    work = _work(model, flat, np.zeros(0))
    u = np.full(model.n_wheels, 1.5 * model.rover.u_max)
    assert control_tick(model.P, flat.arrays, work, s.xs, s.xi, u, True, stop) == V_TORQUE
    steps = 1 if stop else model.steps_per_tick
    assert s.t == pytest.approx(t0 + steps * model.dt)
    assert work.viol[V_TORQUE, 0] == pytest.approx(t0 + model.dt)
    assert work.viol[V_TORQUE, 2] == model.rover.u_max


def test_without_check_a_tick_judges_nothing(model, flat):
    from rover_kinoplan.physics.tick import control_tick
    s = _settled(model, flat)
    work = _work(model, flat, np.zeros(0))
    u = np.full(model.n_wheels, 1.5 * model.rover.u_max)
    assert control_tick(model.P, flat.arrays, work, s.xs, s.xi, u, False, True) == -1
    assert np.all(work.viol[:, 0] < 0.0) and np.all(work.peak == 0.0)
