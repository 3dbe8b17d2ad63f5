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

import numpy as np
from numba import njit

from rover_kinoplan.config.tracking import (AIRBORNE_RATE_GAIN, ANTI_SPIN_FRACTION,
                                            ANTI_SPIN_WIDTH_FRACTION, FORM_EASE)
from rover_kinoplan.physics.constraints import peaks_dict, violations_from
from rover_kinoplan.physics.layout import N_VIOLATIONS, P_N_AXLES, P_SLIP_LONG_MAX, P_U_MAX
from rover_kinoplan.planning.motion import M_CDT, M_KV, M_KVI, M_KW, M_KWI, M_LEAK, motion_params
# the law itself lives in the planning layer (the planner's robustness check drives with it)
from rover_kinoplan.planning.tracking import (  # noqa: F401 - re-exported
    LW_CDT, LW_CUTOFF, LW_IMAX, LW_KTH, LW_KV, LW_KVI, LW_KW, LW_KWI, LW_KX, LW_KY, LW_LEAK,
    LW_AIR, LW_FORM, LW_SIZE, LW_SPIN, LW_SPIN_GAIN, LW_UMAX, drive, drive_kernel)
from rover_kinoplan.replay.start import settled_start


@njit(cache=True, nogil=True)
def track_kernel(mp, gains, P, ter, xs, xi, ref, log, viol, peak):
    """:func:`drive_kernel` with the law of a configuration, no delay and no noise.

    :param mp: motion parameters (:func:`rover_kinoplan.planning.motion.motion_params`)
    :param gains: (k_x [1/s], k_y [1/m²], k_θ [1/s])
    :return: number of ticks simulated
    """
    law = np.zeros(LW_SIZE)
    law[LW_KX], law[LW_KY], law[LW_KTH] = gains[0], gains[1], gains[2]
    law[LW_KV], law[LW_KVI], law[LW_KW], law[LW_KWI] = mp[M_KV], mp[M_KVI], mp[M_KW], mp[M_KWI]
    law[LW_LEAK] = mp[M_LEAK]
    law[LW_IMAX] = 0.5 * P[P_U_MAX]
    law[LW_CUTOFF] = 0.5 * P[P_SLIP_LONG_MAX]
    law[LW_SPIN] = ANTI_SPIN_FRACTION * P[P_SLIP_LONG_MAX]
    law[LW_SPIN_GAIN] = ANTI_SPIN_WIDTH_FRACTION * P[P_SLIP_LONG_MAX]
    law[LW_AIR] = AIRBORNE_RATE_GAIN
    law[LW_FORM] = FORM_EASE
    law[LW_UMAX] = P[P_U_MAX]
    law[LW_CDT] = mp[M_CDT]
    nw = 2 * int(P[P_N_AXLES])
    return drive_kernel(law, P, ter, xs, xi, ref, np.zeros((0, nw)), 0, log, viol, peak)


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
