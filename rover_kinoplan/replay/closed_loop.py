"""Closed-loop replay: drive a planned trajectory Γ with feed-forward plus feedback (compiled).

``replay`` re-simulates Γ's torques open-loop. That is the strict check of the plan, and it
holds at the planning step δt. Open-loop torque replays of these terrains are very sensitive,
though (``rover-kinoplan bench replay``): a 1 µm change of the start grows to 1 cm within
seconds. So a replay at another step, or a real rover, drifts off the plan. This module checks
whether Γ can be *driven*. Every control tick it applies Γ's planned torques (feed-forward)
plus the body-tracking torques of the local planner's own PI law
(:func:`.control.body_feedback`, common and left/right parts as in
:func:`.control.wheel_torques`). The PI law acts on the speed and yaw-rate errors against a
reference corrected by the pose error, in the rover frame (a Kanayama-type tracking law):

    v_c = v_r cos e_θ + k_x e_x,    ω_c = ω_r + k_y v_r e_y + k_θ sin e_θ

(v_r, ω_r, pose) are Γ's row at the start of the tick and e_x, e_y, e_θ the along-track,
cross-track and heading errors; the gains are ``planner.track_gain_*``. On the rover exactly
on Γ all errors are zero, the feedback is zero and the run *is* the open-loop replay; off Γ
the feedback steers it back. The constraints are evaluated as in ``replay``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numba import njit

from rover_kinoplan.physics.constraints import peaks_dict, violations_from
from rover_kinoplan.physics.layout import N_VIOLATIONS, P_N_AXLES, P_SLIP_LONG_MAX, P_U_MAX
from rover_kinoplan.physics.outputs import body_planar, wheel_kinetic_grip, wheel_slip
from rover_kinoplan.physics.timestep import log_row, make_work
from rover_kinoplan.physics.tick import control_tick
from rover_kinoplan.planning.control import body_feedback
from rover_kinoplan.planning.motion import (M_CDT, M_KV, M_KVI, M_KW, M_KWI, M_LEAK, _wrap,
                                            motion_params)
from rover_kinoplan.replay.start import settled_start


#: tick-mean slip, as a fraction of the bound, above which a wheel's torque is eased [-]
ANTI_SPIN_FRACTION = 0.9
#: torque eased per m/s of tick-mean longitudinal slip [N·m·s/m]
ANTI_SPIN_GAIN = 100.0


@njit(cache=True, nogil=True)
def track_kernel(mp, gains, P, ter, xs, xi, ref, log, viol, peak):
    """Track the rows ``ref`` for ``ref.shape[0] − 1`` control ticks, in place.

    :param mp: motion parameters (:func:`rover_kinoplan.planning.motion.motion_params`)
    :param gains: (k_x [1/s], k_y [1/m²], k_θ [1/s])
    :param P: model parameters; ``ter`` the packed terrain; ``xs``/``xi`` the state
    :param ref: trajectory rows (n, 15) of Γ: row k is the state at the start of tick k and
        the torques planned for it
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
    cdt = mp[M_CDT]
    umax = P[P_U_MAX]
    fb = np.array([mp[M_KV], mp[M_KVI], mp[M_KW], mp[M_KWI]])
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
        v_c = vr * math.cos(eth) + gains[0] * ex
        w_c = ref[tick, 8] + gains[1] * vr * ey + gains[2] * math.sin(eth)
        uc, ud = body_feedback(v_c, w_c, v, om, cdt, fb, integ,
                               0.5 * umax, mp[M_LEAK])
        # the front axle yaws passively: its left/right difference steers the other way
        # when reversing (see control.wheel_torques)
        front = -1.0 if vr < 0.0 else 1.0
        # traction control: the correction goes to the wheels in proportion to the friction
        # they can bring (μ_k·N), and not to a wheel already slipping past half the bound — a
        # torque on a wheel without grip only spins it up
        cap_sum = 0.0
        for w in range(nw):
            cap[w] = wheel_kinetic_grip(P, xs, w)
            if abs(wheel_slip(P, xs, w)[0]) > 0.5 * P[P_SLIP_LONG_MAX]:
                cap[w] = 0.0
            cap_sum += cap[w]
        for w in range(nw):
            uw = ref[tick, 9 + w]
            if cap_sum > 0.0:
                d = front * ud if w < 2 else ud
                uw += (uc + (-d if w % 2 == 0 else d)) * cap[w] * nw / cap_sum
            # anti-spin: a wheel whose last tick-mean slip passed ANTI_SPIN_FRACTION of the
            # bound gets its torque eased against the slip (slip_long < 0 when a forward torque
            # spins the wheel); Γ itself keeps its tick means below the planner's margin, so
            # on Γ this never acts
            if abs(slong[w]) > ANTI_SPIN_FRACTION * P[P_SLIP_LONG_MAX]:
                uw += ANTI_SPIN_GAIN * slong[w]
            u[w] = min(umax, max(-umax, uw))
        log_row(P, xs, u, log[tick])
        control_tick(P, ter, work, xs, xi, u, True, False)
    log_row(P, xs, u * 0.0, log[k])
    return k


def track(scenario, traj: np.ndarray, *, dt_scale: float = 1.0) -> tuple:
    """Drive ``traj`` closed-loop from the settled start (see the module docstring).

    :param scenario: the scenario the trajectory was planned in
    :param traj: trajectory rows (n, 15) of Γ
    :param dt_scale: physics step multiplier (the control tick is unchanged)
    :return: (final RoverState, tracked rows (n, 15), violations as ``physics`` reports them,
        slip peaks dict)
    """
    cfg = scenario.config
    model, packed, state = settled_start(scenario, dt_scale)
    run_cfg = dataclasses.replace(
        cfg, physics=dataclasses.replace(cfg.physics, dt=cfg.physics.dt * dt_scale))
    pc = cfg.planner
    gains = np.array([pc.track_gain_x, pc.track_gain_y, pc.track_gain_theta])
    ref = np.ascontiguousarray(traj, dtype=np.float64)
    log = np.zeros_like(ref)
    viol = np.zeros((N_VIOLATIONS, 3))
    peak = np.zeros(4)
    track_kernel(motion_params(run_cfg), gains, model.P, packed.arrays, state.xs, state.xi, ref,
                 log, viol, peak)
    return state, log, violations_from(viol), peaks_dict(peak)
