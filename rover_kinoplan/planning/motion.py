"""CellExpansion of the local planner (paper Fig. 4), compiled: steps 1–7 per nominal acceleration.

:func:`nominal_accelerations` does steps 1–2: the admissible accelerations (4)–(8) at the
current contact state (:func:`.control.accel_bounds`) and a few nominal (v̇, ω̇) among the
extremes — ranked by how well they drive toward the speed the sub-goal asks for and toward the
turn of the first arc of the CSC path to the sub-goal, turning less when the wheels slip
laterally.  :func:`simulate_motion` does steps 4–7 for one of them: every control tick the
reference (v, ω) is advanced by the nominal acceleration (clamped to the speed, yaw-rate and
curvature bounds), the wheel torques come from inverse dynamics (:func:`.control.wheel_torques`)
and the physics kernels advance the rover, with the constraints of docs/DESIGN.md §5 checked
after every physics step.  No Python runs inside a motion.

The yaw-rate bound of the reference is θ̇_max, the curvature (7) and the lateral friction (6)
of the wheels in contact, evaluated every tick (:func:`.control.accel_bounds` at the reference
speed, :func:`.control.yaw_rate_limit`).  A straight motion coasts over frictionless ground:
wheels on μ_s = 0 get only the torque that keeps their spin on the ground speed
(:func:`coast_frictionless`), so μ = 0 strips are crossed by momentum (paper §4).

End conditions (paper §4.2.1): (1) a constraint is violated (slip velocities
as control-tick means, see :mod:`rover_kinoplan.physics.constraints`); (2) n_fs physics steps;
(3) the rover leaves the local domain (farther than ``domain_margin`` from the canonical path
of the high level); (4) not converging: while driving in the sub-goal's direction the CSC
length to the sub-goal grows by more than half a cell above its best value, or the rover is
farther than ``converge_tolerance`` from the canonical path (the start of every CSC path is the
rover itself, so this bounds how far the CSC path strays), or a second reversal would be
needed (at most one backup manoeuvre); (5) in a new cell with slip not growing: stop where the
CSC type changes or where the sub-state is closest to the new cell's centre.  Reaching V(q_i)
with the desired velocity (at rest for the goal) ends the motion with success.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from typing import NamedTuple

from rover_kinoplan.physics.layout import (P_DT, P_G, P_HALF_TRACK, P_N_AXLES,
                                           P_SLIP_LAT_MAX, P_U_MAX, P_V_MAX, P_WHEEL_I,
                                           P_WHEEL_R, P_YAW_RATE_MAX, VIOLATION_NAMES)
from rover_kinoplan.physics.outputs import (body_attitude, body_planar, wheel_in_contact,
                                            wheel_outputs, wheel_slip)
from rover_kinoplan.physics.timestep import (LIM_SLIP_LAT, LIM_SLIP_LONG, LIM_TY_GAIN, log_row,
                                         make_work, no_violations)
from rover_kinoplan.physics.tick import control_tick
from rover_kinoplan.planning.control import (accel_bounds, body_feedback, rate_references,
                                            rate_tracking_torques, smooth_torques,
                                            smoothing_gain, wheel_torques, yaw_rate_limit)
from rover_kinoplan.planning.csc import FIRST_TURN, csc_first_arc, csc_shortest

END_FAIL, END_NEW_CELL, END_REACHED = 0, 1, 2
#: why a motion ended (4th value returned by :func:`simulate_motion_k`); a violated
#: constraint is reported as WHY_VIOLATION + its code (``physics.layout.VIOLATION_NAMES``)
WHY_NONE, WHY_DOMAIN, WHY_BACKUP, WHY_DIVERGING, WHY_STRAYING, WHY_TICKS = range(6)
WHY_VIOLATION = 16
_WHY_NAMES = ('none', 'domain', 'backup', 'diverging', 'straying', 'ticks')


def why_name(why: int) -> str:
    """Name of the reason a motion ended (the 4th value of :func:`simulate_motion_k`).

    :param why: WHY_* code, or WHY_VIOLATION + a violation code
    :return: e.g. ``'diverging'``, or the violated constraint, e.g. ``'slip_long'``
    """
    if why >= WHY_VIOLATION:
        return VIOLATION_NAMES[why - WHY_VIOLATION]
    return _WHY_NAMES[why]

#: hysteresis of the new-cell end condition [cells]
HYST = 0.15

# slots of the motion parameter vector MP: the planner's parameters (the rover's and the
# physics' own are read from the model's P)
(M_RHO, M_KRATE, M_MASS, M_IZ, M_REST_V, M_REST_W, M_DOMAIN, M_CONV, M_CX, M_CTH, M_CV, M_CW,
 M_ACC, M_WACC, M_VNOM, M_CDT, M_TYTAU, M_BETA, M_KV, M_KVI, M_KW, M_KWI, M_SLEW, M_LEAK,
 M_SLONG_CHK, M_SLAT_CHK, M_USMOOTH, M_FORM, M_RKV, M_RKVI, M_RKW, M_RKWI, M_RDV,
 M_RDW, M_SMODE) = range(35)
M_SIZE = 35
#: values of the M_FORM slot (``planner.feedback_form``)
FORM_TORQUE, FORM_RATE = 0.0, 1.0
#: values of the M_SMODE slot (``planner.torque_smoothing_mode``)
SMOOTH_WHEEL, SMOOTH_YAW = 0.0, 1.0
# slots of the sub-goal vector G
G_X, G_Y, G_TH, G_V, G_W, G_TOLXY, G_TOLTH, G_ISGOAL, G_DIR = range(9)


def motion_params(config) -> np.ndarray:
    """Pack the planner parameters the compiled motion code needs (the rover's and the
    physics' come from the model's ``P``).

    :param config: :class:`~rover_kinoplan.config.KinoplanConfig`
    :return: float64 array (M_SIZE,)
    """
    rv, ph, pc = config.rover, config.physics, config.planner
    mp = np.zeros(M_SIZE)
    mp[M_RHO] = rv.rho_min
    mp[M_KRATE] = pc.wheel_rate_gain
    mp[M_MASS] = rv.total_mass
    # yaw inertia of the whole rover as a uniform plate of length L + 2R and width d
    mp[M_IZ] = rv.total_mass * ((rv.length + 2 * rv.wheel_radius) ** 2 + rv.track ** 2) / 12.0
    mp[M_REST_V] = pc.rest_speed
    mp[M_REST_W] = pc.rest_yaw_rate
    mp[M_DOMAIN] = pc.domain_margin
    mp[M_CONV] = pc.converge_tolerance
    mp[M_CX], mp[M_CTH], mp[M_CV], mp[M_CW] = pc.cell_xy, pc.cell_theta, pc.cell_v, pc.cell_omega
    mp[M_ACC] = pc.accel_max
    mp[M_WACC] = pc.yaw_accel_max
    mp[M_VNOM] = min(pc.nominal_speed, rv.v_max)
    mp[M_CDT] = ph.control_dt
    mp[M_TYTAU] = pc.torque_filter_time
    mp[M_BETA] = pc.terrain_torque_gain
    mp[M_KV], mp[M_KVI] = pc.speed_gain, pc.speed_gain_i
    mp[M_KW], mp[M_KWI] = pc.yaw_gain, pc.yaw_gain_i
    mp[M_SLEW] = pc.torque_slew_rate
    mp[M_USMOOTH] = smoothing_gain(ph.control_dt, pc.torque_smoothing_time)
    mp[M_LEAK] = pc.integral_leak_time
    mp[M_FORM] = FORM_RATE if pc.feedback_form == 'rate' else FORM_TORQUE
    mp[M_RKV], mp[M_RKVI] = pc.rate_speed_gain, pc.rate_speed_gain_i
    mp[M_RKW], mp[M_RKWI] = pc.rate_yaw_gain, pc.rate_yaw_gain_i
    mp[M_RDV], mp[M_RDW] = pc.rate_speed_correction_max, pc.rate_yaw_correction_max
    mp[M_SMODE] = SMOOTH_YAW if pc.torque_smoothing_mode == 'yaw' else SMOOTH_WHEEL
    # tick-mean slip bounds of the search, with the planner's constraint margin
    mp[M_SLONG_CHK] = ph.slip_long_max * pc.constraint_margin
    mp[M_SLAT_CHK] = ph.slip_lat_max * pc.constraint_margin
    return mp


@njit(cache=True, inline='always')
def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True, inline='always')
def _polyline_distance(px, py, pts):
    best = math.inf
    n = pts.shape[0]
    if n == 1:
        return math.hypot(px - pts[0, 0], py - pts[0, 1])
    for k in range(n - 1):
        ax, ay = pts[k, 0], pts[k, 1]
        bx, by = pts[k + 1, 0], pts[k + 1, 1]
        dx, dy = bx - ax, by - ay
        den = dx * dx + dy * dy
        s = 0.0 if den <= 0.0 else min(1.0, max(0.0, ((px - ax) * dx + (py - ay) * dy) / den))
        d = math.hypot(px - ax - s * dx, py - ay - s * dy)
        if d < best:
            best = d
    return best


@njit(cache=True, inline='always')
def closeness(x, y, yaw, g, rho):
    """Closeness of a sub-state to the sub-goal: CSC length, type and first-arc length.

    The CSC path is taken to a point one ρ_min beyond q_i along the direction of motion and
    ρ_min is subtracted again.  An exact CSC to q_i jumps to a full loop for a small lateral
    offset close to q_i — offsets that V(q_i) tolerates — which would make every nearly
    reached state look far; the look-ahead target keeps the measure continuous there while
    staying the exact CSC length far from q_i (up to the common straight ρ_min).

    :param x: position x [m]
    :param y: position y [m]
    :param yaw: heading [rad]
    :param g: sub-goal vector (G_* slots)
    :param rho: ρ_min [m]
    :return: (length [m], type, first arc length [m])
    """
    d = g[G_DIR]
    tx = g[G_X] + d * rho * math.cos(g[G_TH])
    ty = g[G_Y] + d * rho * math.sin(g[G_TH])
    length, kind = csc_shortest(x, y, yaw, tx, ty, g[G_TH], rho, d)
    if d < 0:
        arc = csc_first_arc(x, y, yaw + math.pi, tx, ty, g[G_TH] + math.pi, rho, kind)
    else:
        arc = csc_first_arc(x, y, yaw, tx, ty, g[G_TH], rho, kind)
    return length - rho, kind, arc


@njit(cache=True)
def _desired_speed(mp, P, g, length):
    """Speed profile toward the sub-goal: nominal, braking to its desired speed in time."""
    vg = abs(g[G_V])
    vmax = min(mp[M_VNOM], P[P_V_MAX])
    return g[G_DIR] * min(vmax, math.sqrt(vg * vg + 2.0 * 0.5 * mp[M_ACC] * max(length, 0.0)))


@njit(cache=True)
def nominal_accelerations_k(mp, P, xs, g, n):
    """Steps 1–2 of CellExpansion: up to n nominal (v̇, ω̇) pairs, best first, array (n', 2)."""
    nw = 2 * int(P[P_N_AXLES])
    contact = np.zeros(nw)
    normal = np.zeros(nw)
    mu = np.zeros(nw)
    ty = np.zeros(nw)
    rate = np.zeros(nw)
    slat = np.zeros(nw)
    wheel_outputs(P, xs, contact, normal, mu, ty, rate, slat)
    x, y, yaw, v, om = body_planar(P, xs)
    roll, pitch = body_attitude(P, xs)
    b = np.zeros(6)
    rover = (mp[M_MASS], mp[M_IZ], P[P_WHEEL_R], 2.0 * P[P_HALF_TRACK], P[P_U_MAX], P[P_G])
    accel_bounds(rover, roll, pitch, v, mp[M_RHO], contact, normal, mu, b)
    length, kind, arc = closeness(x, y, yaw, g, mp[M_RHO])
    v_des = _desired_speed(mp, P, g, length)
    # yaw rate that turns the first arc's angle within about a second, at most |v|/ρ
    w_des = FIRST_TURN[kind] * min(max(abs(v), abs(v_des)) / mp[M_RHO], arc / mp[M_RHO])
    ns = 0
    sl = 0.0
    for w in range(nw):
        if contact[w] > 0.5:
            sl += slat[w]
            ns += 1
    if ns > 0 and abs(sl / ns) > 0.3 * P[P_SLIP_LAT_MAX]:
        w_des *= 0.5          # sliding sideways: ask for less lateral acceleration
    pa = 0.0
    if v_des - v > 0.5 * mp[M_CV]:
        pa = 1.0
    elif v_des - v < -0.5 * mp[M_CV]:
        pa = -1.0
    pb = 0.0
    if w_des - om > 0.5 * mp[M_CW]:
        pb = 1.0
    elif w_des - om < -0.5 * mp[M_CW]:
        pb = -1.0
    # extremes of (4)-(8), capped by the planner's nominal acceleration magnitudes
    a_hi = min(b[1], mp[M_ACC])
    a_lo = max(b[0], -mp[M_ACC])
    w_hi = min(b[3], mp[M_WACC])
    w_lo = max(b[2], -mp[M_WACC])
    cand = np.zeros((9, 3))
    k = 0
    for ia in range(3):
        sa = 1.0 - ia
        for ib in range(3):
            sb = 1.0 - ib
            av = a_hi if sa > 0 else (a_lo if sa < 0 else 0.0)
            wv = w_hi if sb > 0 else (w_lo if sb < 0 else 0.0)
            if sa > 0 and av <= 0.0 or sa < 0 and av >= 0.0:
                continue
            if sb > 0 and wv <= 0.0 or sb < 0 and wv >= 0.0:
                continue
            cand[k, 0] = av
            cand[k, 1] = wv
            cand[k, 2] = abs(sa - pa) + abs(sb - pb) + 0.01 * k
            k += 1
    order = np.argsort(cand[:k, 2])
    m = min(n, k)
    out = np.zeros((m, 2))
    for i in range(m):
        out[i, 0] = cand[order[i], 0]
        out[i, 1] = cand[order[i], 1]
    return out


@njit(cache=True, inline='always')
def coast_frictionless(contact, mu, s_long, gain, u_max, u, u_prev):
    """Torque of every wheel that stands on frictionless ground (μ_s = 0): only what keeps
    its rim speed on the ground speed, in place.

    Why: such a wheel transmits no force, so the drive torque of the inverse dynamics and of
    the PI loops only changes its spin, and the longitudinal slip it makes (1 N·m for one
    10 ms tick spins a 0.06 kg·m² wheel of R = 0.2 m up by 0.03 m/s) grows until the slip
    bound fails — the search then never crosses a μ = 0 strip.  With no terrain torque the
    wheel is a pure inertia, I_y θ̈ = u, so u = I_y s / (R τ) removes the slip velocity s with
    time constant τ while the wheels that still grip drive the body (paper §4: the rover
    crosses μ = 0 by straight-line motion, coasting).  The torque bypasses the slew limit:
    it is small (30 N·m per m/s of slip at τ = 2 ticks) and on this wheel it moves nothing
    but the wheel itself.

    :param contact: per wheel, > 0.5 when in contact, array (n_w,)
    :param mu: static friction under each wheel [-], array (n_w,)
    :param s_long: longitudinal slip velocity of each wheel's patch, ground speed minus rim
        speed (> 0: the wheel turns too slowly) [m/s], array (n_w,)
    :param gain: I_y / (R τ) [N·m·s/m]
    :param u_max: torque bound [N·m]
    :param u: torques to apply [N·m], array (n_w,), modified
    :param u_prev: the filter/slew state (last applied torques) [N·m], array (n_w,), modified
    """
    for w in range(u.shape[0]):
        if contact[w] > 0.5 and mu[w] <= 0.0:
            u[w] = min(u_max, max(-u_max, gain * s_long[w]))
            u_prev[w] = u[w]


@njit(cache=True, inline='always')
def _key(mp, x, y, yaw, v, om, key):
    # cells centred on integer multiples of their edge, so that rest (v = ω = 0) and
    # straight headings sit in cell centres rather than on cell borders
    key[0] = round(x / mp[M_CX])
    key[1] = round(y / mp[M_CX])
    key[2] = round(_wrap(yaw) / mp[M_CTH])
    key[3] = round(v / mp[M_CV])
    key[4] = round(om / mp[M_CW])


@njit(cache=True, inline='always')
def _same(a, b):
    for i in range(a.shape[0]):
        if a[i] != b[i]:
            return False
    return True


@njit(cache=True, inline='always')
def _centre_distance(mp, x, y, yaw, v, om, key):
    dx = x / mp[M_CX] - key[0]
    dy = y / mp[M_CX] - key[1]
    dth = _wrap(yaw - key[2] * mp[M_CTH]) / mp[M_CTH]
    dv = v / mp[M_CV] - key[3]
    dw = om / mp[M_CW] - key[4]
    return math.sqrt(dx * dx + dy * dy + dth * dth + dv * dv + dw * dw)


@njit(cache=True)
def cell_key_k(mp, P, xs):
    """The 5D cell index (5,) int64 of a state."""
    key = np.zeros(5, dtype=np.int64)
    x, y, yaw, v, om = body_planar(P, xs)
    _key(mp, x, y, yaw, v, om, key)
    return key


class Motion(NamedTuple):
    """What one simulated motion of CellExpansion is asked to do (steps 4–7).

    :param vdot: nominal acceleration [m/s²]
    :param wdot: nominal yaw acceleration [rad/s²]
    :param goal: the sub-goal vector (G_* slots)
    :param canon: (k, 2) the canonical path of the high level to the sub-goal [m]
    :param aligned: the branch already drives in the sub-goal's direction
    :param max_ticks: control ticks at most (n_fs / steps per tick)
    """

    vdot: float
    wdot: float
    goal: np.ndarray
    canon: np.ndarray
    aligned: bool
    max_ticks: int


@njit(cache=True, nogil=True)
def simulate_motion_k(mp, P, ter, xs, xi, ctrl, motion, rows):
    """Steps 4–7 of CellExpansion for one nominal acceleration, in place on (xs, xi).

    :param mp: motion parameters (:func:`motion_params`); ``P`` the search model's parameters
    :param ter: the packed terrain
    :param ctrl: controller state carried along a branch like the rover state and updated
        in place: low-passed terrain torque per wheel [N·m] (n_w,), then the integrals of the
        speed and yaw-rate errors (2,), then the last torques (n_w,) for the slew limit
    :param motion: the :class:`Motion`
    :param rows: (max_ticks, 15) written: ``rows[k]`` holds the state at the start of tick k
        and the torques applied during it
    :return: (end code END_*, ticks simulated, aligned flag after the motion, reason WHY_*)
    """
    vdot, wdot, g, canon = motion.vdot, motion.wdot, motion.goal, motion.canon
    aligned, max_ticks = motion.aligned, motion.max_ticks
    nw = 2 * int(P[P_N_AXLES])
    u = np.zeros(nw)
    contact = np.zeros(nw)
    normal = np.zeros(nw)
    mu = np.zeros(nw)
    ty = np.zeros(nw)
    rate = np.zeros(nw)
    slat = np.zeros(nw)
    cdt = mp[M_CDT]
    d = g[G_DIR]
    x0, y0, yaw0, v_ref, w_ref = body_planar(P, xs)
    key0 = np.zeros(5, dtype=np.int64)
    key = np.zeros(5, dtype=np.int64)
    knew = np.zeros(5, dtype=np.int64)
    _key(mp, x0, y0, yaw0, v_ref, w_ref, key0)
    l0, kind0, _ = closeness(x0, y0, yaw0, g, mp[M_RHO])
    l_best = l0
    in_new = False
    best_c = math.inf
    slip_prev = math.inf
    # the reference stays a margin below V_max: tracking overshoots by a few cm/s
    vlim = min(0.9 * P[P_V_MAX], 1.1 * mp[M_VNOM])
    # low-passed terrain torque for the inverse dynamics (see control.py: the raw T_y of a
    # stiff contact oscillates faster than the control tick, feeding it back is unstable)
    # (filtered per physics step inside the control tick, into ctrl[:nw])
    ty_lowpass = ctrl[:nw]
    integ = ctrl[nw:nw + 2]
    u_prev = ctrl[nw + 2:2 * nw + 2]
    work = make_work(P, no_violations(), np.zeros(4), ty_lowpass)
    work.limits[LIM_TY_GAIN] = min(1.0, P[P_DT] / mp[M_TYTAU])
    # the search's tick-mean slip bounds carry the planner's constraint margin
    work.limits[LIM_SLIP_LONG] = mp[M_SLONG_CHK]
    work.limits[LIM_SLIP_LAT] = mp[M_SLAT_CHK]
    du = mp[M_SLEW] * cdt
    gains = np.array([mp[M_KV], mp[M_KVI], mp[M_KW], mp[M_KWI]])
    rate_form = mp[M_FORM] == FORM_RATE
    rgains = np.array([mp[M_RKV], mp[M_RKVI], mp[M_RKW], mp[M_RKWI]])
    rbounds = (mp[M_RDV], mp[M_RDW])
    base = np.zeros(nw)
    ref_rate = np.zeros(nw)
    dv0, dw0 = 0.0, 0.0
    wheel = (P[P_WHEEL_R], 2.0 * P[P_HALF_TRACK], P[P_WHEEL_I], P[P_U_MAX])
    rover = (mp[M_MASS], mp[M_IZ], P[P_WHEEL_R], 2.0 * P[P_HALF_TRACK], P[P_U_MAX], P[P_G])
    bounds = np.zeros(6)
    slong = np.zeros(nw)
    # frictionless wheels: slip removed with τ = 2 control ticks (see coast_frictionless)
    coast_gain = P[P_WHEEL_I] / (P[P_WHEEL_R] * 2.0 * cdt)
    for tick in range(max_ticks):
        # reference profile: the nominal acceleration, clamped to the velocity bounds
        v_new = min(vlim, max(-vlim, v_ref + vdot * cdt))
        a_eff = (v_new - v_ref) / cdt
        v_ref = v_new
        # the yaw-rate bound: θ̇_max, the curvature (7) and the lateral friction (6) of the
        # wheels in contact now, at the reference speed (a_y = v ω)
        wheel_outputs(P, xs, contact, normal, mu, ty, rate, slat)
        roll, pitch = body_attitude(P, xs)
        accel_bounds(rover, roll, pitch, v_ref, mp[M_RHO], contact, normal, mu, bounds)
        wl = yaw_rate_limit(v_ref, mp[M_RHO], P[P_YAW_RATE_MAX], bounds[4], bounds[5])
        w_new = min(wl, max(-wl, w_ref + wdot * cdt))
        wd_eff = (w_new - w_ref) / cdt
        w_ref = w_new
        _, _, _, v_now, om_now = body_planar(P, xs)
        if rate_form:
            # the wheels' own rates advanced along the nominal accelerations, shifted by the
            # change of the body loop's correction, tracked by the rate term (control.py)
            v_c, w_c = rate_references(v_ref, w_ref, v_now, om_now, cdt, rgains, integ,
                                       rbounds, mp[M_LEAK])
            if tick == 0:
                # the wheels' rates at the start already hold the slip they drive with and
                # the correction of the motion before: start the reference there
                base[:] = rate
                dv0, dw0 = v_c - v_ref, w_c - w_ref
            half = 0.5 * wheel[1]
            for w in range(nw):
                sgn = -1.0 if (w % 2) == 0 else 1.0
                base[w] += (a_eff + sgn * wd_eff * half) / wheel[0] * cdt
                # (flipping the front axle's yaw share when reversing, as front_sign does
                # for the torque form, was measured worse on fig5 and narrow_passage)
                ref_rate[w] = base[w] + (v_c - v_ref - dv0
                                         + sgn * (w_c - w_ref - dw0) * half) / wheel[0]
            rate_tracking_torques((a_eff, wd_eff), wheel, (mp[M_KRATE], mp[M_BETA]), ref_rate,
                                  contact, ty_lowpass, rate, u)
        else:
            uc, ud = body_feedback(v_ref, w_ref, v_now, om_now, cdt, gains,
                                   integ, 0.5 * P[P_U_MAX], mp[M_LEAK])
            wheel_torques((a_eff, wd_eff, v_ref, w_ref), wheel, (mp[M_KRATE], mp[M_BETA]),
                          (uc, ud), contact, ty_lowpass, rate, u, -1.0 if v_ref < 0.0 else 1.0)
        # first-order filter and slew-rate limit: abrupt torque steps trigger stick/slide
        # switching of single wheels (which makes the open-loop torques sensitive to the
        # physics step) and are more than a real drive can follow
        smooth_torques(u, u_prev, mp[M_USMOOTH], du, mp[M_SMODE] == SMOOTH_YAW)
        # a straight motion coasts over frictionless ground (see coast_frictionless); a
        # turning one keeps its torques and fails there on the slip bound as before: it
        # cannot follow its yaw-rate reference without lateral grip, and pruning it early
        # keeps the search out of μ = 0 patches it cannot steer on (fig7_obstacles:
        # 1.85 M sim_steps with every motion coasting, 0.58 M with straight ones only)
        if wdot == 0.0 and abs(w_ref) <= mp[M_REST_W]:
            for w in range(nw):
                slong[w] = wheel_slip(P, xs, w)[0]
            coast_frictionless(contact, mu, slong, coast_gain, P[P_U_MAX], u, u_prev)
        log_row(P, xs, u, rows[tick])
        # (1) a constraint violated: any step of the tick, or the tick-mean slip
        violated = control_tick(P, ter, work, xs, xi, u, True, True)
        if violated >= 0:
            return END_FAIL, tick + 1, aligned, WHY_VIOLATION + violated
        x, y, yaw, v, om = body_planar(P, xs)
        # V(q_i) reached with the desired velocity?
        if (math.hypot(x - g[G_X], y - g[G_Y]) <= g[G_TOLXY]
                and abs(_wrap(yaw - g[G_TH])) <= g[G_TOLTH]):
            if g[G_ISGOAL] > 0.5:
                if abs(v) <= mp[M_REST_V] and abs(om) <= mp[M_REST_W]:
                    return END_REACHED, tick + 1, aligned, WHY_NONE
            elif abs(v - g[G_V]) <= mp[M_CV] and abs(om - g[G_W]) <= mp[M_CW]:
                return END_REACHED, tick + 1, aligned, WHY_NONE
        # (3) local domain
        dist = _polyline_distance(x, y, canon)
        if dist > mp[M_DOMAIN]:
            return END_FAIL, tick + 1, aligned, WHY_DOMAIN
        # at most one backup manoeuvre
        if v * d > mp[M_REST_V]:
            aligned = True
        elif aligned and v * d < -mp[M_REST_V]:
            return END_FAIL, tick + 1, aligned, WHY_BACKUP
        # (4) converging
        length, kind, _ = closeness(x, y, yaw, g, mp[M_RHO])
        if aligned:
            if length > l_best + 0.5 * mp[M_CX]:
                return END_FAIL, tick + 1, aligned, WHY_DIVERGING
            if dist > mp[M_CONV]:
                return END_FAIL, tick + 1, aligned, WHY_STRAYING
            l_best = min(l_best, length)
        # (5) new cell
        slip = 0.0
        for w in range(nw):
            if wheel_in_contact(P, xs, w):
                s_long, s_lat = wheel_slip(P, xs, w)
                slip = max(slip, abs(s_lat), abs(s_long))
        _key(mp, x, y, yaw, v, om, key)
        same0 = True
        for i in range(5):
            if key[i] != key0[i]:
                same0 = False
        if same0:
            in_new = False          # dithered back across the border: not a new cell
        elif not in_new or not _same(key, knew):
            in_new = True
            for i in range(5):
                knew[i] = key[i]
            best_c = _centre_distance(mp, x, y, yaw, v, om, knew)
        else:
            cdist = _centre_distance(mp, x, y, yaw, v, om, knew)
            # stop where the CSC type changes or once clearly past the point closest to the
            # new cell's centre (a hysteresis of HYST cells: physics noise on v and ω would
            # otherwise stop motions right at a cell border), with slip not growing
            if (kind != kind0 or cdist > best_c + HYST) and slip <= slip_prev + 1e-9:
                return END_NEW_CELL, tick + 1, aligned, WHY_NONE
            best_c = min(best_c, cdist)
        slip_prev = slip
    if in_new:
        return END_NEW_CELL, max_ticks, aligned, WHY_NONE
    return END_FAIL, max_ticks, aligned, WHY_TICKS


def closeness_of(mp: np.ndarray, state, g: np.ndarray) -> float:
    """CSC closeness [m] of a RoverState to a sub-goal (see :func:`closeness`)."""
    x, y, _, yaw, _, _ = state.pose()
    return float(closeness(x, y, yaw, g, mp[M_RHO])[0])


def cell_key(mp: np.ndarray, model, state) -> tuple:
    """The 5D cell of a RoverState as a hashable tuple of ints."""
    return tuple(int(k) for k in cell_key_k(mp, model.P, state.xs))


def nominal_accelerations(mp: np.ndarray, model, state, g: np.ndarray, n: int) -> np.ndarray:
    """Python face of :func:`nominal_accelerations_k` for a RoverState."""
    return nominal_accelerations_k(mp, model.P, state.xs, g, n)


def initial_filter(model, state) -> np.ndarray:
    """Start controller state (2 n_w + 2,): current T_y per wheel, integrals 0, torques 0."""
    nw = model.n_wheels
    out = np.zeros(2 * nw + 2)
    out[:nw] = state.terrain_torque
    return out


def simulate_motion(mp, model, packed, state, ctrl, vdot, wdot, g, canon, aligned, max_ticks,
                    rows):
    """Python face of :func:`simulate_motion_k`; advances ``state`` and ``ctrl`` in place."""
    motion = Motion(float(vdot), float(wdot), g, canon, bool(aligned), int(max_ticks))
    return simulate_motion_k(mp, model.P, packed.arrays, state.xs, state.xi, ctrl, motion, rows)
