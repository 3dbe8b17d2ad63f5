"""Kinematic baseline: the shortest Reeds–Shepp route driven by a torque-limited tracker.

What a kinematic planner would hand a rover: the shortest curvature-bounded path (OMPL's
Reeds–Shepp with ρ_min, through :mod:`.ompl_adapter`), blind to friction, slopes and
obstacles.  It is driven in the same physics by a simple tracking law: pure pursuit on the
path (look-ahead ``LOOKAHEAD`` m, cusps handled segment by segment, speed ramped down
before cusps and the end) gives the reference (v, ω); the wheel torques come from the same
saturated law as the planner's (wheel-rate + body PI feedback, |u| ≤ u_max), so the only
difference to the planned trajectory is the route and the absence of any search.  Every
physics step is checked against the docs/DESIGN.md §5 constraints.
"""

from __future__ import annotations

import math

import numpy as np

from rover_kinoplan import physics
from rover_kinoplan.physics.constraints import violations_from
from rover_kinoplan.physics.timestep import make_work, no_violations
from rover_kinoplan.physics.tick import control_tick
from rover_kinoplan.planning import motion
from rover_kinoplan.planning.control import body_feedback, wheel_torques
from rover_kinoplan.planning.low_level import state_row
from rover_kinoplan.planning.ompl_adapter import reeds_shepp_path
from rover_kinoplan.types import Pose2D, wrap_angle

LOOKAHEAD = 0.8      # pure-pursuit look-ahead distance [m]
SAMPLE = 0.05        # path sampling step [m]


def _segments(path: np.ndarray) -> list[tuple[np.ndarray, int]]:
    """Split a sampled path at its cusps: [(points (k, 3), direction ±1), ...]."""
    d = np.diff(path[:, :2], axis=0)
    heading = np.stack([np.cos(path[:-1, 2]), np.sin(path[:-1, 2])], axis=1)
    sgn = np.where((d * heading).sum(axis=1) >= 0.0, 1, -1)
    out, start = [], 0
    for k in range(1, len(sgn) + 1):
        if k == len(sgn) or sgn[k] != sgn[start]:
            out.append((path[start:k + 1], int(sgn[start])))
            start = k
    return out


def drive_baseline(scenario, *, max_time: float | None = None) -> dict:
    """Drive the shortest Reeds–Shepp route of a scenario in the physics.

    :param scenario: the :class:`~rover_kinoplan.scenario.Scenario`
    :param max_time: simulated time budget [s] (default: 3 × path length / nominal speed)
    :return: ``{'path' (n, 3), 'log' (k, 15) trajectory rows, 'violations' [dict],
        'goal_reached', 'final_pose_error' {xy, theta}, 'length_m'}``
    """
    cfg = scenario.config
    rv, ph, pc = cfg.rover, cfg.physics, cfg.planner
    q0 = (scenario.start.x, scenario.start.y, scenario.start.theta)
    q1 = (scenario.goal.x, scenario.goal.y, scenario.goal.theta)
    path = reeds_shepp_path(q0, q1, rv.rho_min, SAMPLE)
    length = float(np.hypot(*np.diff(path[:, :2], axis=0).T).sum())
    model = physics.build_model(rv, ph)
    packed = physics.pack_terrain(scenario.terrain, rv.wheel_radius)
    state = physics.init(model, packed, scenario.start)
    # one simulation loop: the physics' control tick, every constraint checked
    work = make_work(model.P, no_violations(), np.zeros(4), np.zeros(0))
    nw = model.n_wheels
    ctrl = motion.initial_filter(model, state)
    ty_lowpass, integ = ctrl[:nw], ctrl[nw:nw + 2]
    gains = np.array([pc.speed_gain, pc.speed_gain_i, pc.yaw_gain, pc.yaw_gain_i])
    wheel = (rv.wheel_radius, rv.track, rv.wheel_inertia, rv.u_max)
    cdt = ph.control_dt
    vnom = min(pc.nominal_speed, rv.v_max)
    budget = max_time if max_time is not None else 3.0 * length / vnom + 10.0
    rows, viols = [], {}
    v_ref = 0.0
    u = np.zeros(nw)
    for seg, sgn in _segments(path):
        seg_len = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(seg[:, :2], axis=0).T))])
        idx = 0
        while state.t < budget:
            x, y, _, yaw, _, _ = state.pose()
            near = np.hypot(seg[idx:, 0] - x, seg[idx:, 1] - y)
            idx += int(np.argmin(near[:int(1.0 / SAMPLE) + 1]))
            remaining = seg_len[-1] - seg_len[idx]
            if remaining < 0.05 and abs(state.v) < pc.rest_speed:
                break
            j = int(np.searchsorted(seg_len, seg_len[idx] + LOOKAHEAD))
            tx, ty = seg[min(j, len(seg) - 1), :2]
            if j >= len(seg):            # extend beyond the segment end along its heading
                extra = seg_len[idx] + LOOKAHEAD - seg_len[-1]
                tx += sgn * extra * math.cos(seg[-1, 2])
                ty += sgn * extra * math.sin(seg[-1, 2])
            alpha = wrap_angle(math.atan2(ty - y, tx - x) - (yaw if sgn > 0 else yaw + math.pi))
            speed = min(vnom, math.sqrt(2.0 * 0.5 * pc.accel_max * max(remaining, 0.0)))
            v_target = sgn * speed
            v_ref += max(-pc.accel_max * cdt, min(pc.accel_max * cdt, v_target - v_ref))
            # pure pursuit: curvature 2 sin(α)/L_d of the (mirrored, when reversing) heading
            w_ref = abs(v_ref) * 2.0 * math.sin(alpha) / LOOKAHEAD
            w_lim = min(rv.yaw_rate_max, abs(v_ref) / rv.rho_min)
            w_ref = max(-w_lim, min(w_lim, w_ref))
            rate = state.wheel_rate.copy()
            uc, ud = body_feedback(v_ref, w_ref, state.v, state.omega, cdt, gains, integ,
                                   0.5 * rv.u_max, pc.integral_leak_time)
            wheel_torques((0.0, 0.0, v_ref, w_ref), wheel,
                          (pc.wheel_rate_gain, pc.terrain_torque_gain), (uc, ud),
                          state.in_contact.astype(float), ty_lowpass, rate, u,
                          -1.0 if v_ref < 0.0 else 1.0)
            row = state_row(state)
            row[9:9 + nw] = u
            rows.append(row)
            # one tick, every constraint checked (slip on its tick mean), never stopping
            control_tick(model.P, packed.arrays, work, state.xs, state.xi, u, True, False)
            for name, v in violations_from(work.viol).items():
                viols.setdefault(name, v.as_dict())
            ty_lowpass[:] = state.terrain_torque
            if 'off_map' in viols or 'numerical' in viols:
                break
        if state.t >= budget or 'off_map' in viols or 'numerical' in viols:
            break
    x, y, _, yaw, _, _ = state.pose()
    final = Pose2D(x, y, yaw)
    err_xy, err_th = final.distance(scenario.goal), final.yaw_error(scenario.goal)
    log = np.array(rows) if rows else np.zeros((0, 15))
    return {'path': path, 'log': log, 'length_m': length,
            'violations': sorted(viols.values(), key=lambda v: v['t']),
            'goal_reached': err_xy <= pc.goal_tolerance_xy and err_th <= pc.goal_tolerance_theta,
            'final_pose_error': {'xy': err_xy, 'theta': err_th}}
