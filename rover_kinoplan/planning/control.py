"""Controller math of the local planner (paper §4.2.2–§4.2.3), compiled.

* :func:`accel_bounds` — the admissible translation / yaw accelerations of inequalities
  (4)–(8) at the current contact state: bounded torques (4), (8), no longitudinal sliding (5),
  no lateral sliding (6) and bounded curvature (7).  The rover is treated as one body of mass
  m on the plane of its axles (the paper's E_c); friction capacity and drive capacity are
  summed per side over the wheels in contact.
* :func:`wheel_torques` — inverse dynamics per wheel: the nominal accelerations (v̇, ω̇) give
  wheel spin accelerations θ̈_r,l = (v̇ ± ω̇ d/2)/R (from v = (θ̇_r + θ̇_l)R/2 and
  ω = (θ̇_r − θ̇_l)R/d), then u_j = −T_j,y + I_y θ̈_j, saturated to ±u_max and 0 on wheels
  without contact.  T_y is the terrain torque of the previous physics step, so pure inverse
  dynamics lags one step and integrates small errors; a wheel-rate feedback term
  k (θ̇_ref − θ̇) (θ̇_ref from the integrated reference (v, ω)) keeps the wheels on the nominal
  profile.  With k = 0, β = 1 and no body feedback the paper's law is recovered exactly.
* :func:`smooth_torques` — optional first-order low-pass (``planner.torque_smoothing_time``,
  0 = off, the default) of every wheel torque or (``planner.torque_smoothing_mode: yaw``)
  of each axle's left/right difference only, and slew limit of the commanded torques.
* :func:`rate_references`, :func:`rate_tracking_torques` — the opt-in ``"rate"`` feedback
  form (``planner.feedback_form``, experimental): the body loops shift a per-wheel spin-rate
  reference instead of adding torques, so that with β = 1 they act through a bounded
  wheel-rate error rather than as an open-loop wheel acceleration.

Deviation from the paper, measured (issue 13 item 2; BENCHMARKS.md "Wheel-torque
smoothness"): the planner ships β = 0.5 (``planner.terrain_torque_gain``) with the body PI
loops (:func:`body_feedback`) and k = 2 N·m·s/rad.  Why not β = 1: the −T_y term cancels the
contact's own restoring torque on the wheel, so with β = 1 any torque added on top (the PI
loops, the wheel-rate term) spins the light wheel (I_y = 0.06 kg·m²) up until the slip bound
fails — with β = 1 and the shipped gains fig5_slippery and fig7_obstacles end NO_VALID_PATH,
most failed motions on slip_long.  The paper's law alone (β = 1, no feedback) plans fig5,
fig7 and sand_crossing with smooth torques (TV 1.4–1.9 N·m/s, no antiphase) but not
fig6_large_slippery nor narrow_passage (NO_VALID_PATH): without the yaw loop the
skid-steered turns on the tight slip bounds and the backup manoeuvre are not reached.  β = 0.5
leaves half of the restoring torque, which the PI loops need; the price is left/right
antiphase chatter of the planned torques (high-passed correlation −0.8, TV 7–11 N·m/s,
nearly all of it faster than 1 s).  The torque filter (τ = 0.2 s) or halved yaw gains did
not remove the antiphase without breaking fig5 or narrow_passage.  The yaw-only filter
(τ 0.06–0.12 s) does remove it from every built-in plan it finds (3.4–7.4 N·m/s, 0–22
back-and-forth swings per minute against 17–70), but each τ changes the plans, and with
them their closed-loop success and fig6's length, in no consistent direction; so it stays
opt-in.

The ``"rate"`` form does not fix this either (measured, BENCHMARKS.md): any wheel-rate
term k (θ̇_ref − θ̇) at β = 1 — even with all body gains 0, so that θ̇_ref is only the
wheel's own rate advanced along the nominal accelerations — makes the search fail more
motions on slip.  Our reading (not isolated further): it takes away what makes the paper's
law work on these terrains: its terrain torque is compensated one filter lag late,
so a wheel whose slip grows still feels the growing restoring torque for a moment and gives
way, and the part of a nominal acceleration that the ground cannot deliver goes into wheel
drift instead of slip.  Held to the nominal profile, the wheel slips instead: on the 3 m flat
straight of the test suite k = 0.5 N·m·s/rad alone raises the search from 53,780 to 720,720
physics steps, with slip_long the most common failed constraint.

Wheel order is FL, FR, ML, MR, RL, RR: even indices are left wheels.  Sign conventions: the
wheel spin rate is positive when rolling forward; I_y θ̈ = u + T_y.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True, inline='always')
def wheel_torques(ref, wheel, gains, feedback, contact, t_y, rate, out, front_sign=1.0):
    """Saturated inverse-dynamics wheel torques for nominal accelerations.

    :param ref: (ṽ nominal translation acceleration [m/s²], ω̃ nominal yaw acceleration
        [rad/s²], reference translation speed (integrated nominal profile) [m/s], reference
        yaw rate [rad/s])
    :param wheel: (wheel radius R [m], distance d between left and right wheel centres [m],
        wheel spin inertia I_y [kg·m²], torque bound [N·m])
    :param gains: (wheel-rate feedback gain [N·m·s/rad] (0 = pure inverse dynamics), weight
        β of the terrain-torque compensation −T_y (1 = the paper's law))
    :param feedback: (body-speed tracking torque added to every wheel [N·m], body yaw-rate
        tracking torque, + on right wheels, − on left [N·m]) (:func:`body_feedback`)
    :param front_sign: sign applied to ``u_diff`` on the front axle (wheels 0, 1); −1 when
        reversing.  Why: the front axle yaws passively, so a left/right torque difference on
        it steers it like a front wheel; driving forward that steering turns the body the same
        way as skid-steering, driving backward the body turns the other way (curvature =
        ω / v changes sign with v).  Without the flip the yaw-rate loop fights itself while
        reversing and the heading drifts (measured: 0.1–0.2 rad over 1.2 m straight back).
    :param contact: per wheel, > 0.5 when in contact, array (n_w,)
    :param t_y: terrain torque on each wheel about its axle [N·m], array (n_w,)
    :param rate: wheel spin rates [rad/s], array (n_w,)
    :param out: torques written here [N·m], array (n_w,)
    :return: number of wheels whose torque was saturated
    """
    vdot, wdot, v_ref, w_ref = ref
    radius, track, inertia, u_max = wheel
    k_rate, beta = gains
    u_common, u_diff = feedback
    half = 0.5 * track
    acc_r = (vdot + wdot * half) / radius
    acc_l = (vdot - wdot * half) / radius
    ref_r = (v_ref + w_ref * half) / radius
    ref_l = (v_ref - w_ref * half) / radius
    saturated = 0
    for w in range(out.shape[0]):
        if contact[w] < 0.5:
            out[w] = 0.0          # no contact: a torque would only spin the wheel up
            continue
        left = (w % 2) == 0
        acc = acc_l if left else acc_r
        ref = ref_l if left else ref_r
        u = -beta * t_y[w] + inertia * acc + k_rate * (ref - rate[w]) + u_common
        ud = front_sign * u_diff if w < 2 else u_diff
        u += -ud if left else ud
        if abs(u) > u_max:   # the paper's "max(|u|, u_max)" is a typo for min
            u = math.copysign(u_max, u)
            saturated += 1
        out[w] = u
    return saturated


@njit(cache=True, inline='always')
def rate_tracking_torques(acc, wheel, gains, ref_rate, contact, t_y, rate, out):
    """Inverse-dynamics torques that track a per-wheel spin-rate reference (``"rate"`` form).

    u_j = −β T_j,y + I_y θ̈_j + k (θ̇_ref,j − θ̇_j), θ̈_r,l = (ṽ ± ω̃ d/2)/R, saturated to
    ±u_max and 0 on wheels without contact.  θ̇_ref,j is the wheel's own rate at the start of
    the motion integrated along the nominal accelerations, plus the change of the body loop's
    correction (:func:`rate_references`) since then: unlike a reference computed from the
    body speed it keeps the slip the wheel already has, which is the traction the body needs
    (a kinematic reference takes that slip away at the start of every motion).  With k = 0
    and β = 1 this is the paper's law exactly.

    :param acc: (ṽ [m/s²], ω̃ [rad/s²]) nominal accelerations
    :param wheel: (R [m], d [m], I_y [kg·m²], u_max [N·m])
    :param gains: (k [N·m·s/rad], β [-])
    :param ref_rate: spin-rate reference per wheel [rad/s], array (n_w,)
    :param contact: per wheel, > 0.5 in contact, array (n_w,)
    :param t_y: terrain torque per wheel [N·m], array (n_w,)
    :param rate: wheel spin rates [rad/s], array (n_w,)
    :param out: torques written here [N·m], array (n_w,)
    :return: number of wheels whose torque was saturated
    """
    vdot, wdot = acc
    radius, track, inertia, u_max = wheel
    k_rate, beta = gains
    acc_r = (vdot + wdot * 0.5 * track) / radius
    acc_l = (vdot - wdot * 0.5 * track) / radius
    saturated = 0
    for w in range(out.shape[0]):
        if contact[w] < 0.5:
            out[w] = 0.0
            continue
        a = acc_l if (w % 2) == 0 else acc_r
        u = -beta * t_y[w] + inertia * a + k_rate * (ref_rate[w] - rate[w])
        if abs(u) > u_max:
            u = math.copysign(u_max, u)
            saturated += 1
        out[w] = u
    return saturated


def smoothing_gain(dt: float, tau: float) -> float:
    """Per-tick gain α of the first-order torque filter u_f ← u_f + α (u − u_f).

    α = 1 − exp(−dt/τ) is the exact zero-order-hold discretisation of τ u̇_f = u − u_f: after
    a step, the filtered torque reaches 1 − e⁻¹ of it at t = τ (on tick multiples).

    :param dt: control tick [s]
    :param tau: filter time constant [s]; 0 = no filter (α = 1)
    :return: α in (0, 1]
    """
    return 1.0 if tau <= 0.0 else 1.0 - math.exp(-dt / tau)


@njit(cache=True, inline='always')
def smooth_torques(u, u_prev, alpha, du, yaw_only=False):
    """First-order low-pass and slew limit of the commanded torques, in place.

    Why: the inverse dynamics reacts to the terrain torque and the PI loops to the body's
    speed and yaw rate within one control tick; a drive cannot follow such steps, and the
    search would plan torques that chatter.  The filter state is the torque applied in the
    last tick, carried along a branch with the rest of the controller state.

    With ``yaw_only`` (``planner.torque_smoothing_mode: yaw``) only each axle's left/right
    half-difference d = (u_r − u_l)/2 is low-passed and the axle's mean c = (u_l + u_r)/2
    passes unchanged (u_l = c − d_f, u_r = c + d_f); the slew limit then acts per wheel.  Why:
    the chatter of the planned torques is nearly all in d (the yaw loop ringing when the
    lateral contacts break away), while c carries the speed loop that brakes the rover into
    its goal; filtering c as well made fig5 overshoot and back up into the goal (BENCHMARKS.md
    "Wheel-torque smoothness").

    :param u: commanded torques [N·m], array (n_w,), wheels ordered left, right per axle;
        overwritten with the applied ones
    :param u_prev: torques applied in the last tick [N·m], array (n_w,); updated to ``u``
    :param alpha: filter gain per tick (:func:`smoothing_gain`), 1 = no filter
    :param du: largest change per tick [N·m]
    :param yaw_only: filter the left/right difference of each axle only
    """
    if yaw_only and alpha < 1.0:
        for a in range(u.shape[0] // 2):
            left, right = 2 * a, 2 * a + 1
            c = 0.5 * (u[left] + u[right])
            d_prev = 0.5 * (u_prev[right] - u_prev[left])
            d = d_prev + alpha * (0.5 * (u[right] - u[left]) - d_prev)
            u[left] = min(u_prev[left] + du, max(u_prev[left] - du, c - d))
            u[right] = min(u_prev[right] + du, max(u_prev[right] - du, c + d))
            u_prev[left] = u[left]
            u_prev[right] = u[right]
        return
    for w in range(u.shape[0]):
        # α = 1 exactly: no arithmetic, so that the unfiltered plans stay bit-identical
        f = u[w] if alpha >= 1.0 else u_prev[w] + alpha * (u[w] - u_prev[w])
        u[w] = min(u_prev[w] + du, max(u_prev[w] - du, f))
        u_prev[w] = u[w]


@njit(cache=True, inline='always')
def _leaky_integrals(ev, ew, dt, gains, integ, bound_v, bound_w, leak):
    """Advance the leaky error integrals of the speed and yaw-rate PI loops, in place.

    Leaky (time constant ``leak``): a wound-up yaw integral makes the two sides fight each
    other with large opposite torques when nearly at rest. Each integral is clipped so that
    its term k_i ∫e stays within its bound (anti wind-up).

    :param ev: speed error [m/s]
    :param ew: yaw-rate error [rad/s]
    :param dt: control tick [s]
    :param gains: (k_v, k_vi, k_ω, k_ωi); only the integral gains k_vi, k_ωi are used
    :param integ: integrals of the speed [m] and yaw-rate [rad] errors (2,), updated in place
    :param bound_v: bound on k_vi ∫e_v (unit of the loop's output)
    :param bound_w: bound on k_ωi ∫e_ω (unit of the loop's output)
    :param leak: time constant of the integral leak [s] (0 = no leak)
    """
    decay = max(0.0, 1.0 - dt / leak) if leak > 0.0 else 1.0
    integ[0] = integ[0] * decay + ev * dt
    integ[1] = integ[1] * decay + ew * dt
    if gains[1] > 0.0:
        integ[0] = min(bound_v / gains[1], max(-bound_v / gains[1], integ[0]))
    if gains[3] > 0.0:
        integ[1] = min(bound_w / gains[3], max(-bound_w / gains[3], integ[1]))


@njit(cache=True, inline='always')
def body_feedback(v_ref, w_ref, v, omega, dt, gains, integ, i_max, leak):
    """PI tracking of the body speed and yaw rate, as wheel torques.

    Why: the inverse dynamics above only makes the wheels follow the nominal spin
    accelerations; how the body follows depends on slip and on the lateral skid of the
    non-steered axles in a turn, which needs a large, lasting left/right torque difference.
    A PI loop on the body (v, ω) supplies it; the body is heavy, so these loops stay stable
    at the 10 ms control tick where a stiff loop on the light wheels would not.

    :param v_ref: reference speed [m/s]
    :param w_ref: reference yaw rate [rad/s]
    :param v: measured speed [m/s]
    :param omega: measured yaw rate [rad/s]
    :param dt: control tick [s]
    :param gains: (k_v [N·m·s/m], k_vi [N·m/m], k_w [N·m·s/rad], k_wi [N·m/rad])
    :param integ: integrals of the speed [m] and yaw-rate [rad] errors (2,), updated in place
    :param i_max: bound on the integral torques [N·m] (anti wind-up)
    :param leak: time constant of the integral leak [s] (0 = no leak)
    :return: (u_common, u_diff) [N·m]
    """
    ev = v_ref - v
    ew = w_ref - omega
    _leaky_integrals(ev, ew, dt, gains, integ, i_max, i_max, leak)
    return (gains[0] * ev + gains[1] * integ[0], gains[2] * ew + gains[3] * integ[1])


@njit(cache=True, inline='always')
def rate_references(v_ref, w_ref, v, omega, dt, gains, integ, bounds, leak):
    """PI tracking of the body speed and yaw rate, as corrected wheel-rate references.

    The ``"rate"`` feedback form: instead of torques added on top of the inverse dynamics
    (:func:`body_feedback`), the loops shift the reference (v, ω) from which
    :func:`wheel_torques` takes the wheel-rate reference θ̇_ref,r/l = (v_c ± ω_c d/2)/R:

        v_c = v_ref + clip(k_v e_v + k_vi ∫e_v, ±Δv_max)
        ω_c = ω_ref + clip(k_ω e_ω + k_ωi ∫e_ω, ±Δω_max)

    Why: with the paper's full terrain compensation −T_y (β = 1) a torque added on top is an
    open-loop wheel acceleration u/I_y (I_y is small), so the PI torques spin the wheels up.
    A shifted rate reference is tracked by the wheel-rate term k (θ̇_ref − θ̇) instead, a
    stable first-order loop of bandwidth k/I_y, and the bounds cap the slip the body loop can
    ask for (a lasting wheel-rate difference is what a skid-steered turn needs).

    :param v_ref: reference speed [m/s]
    :param w_ref: reference yaw rate [rad/s]
    :param v: measured speed [m/s]
    :param omega: measured yaw rate [rad/s]
    :param dt: control tick [s]
    :param gains: (k_v [-], k_vi [1/s], k_ω [-], k_ωi [1/s])
    :param integ: integrals of the speed [m] and yaw-rate [rad] errors (2,), updated in place
    :param bounds: (Δv_max [m/s], Δω_max [rad/s]), bounds on the corrections and on their
        integral parts (anti wind-up)
    :param leak: time constant of the integral leak [s] (0 = no leak)
    :return: (v_c [m/s], ω_c [rad/s])
    """
    ev = v_ref - v
    ew = w_ref - omega
    _leaky_integrals(ev, ew, dt, gains, integ, bounds[0], bounds[1], leak)
    dv = min(bounds[0], max(-bounds[0], gains[0] * ev + gains[1] * integ[0]))
    dw = min(bounds[1], max(-bounds[1], gains[2] * ew + gains[3] * integ[1]))
    return v_ref + dv, w_ref + dw


@njit(cache=True)
def accel_bounds(rover, roll, pitch, v, rho_min, contact, normal, mu_static, out):
    """Admissible accelerations of inequalities (4)–(8) at the current contact state.

    :param rover: (rover mass m_E [kg], yaw moment of inertia I_z [kg·m²], wheel radius R
        [m], wheel-centre distance d [m] (lever l = d/2), torque bound [N·m], g [m/s²])
    :param roll: body roll φ [rad]
    :param pitch: body pitch ψ [rad] (positive = nose down, REP 103)
    :param v: current translation speed [m/s]
    :param rho_min: minimum turning radius [m]
    :param contact: per wheel contact flag, array (n_w,)
    :param normal: per wheel normal force N [N], array (n_w,)
    :param mu_static: per wheel static friction of the contacted region [-], array (n_w,)
    :param out: array (6,) written with a_x lo, a_x hi [m/s²], ω̇ lo, ω̇ hi [rad/s²],
        a_y lo, a_y hi [m/s²]
    """
    mass, yaw_inertia, radius, track, u_max, gravity = rover
    drive_l = 0.0
    drive_r = 0.0
    fric_l = 0.0
    fric_r = 0.0
    for w in range(contact.shape[0]):
        if contact[w] < 0.5:
            continue
        if (w % 2) == 0:
            drive_l += u_max / radius
            fric_l += mu_static[w] * normal[w]
        else:
            drive_r += u_max / radius
            fric_r += mu_static[w] * normal[w]
    # tractive force per side: bounded by the motors (4) and by static friction (5)
    f_l = min(drive_l, fric_l)
    f_r = min(drive_r, fric_r)
    g_x = mass * gravity * math.sin(pitch)
    g_y = -mass * gravity * math.cos(pitch) * math.sin(roll)
    out[0] = (-(f_l + f_r) + g_x) / mass
    out[1] = ((f_l + f_r) + g_x) / mass
    # yaw: opposite tractive forces on the two sides, lever d/2 (8)
    m_z = (f_l + f_r) * 0.5 * track
    out[2] = -m_z / yaw_inertia
    out[3] = m_z / yaw_inertia
    # lateral: friction (6) and curvature (7)
    lat = fric_l + fric_r
    curv = v * v / rho_min
    out[4] = max((-lat + g_y) / mass, -curv)
    out[5] = min((lat + g_y) / mass, curv)


@njit(cache=True, inline='always')
def yaw_rate_limit(v, rho_min, yaw_rate_max, ay_lo, ay_hi):
    """Largest |ω| compatible with the curvature and lateral-acceleration bounds [rad/s].

    :param v: translation speed [m/s]
    :param rho_min: minimum turning radius [m]
    :param yaw_rate_max: θ̇_max [rad/s]
    :param ay_lo: lower lateral acceleration bound [m/s²]
    :param ay_hi: upper lateral acceleration bound [m/s²]
    :return: bound on |ω| (a_y = v ω)
    """
    av = abs(v)
    lim = min(yaw_rate_max, av / rho_min)
    if av > 1e-6:
        lat = min(abs(ay_lo), abs(ay_hi)) if ay_lo < 0.0 < ay_hi else 0.0
        lim = min(lim, lat / av)
    return max(lim, 0.0)
