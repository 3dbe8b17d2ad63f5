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

import numpy as np

from rover_kinoplan.config.tracking import law_vector, tracking_law
# the law itself lives in the planning layer (the planner's robustness check drives with it)
from rover_kinoplan.planning.tracking import (  # noqa: F401 - re-exported
    LW_AIR, LW_CDT, LW_CUTOFF, LW_FORM, LW_IMAX, LW_KTH, LW_KV, LW_KVI, LW_KW, LW_KWI, LW_KX,
    LW_KY, LW_LEAK, LW_SIZE, LW_SPIN, LW_SPIN_GAIN, LW_TRACTION, LW_UMAX, drive,
    drive_kernel)
from rover_kinoplan.replay.start import settled_start


def track(scenario, traj: np.ndarray, *, dt_scale: float = 1.0) -> tuple:
    """Drive ``traj`` closed-loop from the settled start (see the module docstring).

    :param scenario: the scenario the trajectory was planned in
    :param traj: trajectory rows (n, 15) of Γ
    :param dt_scale: physics step multiplier (the control tick is unchanged)
    :return: (final RoverState, tracked rows (n, 15), violations as ``physics`` reports them,
        slip peaks dict)
    """
    model, packed, state = settled_start(scenario, dt_scale)
    # the law the plan ships with (result.json's tracking_law), from the scenario's config;
    # only the physics step is scaled, the control tick stays
    law = law_vector(tracking_law(scenario.config))
    log, found, peaks = drive(model, packed, state, traj, law)
    return state, log, found, peaks
