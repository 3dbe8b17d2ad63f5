"""Controller math of the local planner: inverse dynamics, saturation, bounds (4)-(8)."""

import math

import numpy as np
import pytest

from rover_kinoplan.planning.control import (accel_bounds, body_feedback, rate_references,
                                             rate_tracking_torques, smooth_torques,
                                             smoothing_gain, wheel_torques, yaw_rate_limit)

R, D, I, UMAX = 0.2, 0.8, 0.06, 30.0
WHEEL = (R, D, I, UMAX)


def torques(vdot, wdot, t_y, contact=None, k=0.0, beta=1.0, rate=None, v=0.0, w=0.0):
    out = np.zeros(6)
    contact = np.ones(6) if contact is None else np.asarray(contact, float)
    rate = np.zeros(6) if rate is None else np.asarray(rate, float)
    n = wheel_torques((float(vdot), float(wdot), float(v), float(w)), WHEEL,
                      (float(k), float(beta)), (0.0, 0.0), contact, np.asarray(t_y, float), rate,
                      out)
    return out, n


def test_paper_inverse_dynamics_per_side():
    # ṽ = (θ̈_r + θ̈_l)R/2, ω̃ = (θ̈_r − θ̈_l)R/d  →  θ̈_r = (ṽ + ω̃ d/2)/R, θ̈_l = (ṽ − ω̃ d/2)/R
    vdot, wdot = 0.5, 0.25
    ty = np.array([-2.0, -1.0, 0.5, 0.0, 1.0, -3.0])
    u, n = torques(vdot, wdot, ty)
    acc_r, acc_l = (vdot + wdot * D / 2) / R, (vdot - wdot * D / 2) / R
    expect = -ty + I * np.array([acc_l, acc_r] * 3)
    assert n == 0 and np.allclose(u, expect)
    assert (u[1] + ty[1]) / I * R + (u[0] + ty[0]) / I * R == pytest.approx(2 * vdot)


def test_saturation_uses_min_and_lost_contact_gets_zero():
    u, n = torques(0.0, 0.0, [-50.0, 50.0, -10.0, 0.0, 0.0, 0.0], contact=[1, 1, 1, 1, 0, 1])
    assert u[0] == UMAX and u[1] == -UMAX and n == 2      # sgn(u)·min(|u|, u_max)
    assert u[2] == pytest.approx(10.0) and u[4] == 0.0


def test_rate_feedback_and_partial_terrain_compensation():
    u, _ = torques(0.0, 0.0, [-2.0] * 6, k=4.0, beta=0.5, rate=[1.0] * 6, v=0.4)
    # −β T_y + k (v/R − θ̇) = 1 + 4 (2 − 1)
    assert np.allclose(u, 1.0 + 4.0)


def test_body_feedback_pi_with_antiwindup():
    integ = np.zeros(2)
    gains = np.array([20.0, 10.0, 50.0, 100.0])
    uc, ud = body_feedback(0.4, 0.1, 0.3, 0.0, 0.01, gains, integ, 5.0, 0.0)
    assert uc == pytest.approx(20 * 0.1 + 10 * 0.001) and ud == pytest.approx(50 * 0.1 + 0.1)
    for _ in range(10_000):
        body_feedback(0.4, 0.1, 0.3, 0.0, 0.01, gains, integ, 5.0, 0.0)
    assert integ[0] * 10.0 == pytest.approx(5.0) and integ[1] * 100.0 == pytest.approx(5.0)
    # with a leak of 1 s a constant error e settles at e·τ instead of growing without bound
    integ[:] = 0.0
    for _ in range(5_000):
        body_feedback(0.4, 0.1, 0.3, 0.0, 0.01, gains, integ, 50.0, 1.0)
    assert integ[0] == pytest.approx(0.1 * 1.0, rel=0.02)


def test_acceleration_bounds_inequalities_4_to_8():
    m, iz, g = 96.0, 20.0, 9.81
    contact = np.ones(6)
    normal = np.full(6, m * g / 6)
    mu = np.full(6, 0.8)
    out = np.zeros(6)
    rover = (m, iz, R, D, UMAX, g)
    accel_bounds(rover, 0.0, 0.0, 0.4, 2.5, contact, normal, mu, out)
    f = min(6 * UMAX / R, 0.8 * m * g)            # motors (4) vs friction (5)
    assert out[0] == pytest.approx(-f / m) and out[1] == pytest.approx(f / m)
    assert out[3] == pytest.approx(f * D / 2 / iz) and out[2] == -out[3]       # (8)
    assert out[5] == pytest.approx(0.4 ** 2 / 2.5) and out[4] == -out[5]        # (7)
    # frictionless: no traction at all; nose-down pitch: gravity accelerates
    accel_bounds(rover, 0.0, 0.2, 0.4, 2.5, contact, normal, np.zeros(6), out)
    assert out[0] == pytest.approx(out[1]) == pytest.approx(g * math.sin(0.2))
    assert yaw_rate_limit(0.4, 2.5, 0.2, -1.0, 1.0) == pytest.approx(0.16)
    assert yaw_rate_limit(0.0, 2.5, 0.2, -1.0, 1.0) == 0.0


def test_yaw_torque_on_the_passive_front_axle_flips_when_reversing():
    # the front axle yaws passively: its left/right difference steers it, which turns the
    # body the other way when reversing — only that axle's share of u_diff changes sign
    contact, zero = np.ones(6), np.zeros(6)
    fwd, rev = np.zeros(6), np.zeros(6)
    still, gains, fb = (0.0, 0.0, 0.0, 0.0), (0.0, 0.0), (1.0, 2.0)
    wheel_torques(still, WHEEL, gains, fb, contact, zero, zero, fwd)
    wheel_torques(still, WHEEL, gains, fb, contact, zero, zero, rev, -1.0)
    assert np.allclose(fwd, [-1.0, 3.0] * 3)
    assert np.allclose(rev, [3.0, -1.0, -1.0, 3.0, -1.0, 3.0])


def test_paper_law_on_a_constant_terrain_torque_is_exact_after_the_filter_settles():
    # β = 1, no feedback: the paper's u = −T_y + I_y θ̈, here behind the torque filter
    # (τ = 0.2 s, 10 ms ticks, no slew limit); after 20 τ the filter error e^−20 is < 1e-8
    ty = np.array([-4.0, -3.0, -2.5, -2.0, 1.5, 0.5])
    vdot, wdot = 0.3, -0.2
    target, _ = torques(vdot, wdot, ty)
    acc_r, acc_l = (vdot + wdot * D / 2) / R, (vdot - wdot * D / 2) / R
    assert np.allclose(target, -ty + I * np.array([acc_l, acc_r] * 3), rtol=0, atol=1e-12)
    alpha = smoothing_gain(0.01, 0.2)
    prev = np.zeros(6)
    for _ in range(400):
        u, _ = torques(vdot, wdot, ty)
        smooth_torques(u, prev, alpha, 1e9)
    assert np.allclose(u, target, rtol=0, atol=1e-7) and np.array_equal(prev, u)


@pytest.mark.parametrize('tau', [0.05, 0.2, 1.0])
def test_torque_filter_step_response_has_the_configured_time_constant(tau):
    dt = 0.01
    alpha = smoothing_gain(dt, tau)
    prev = np.zeros(6)
    trace = []
    for _ in range(int(round(5 * tau / dt))):
        u = np.full(6, 10.0)                 # a 10 N·m step at t = 0
        smooth_torques(u, prev, alpha, 1e9)
        trace.append(u[0])
    trace = np.array(trace)
    t = dt * np.arange(1, len(trace) + 1)
    # the time at which 1 − e⁻¹ of the step is reached, interpolated between ticks
    k = int(np.argmax(trace >= 10.0 * (1.0 - math.exp(-1.0))))
    t63 = np.interp(10.0 * (1.0 - math.exp(-1.0)), trace[k - 1:k + 1], t[k - 1:k + 1])
    assert t63 == pytest.approx(tau, rel=0.02)
    assert np.all(np.diff(trace) > 0) and trace[-1] < 10.0      # monotone, no overshoot


def test_torque_filter_off_is_the_identity_and_the_slew_limit_still_applies():
    assert smoothing_gain(0.01, 0.0) == 1.0
    prev = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
    u = np.array([0.1, 3.0, 2.0, -3.0, 4.0, 5.3])
    smooth_torques(u, prev, 1.0, 0.5)
    assert np.array_equal(u, [0.1, 1.5, 2.0, 2.5, 4.0, 5.3]) and np.array_equal(prev, u)


def test_rate_form_feedback_shifts_the_wheel_rate_reference_within_its_bounds():
    # v_ref 0.4, measured 0.3 m/s; ω_ref 0.1, measured 0: one 10 ms tick with k_v = 1,
    # k_vi = 2 /s, k_ω = 1, k_ωi = 2 /s gives v_c = 0.4 + 0.1 + 2·0.001 and
    # ω_c = 0.1 + 0.1 + 2·0.001
    integ = np.zeros(2)
    gains = np.array([1.0, 2.0, 1.0, 2.0])
    v_c, w_c = rate_references(0.4, 0.1, 0.3, 0.0, 0.01, gains, integ, (0.1, 0.3), 0.0)
    assert v_c == pytest.approx(0.4 + 0.1) and w_c == pytest.approx(0.1 + 0.1 + 0.002)
    # (v_c is clipped: 0.102 m/s > Δv_max = 0.1 m/s)
    for _ in range(10_000):
        v_c, w_c = rate_references(0.4, 0.1, 0.3, 0.0, 0.01, gains, integ, (0.1, 0.3), 0.0)
    # the integral parts are bounded (anti wind-up) and so are the corrections
    assert integ[0] * 2.0 == pytest.approx(0.1) and integ[1] * 2.0 == pytest.approx(0.3)
    assert v_c == pytest.approx(0.5) and w_c == pytest.approx(0.4)


def test_rate_form_with_the_paper_law_adds_only_the_wheel_rate_loop():
    # β = 1: u = −T_y + I_y θ̈_nom + k (θ̇_ref − θ̇); ṽ = 0.1 m/s², ω̃ = 0.25 rad/s²
    # → θ̈_l = (0.1 − 0.1)/0.2 = 0, θ̈_r = (0.1 + 0.1)/0.2 = 1 rad/s²
    ty = np.array([-2.0, -1.5, -1.0, -1.2, -0.5, -0.8])
    ref = np.array([2.0, 2.2] * 3)
    out = np.zeros(6)
    n = rate_tracking_torques((0.1, 0.25), WHEEL, (2.0, 1.0), ref, np.ones(6), ty, ref, out)
    # a wheel on its reference rate gets exactly the paper's torque
    assert n == 0 and np.allclose(out, -ty + I * np.array([0.0, 1.0] * 3))
    # 0.5 rad/s below the reference: + k·0.5 = 1 N·m; no contact: 0; saturation at u_max
    rate = ref - 0.5
    contact = np.array([1, 1, 1, 1, 0, 1], float)
    ty[5] = -40.0
    n = rate_tracking_torques((0.1, 0.25), WHEEL, (2.0, 1.0), ref, contact, ty, rate, out)
    assert np.allclose(out[:4], -ty[:4] + I * np.array([0.0, 1.0] * 2) + 1.0)
    assert out[4] == 0.0 and out[5] == UMAX and n == 1
    # β = 1, k = 0: the paper's law exactly, whatever the reference
    rate_tracking_torques((0.1, 0.25), WHEEL, (0.0, 1.0), ref + 7.0, np.ones(6), ty[:6] * 0.1,
                          rate, out)
    assert np.allclose(out, -ty * 0.1 + I * np.array([0.0, 1.0] * 3))


def test_yaw_only_filter_passes_the_axle_mean_and_low_passes_the_difference():
    alpha = smoothing_gain(0.01, 0.08)
    prev = np.array([1.0, 3.0, -2.0, 2.0, 0.0, 0.0])      # differences 1, 2, 0
    u = np.array([4.0, 0.0, 1.0, 5.0, -1.0, 1.0])          # means 2, 3, 0; differences −2, 2, 1
    smooth_torques(u, prev, alpha, 1e9, True)
    mean = 0.5 * (u[0::2] + u[1::2])
    diff = 0.5 * (u[1::2] - u[0::2])
    assert np.allclose(mean, [2.0, 3.0, 0.0], rtol=0, atol=1e-12)
    assert np.allclose(diff, np.array([1.0, 2.0, 0.0])
                       + alpha * (np.array([-2.0, 2.0, 1.0]) - [1.0, 2.0, 0.0]),
                       rtol=0, atol=1e-12)
    assert np.array_equal(prev, u)


def test_yaw_only_difference_step_response_has_the_time_constant_and_the_slew_limit_holds():
    dt, tau = 0.01, 0.08
    alpha = smoothing_gain(dt, tau)
    prev = np.zeros(6)
    trace = []
    for _ in range(40):
        u = np.array([-10.0, 10.0] * 3) + 3.0      # a 10 N·m difference step on a 3 N·m mean
        smooth_torques(u, prev, alpha, 1e9, True)
        trace.append(0.5 * (u[1] - u[0]))
        assert 0.5 * (u[0] + u[1]) == pytest.approx(3.0)
    k = int(np.argmax(np.array(trace) >= 10.0 * (1.0 - math.exp(-1.0))))
    t63 = np.interp(10.0 * (1.0 - math.exp(-1.0)), trace[k - 1:k + 1],
                    dt * np.arange(k, k + 2))
    assert t63 == pytest.approx(tau, rel=0.02)
    # the per-wheel slew limit still bounds every wheel's change
    prev = np.zeros(6)
    u = np.array([-10.0, 10.0] * 3)
    smooth_torques(u, prev, 1.0 - 1e-9, 0.5, True)
    assert np.array_equal(u, [-0.5, 0.5] * 3)


def test_yaw_only_without_a_filter_is_the_identity():
    prev = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
    u = np.array([0.1, 3.0, 2.0, -3.0, 4.0, 5.3])
    smooth_torques(u, prev, 1.0, 0.5, True)
    assert np.array_equal(u, [0.1, 1.5, 2.0, 2.5, 4.0, 5.3])
