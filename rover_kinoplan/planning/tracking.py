"""The tracking law that ships with a plan, compiled: feed-forward plus feedback (DESIGN §5).

:func:`drive_kernel` drives a planned trajectory Γ: every control tick it applies Γ's planned
torques (feed-forward) plus the body-tracking torques of the local planner's own PI law
(:func:`.control.body_feedback`) on the Kanayama-corrected speed and yaw-rate references

    v_c = v_r cos e_θ + k_x e_x,    ω_c = ω_r + k_y v_r e_y + k_θ sin e_θ

distributed to the wheels by traction (:func:`feedback_shares`), with anti-spin and
saturation; the parameters are the law vector of :mod:`rover_kinoplan.config.tracking`.
Anti-spin eases a spinning wheel's torque toward zero, an airborne wheel's rate is held at the
ground speed, the yaw-rate correction is shared out within each side so that it never
becomes thrust, and no wheel is given more torque than its share of grip: the excess moves to
the other wheels of its side (:func:`traction_limit`, ``kanayama_pi_v4``). Plans that name an
earlier law are still driven that way: ``kanayama_pi_v3`` had no traction limit,
``kanayama_pi_v2`` shared the yaw-rate correction out over all gripping wheels together,
``kanayama_pi_v1`` added a torque against the slip instead of easing. It lives in the
planning layer because the planner's own robustness check (:mod:`.robustness`) drives its
plans with it; ``replay`` (closed-loop replay, ``verify``) uses the same kernel.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rover_kinoplan.physics.constraints import peaks_dict, violations_from
from rover_kinoplan.physics.layout import (N_VIOLATIONS, P_HALF_TRACK, P_N_AXLES, P_OFF_SPIN,
                                          P_WHEEL_I, P_WHEEL_R)
from rover_kinoplan.physics.outputs import (body_planar, wheel_in_contact, wheel_kinetic_grip,
                                            wheel_slip, wheel_static_grip)
from rover_kinoplan.physics.timestep import log_row, make_work
from rover_kinoplan.physics.tick import control_tick
from rover_kinoplan.planning.control import body_feedback
from rover_kinoplan.planning.motion import _wrap


#: indices of the law's parameter vector (:data:`rover_kinoplan.config.tracking.LAW_PARAMETERS`)
#: (LW_SPIN_GAIN holds the easing width [m/s] of v4 to v2, or v1's gain [N·m·s/m]; LW_FORM
#: says which: :data:`rover_kinoplan.config.tracking.FORM_TRACTION` and the others)
(LW_KX, LW_KY, LW_KTH, LW_KV, LW_KVI, LW_KW, LW_KWI, LW_LEAK, LW_IMAX, LW_CUTOFF, LW_SPIN,
 LW_SPIN_GAIN, LW_UMAX, LW_CDT, LW_AIR, LW_TRACTION, LW_FORM) = range(17)
LW_SIZE = 17


@njit(cache=True, nogil=True)
def feedback_shares(uc, ud, front, cap, split, out):
    """Share the body feedback out to the wheels by traction (traction control), in place.

    The common part u_c (speed loop) goes to the wheels in proportion to the friction they can
    bring, c_w = μ_k·N_w (0 for a wheel slipping past the cut-off: a torque on a wheel without
    grip only spins it up), and keeps its sum n·u_c. The differential part u_d (yaw-rate
    loop) is +u_d on one sign group and −u_d on the other: the right wheels (+) and left
    wheels (−), the front axle's the other way round while reversing (``front`` −1: its
    left/right difference steers it, see :func:`.control.wheel_torques`).

    - ``split`` (``kanayama_pi_v3``): u_d is shared out within each group, (n/2)·u_d per
      group, so it sums to zero and stays a pure yaw torque; with one group all cut off no
      yaw torque can be made and u_d is dropped (given to the other group alone it would be
      thrust).
    - else (``kanayama_pi_v2``): (u_c ± u_d) is shared out over all gripping wheels together,
      so with the wheels of one group cut off the yaw correction became thrust.

    :param uc: common feedback torque per wheel [N·m]
    :param ud: differential feedback torque per wheel [N·m]
    :param front: +1 driving forwards, −1 reversing
    :param cap: (n,) traction weight per wheel [N], wheel order fl, fr, ml, mr, …
    :param split: share u_d out per sign group (v3)
    :param out: (n,) written with the feedback torque per wheel [N·m] where shared
    :return: whether anything was shared out (False: no wheel has grip, ``out`` untouched)
    """
    nw = cap.shape[0]
    c_all = 0.0
    c_pos = 0.0
    c_neg = 0.0
    for w in range(nw):
        c_all += cap[w]
        if _diff_sign(w, front) > 0.0:
            c_pos += cap[w]
        else:
            c_neg += cap[w]
    if c_all <= 0.0:
        return False
    for w in range(nw):
        sd = _diff_sign(w, front)
        if split:
            c_grp = c_pos if sd > 0.0 else c_neg
            yaw = sd * ud * cap[w] * 0.5 * nw / c_grp if c_pos > 0.0 and c_neg > 0.0 else 0.0
            out[w] = uc * cap[w] * nw / c_all + yaw
        else:
            out[w] = (uc + sd * ud) * cap[w] * nw / c_all
    return True


@njit(cache=True, nogil=True)
def _diff_sign(w, front):
    """Sign of the yaw-rate loop's torque on wheel ``w``: right +, left −, the front axle's
    reversed while reversing (``front`` −1)."""
    side = -1.0 if w % 2 == 0 else 1.0
    return front * side if w < 2 else side


@njit(cache=True, nogil=True)
def traction_limit(u, share, skip):
    """Bound each wheel's torque by its share of grip; move the excess along its side, in place.

    Traction control of ``kanayama_pi_v4`` (κ = ``planner.track_traction_limit``): wheel w may
    bring |u_w| ≤ g_w = κ·μ_s·N_w·R (``share``). The torque above g_w is taken off the wheel
    and given to the wheels of the same side (left: even indices) whose torque has the same
    sign (or is 0) and is below their share, in proportion to their headroom g_j − |u_j|, as
    far as the headroom goes; the rest is dropped. A wheel without a share (off the ground, or
    on frictionless ground: g_w = 0) is left out: its torque moves nothing but its own spin.

    Why: a skid-steered turn plans large torques of opposite signs left and right (±10–17 N·m
    at 0.01–0.1 rad/s) and puts them on the wheels whatever their load; a wheel carrying
    55–90 N of the rover's 1000 N is then close to breaking away, and the terrain noise of
    ``verify`` tips it over: its slip bursts to 3–6× the bound (BENCHMARKS.md "Tracking law
    v4"). Moving its torque along its side keeps the side's longitudinal force, and with it
    the turn; where the side has no headroom of that sign, the dropped torque could only have
    spun the wheel.

    :param u: commanded torques [N·m], array (n_w,), wheels ordered left, right per axle
    :param share: g_w [N·m], array (n_w,), 0 for a wheel off the ground
    :param skip: further wheels left out (those whose torque the law's airborne rate matching
        sets), array (n_w,) of bool
    """
    nw = u.shape[0]
    for side in range(2):
        for sg in (-1.0, 1.0):
            excess = 0.0
            head = 0.0
            for w in range(side, nw, 2):
                if not skip[w] and share[w] > 0.0:
                    a = sg * u[w]
                    if a > share[w]:
                        excess += a - share[w]
                    elif a >= 0.0:
                        head += share[w] - a
            if excess <= 0.0:
                continue
            moved = min(excess, head)
            for w in range(side, nw, 2):
                if not skip[w] and share[w] > 0.0:
                    a = sg * u[w]
                    if a > share[w]:
                        u[w] = sg * share[w]
                    elif a >= 0.0 and head > 0.0:
                        # (min: rounding must not lift it past its share)
                        u[w] = sg * min(share[w], a + (share[w] - a) * moved / head)


@njit(cache=True, nogil=True)
def drive_kernel(law, P, ter, xs, xi, ref, noise, delay, log, viol, peak):
    """Track the rows ``ref`` for ``ref.shape[0] − 1`` control ticks with the shipped law, in place.

    The law (docs/DESIGN.md §5 "Executing a plan"): feed-forward ``ref``'s torques plus the
    PI body law on the Kanayama-corrected references, distributed by traction
    (:func:`feedback_shares`; per sign group for ``law[LW_FORM]`` ≥ 2, v4 and v3), anti-spin,
    the traction limit (``law[LW_FORM]`` 3, v4: :func:`traction_limit` with
    κ = ``law[LW_TRACTION]``, on the grip measured with the feedback), saturation. Anti-spin
    (``law[LW_FORM]`` ≥ 1, v4 to v2) scales the torque of a wheel whose last tick-mean slip
    |s̄| exceeds s_a by max(0, 1 − (|s̄| − s_a)/w_a); form 0 (v1) adds K_a·s̄ instead. A
    wheel off the ground gets g_a·I_y·(v_w − R·ω_w)/(R·T) instead of its feed-forward and
    feedback, which brings its rate to the ground speed v_w = v ∓ ω·d/2 before
    it lands (g_a = ``law[LW_AIR]``, 0 in v1: no such term). Actuator imperfections for
    ``rover-kinoplan verify``: the feedback computed at tick k acts at tick k + ``delay``
    (the feed-forward is known in advance and stays aligned with the plan; no feedback before
    tick ``delay``), and the applied torque of wheel w at tick k is the commanded one ×
    ``noise[k, w]`` before saturation. With ``delay`` 0 and no noise this is bit for bit the
    closed-loop replay.

    :param law: parameter vector (LW_SIZE,) (:func:`rover_kinoplan.config.tracking.law_vector`)
    :param P: model parameters; ``ter`` the packed terrain; ``xs``/``xi`` the state
    :param ref: trajectory rows (n, 15) of Γ: row k is the state at the start of tick k and
        the torques planned for it
    :param noise: (n − 1, 2·n_a) multiplicative torque factors, or (0, ·): none
    :param delay: feedback delay [control ticks], ≥ 0
    :param log: (n, 15) written with the driven rows (state at the start of each tick and the
        torques applied during it; the final state with zero torques)
    :param viol: (N_VIOLATIONS, 3) first (t, value, limit) per constraint (t < 0: none)
    :param peak: (4,) slip peaks as in :func:`rover_kinoplan.physics.tick.rollout_kernel`
    :return: number of ticks simulated
    """
    for c in range(viol.shape[0]):
        viol[c, 0] = -1.0
    for c in range(peak.shape[0]):
        peak[c] = 0.0
    work = make_work(P, viol, peak, np.zeros(0))
    # each wheel's tick-mean longitudinal slip of the last tick (0 before the first)
    slong = work.tick_slip_long
    nw = 2 * int(P[P_N_AXLES])
    u = np.zeros(nw)
    cap = np.zeros(nw)
    integ = np.zeros(2)          # integrals of the speed and yaw-rate errors
    cdt = law[LW_CDT]
    umax = law[LW_UMAX]
    fb = np.array([law[LW_KV], law[LW_KVI], law[LW_KW], law[LW_KWI]])
    noisy = noise.shape[0] > 0
    # ring buffers of the feedback parts (value, and whether the term was added at all, so
    # that the undelayed sums are formed exactly as without the buffer)
    nb = delay + 1
    corr = np.zeros((nb, nw))
    has_corr = np.zeros((nb, nw), dtype=np.bool_)
    spin = np.zeros((nb, nw))
    has_spin = np.zeros((nb, nw), dtype=np.bool_)
    ease = law[LW_FORM] > 0.5
    split = law[LW_FORM] > 1.5
    # traction limit (v4): each wheel's share of grip κ·μ_s·N·R, measured with the feedback
    traction = law[LW_FORM] > 2.5 and law[LW_TRACTION] > 0.0
    share = np.zeros((nb, nw))
    u_cmd = np.zeros(nw)
    # airborne wheels: rate matching (the torque replaces feed-forward and feedback)
    air = np.zeros((nb, nw))
    has_air = np.zeros((nb, nw), dtype=np.bool_)
    g_air = law[LW_AIR]
    osp = int(P[P_OFF_SPIN])
    rw = P[P_WHEEL_R]
    k_air = g_air * P[P_WHEEL_I] / (rw * cdt)
    half = P[P_HALF_TRACK]
    k = ref.shape[0] - 1
    for tick in range(k):
        x, y, yaw, v, om = body_planar(P, xs)
        c = math.cos(yaw)
        s = math.sin(yaw)
        dx = ref[tick, 1] - x
        dy = ref[tick, 2] - y
        ex = c * dx + s * dy
        ey = -s * dx + c * dy
        eth = _wrap(ref[tick, 4] - yaw)
        vr = ref[tick, 7]
        v_c = vr * math.cos(eth) + law[LW_KX] * ex
        w_c = ref[tick, 8] + law[LW_KY] * vr * ey + law[LW_KTH] * math.sin(eth)
        uc, ud = body_feedback(v_c, w_c, v, om, cdt, fb, integ, law[LW_IMAX], law[LW_LEAK])
        # the front axle yaws passively: its left/right difference steers the other way
        # when reversing (see control.wheel_torques)
        front = -1.0 if vr < 0.0 else 1.0
        # traction control: the correction goes to the wheels in proportion to the friction
        # they can bring (μ_k·N), and not to a wheel already slipping past the cut-off
        for w in range(nw):
            cap[w] = wheel_kinetic_grip(P, xs, w)
            share[tick % nb, w] = law[LW_TRACTION] * wheel_static_grip(P, xs, w) * rw
            if abs(wheel_slip(P, xs, w)[0]) > law[LW_CUTOFF]:
                cap[w] = 0.0
        slot = tick % nb
        shared = feedback_shares(uc, ud, front, cap, split, corr[slot])
        for w in range(nw):
            has_corr[slot, w] = shared
            # a wheel off the ground has no slip to ease (its tick mean is 0) and would spin
            # freely under its torque, then land spinning: its torque matches its rate to the
            # ground speed instead (a real controller: encoder rate against odometry)
            has_air[slot, w] = g_air > 0.0 and not wheel_in_contact(P, xs, w)
            if has_air[slot, w]:
                v_w = v - om * half if w % 2 == 0 else v + om * half
                air[slot, w] = k_air * (v_w - rw * xs[osp + 2 * w + 1])
            # anti-spin: a wheel whose last tick-mean slip passed the anti-spin slip gets its
            # torque eased; Γ itself keeps its tick means below the planner's margin, so on Γ
            # this never acts. v4 to v2 scale the torque down, to zero at s_a + w_a: it can only
            # take torque away, so it cannot ring. v1 added K_a·s̄ against the slip
            # (slip_long < 0 when a forward torque spins the wheel): on a wheel without grip
            # that is a loop of gain K_a·R·T/I_y per tick (3.3 at K_a = 100), which with a
            # tick of delay swings between ±u_max (BENCHMARKS.md "Tracking law v2")
            has_spin[slot, w] = abs(slong[w]) > law[LW_SPIN]
            if has_spin[slot, w]:
                if ease:
                    spin[slot, w] = max(0.0, 1.0 - (abs(slong[w]) - law[LW_SPIN])
                                        / law[LW_SPIN_GAIN])
                else:
                    spin[slot, w] = law[LW_SPIN_GAIN] * slong[w]
        for w in range(nw):
            uw = ref[tick, 9 + w]
            if tick >= delay:
                late = (tick - delay) % nb
                if has_corr[late, w]:
                    uw += corr[late, w]
                if has_spin[late, w]:
                    if ease:
                        uw *= spin[late, w]
                    else:
                        uw += spin[late, w]
                if has_air[late, w]:
                    uw = air[late, w]
            u_cmd[w] = uw
        if traction and tick >= delay:
            # an airborne wheel's rate matching owns its torque
            late = (tick - delay) % nb
            traction_limit(u_cmd, share[late], has_air[late])
        for w in range(nw):
            uw = u_cmd[w]
            if noisy:
                uw *= noise[tick, w]
            u[w] = min(umax, max(-umax, uw))
        log_row(P, xs, u, log[tick])
        control_tick(P, ter, work, xs, xi, u, True, False)
    log_row(P, xs, u * 0.0, log[k])
    return k


def drive(model, packed, state, traj: np.ndarray, law, *, noise=None, delay: int = 0) -> tuple:
    """Drive ``traj`` closed-loop from ``state`` with a law vector (:func:`drive_kernel`).

    :param model: the ``RoverModel`` (any physics step whose multiple is the control tick)
    :param packed: the ``PackedTerrain``
    :param state: the start state, advanced in place
    :param traj: trajectory rows (n, 15) of Γ
    :param law: the law's parameter vector (:func:`rover_kinoplan.config.tracking.law_vector`)
    :param noise: (n − 1, 2·n_a) multiplicative torque factors, or None
    :param delay: feedback delay [control ticks]
    :return: (driven rows (n, 15), violations as ``physics`` reports them, slip peaks dict)
    """
    ref = np.ascontiguousarray(traj, dtype=np.float64)
    nw = 2 * int(model.P[P_N_AXLES])
    nz = (np.zeros((0, nw)) if noise is None
          else np.ascontiguousarray(noise, dtype=np.float64).reshape(-1, nw))
    if nz.shape[0] not in (0, len(ref) - 1):
        raise ValueError(f'noise: expected {len(ref) - 1} rows, got {nz.shape[0]}')
    log = np.zeros_like(ref)
    viol = np.zeros((N_VIOLATIONS, 3))
    peak = np.zeros(4)
    drive_kernel(np.ascontiguousarray(law, dtype=np.float64), model.P, packed.arrays,
                 state.xs, state.xi, ref, nz, int(delay), log, viol, peak)
    return log, violations_from(viol), peaks_dict(peak)
