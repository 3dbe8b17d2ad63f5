"""Compiled evaluation of the DESIGN §5 constraints on one simulated state.

Evaluated in :data:`~.layout.VIOLATION_NAMES` order; each constraint's first violation
(time, value, limit) is recorded in ``viol``.  Notes on the chosen measures:

- ``off_map``: a wheel centre or the body centre lies outside the grid, or on a cell with an
  unknown (NaN) sample among its four corners; value = 1.
- ``collision``: body box vs terrain spheres and obstacle discs (compiled, exact for spheres;
  :meth:`CollisionWorld.box_distance` is the slower fcl cross-check); value = clearance [m].
- ``contact_left``/``contact_right``: no wheel of that side in contact for longer than the
  grace period ``physics.contact_grace`` (wheels bounce off small bumps); value = time [s].
- ``speed``: |v| ≤ V_max + ``physics.speed_tolerance``; ``yaw_rate``: |θ̇| ≤ θ̇_max·(1 +
  tolerance/V_max) (the same relative tolerance).
- ``slip_long``/``slip_lat``: not per step — largest |mean slip over a control tick| over the
  wheels in contact, see :mod:`.tick_slip`; ``torque``: max |u_i|.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rover_kinoplan.physics.layout import (B_OMEGA, B_PITCH, B_ROLL, B_V, I_GRACE_L,
                                           I_GRACE_R, P_DT, P_GRACE_STEPS, P_HALF_TRACK,
                                           P_N_AXLES, P_OFF_BOUT, P_OFF_WOUT, P_PITCH_MAX,
                                           P_ROLL_MAX,
                                           P_U_MAX, P_V_MAX, P_V_TOL, P_YAW_RATE_MAX, RB,
                                           RB_P, S_AXLE, S_BODY, S_T, SPI_VALID, T_NX, T_NY,
                                           T_RES, T_X0, T_Y0, V_COLLISION, V_CONTACT_L,
                                           V_CONTACT_R, V_OFF_MAP, V_PITCH, V_ROLL,
                                           V_SPEED, V_TORQUE,
                                           V_YAW_RATE, W_CONTACT, W_SIZE)
from rover_kinoplan.physics.obstacles import body_clearance
from rover_kinoplan.physics.rigid import quat_to_rot


@njit(cache=True, inline='always')
def known_at(tp, sphi, x, y):
    """True when (x, y) [m] lies on the grid with all four surrounding samples known."""
    fx = (x - tp[T_X0]) / tp[T_RES]
    fy = (y - tp[T_Y0]) / tp[T_RES]
    nx = int(tp[T_NX])
    ny = int(tp[T_NY])
    if not (fx >= 0.0 and fy >= 0.0 and fx <= nx - 1 and fy <= ny - 1):
        return False
    j = min(int(fx), nx - 2) if nx > 1 else 0
    i = min(int(fy), ny - 2) if ny > 1 else 0
    for di in range(2 if ny > 1 else 1):
        for dj in range(2 if nx > 1 else 1):
            if sphi[(i + di) * nx + j + dj, SPI_VALID] == 0:
                return False
    return True


@njit(cache=True, inline='always')
def _record(viol, code, t, value, limit, first):
    if viol[code, 0] < 0.0:
        viol[code, 0] = t
        viol[code, 1] = value
        viol[code, 2] = limit
    return code if first < 0 else first


# no reference counting: see the module docstring of physics.kernels
@njit(cache=True, _nrt=False)
def eval_constraints(P, tp, sph, sphi, obs, obs_fine, xs, xi, u, rot, viol):
    """Evaluate every per-step constraint on the current state; update the grace counters.

    Slip velocities are judged on their control-tick mean instead (:mod:`.tick_slip`).

    :param rot: (n_a + 1, 3, 3) body rotation (current) and axle rotations (at most one step
        old: only used to locate the wheels for the map test)
    :param viol: (N_VIOLATIONS, 3) first (t, value, limit) per constraint, t < 0 = none yet
    :return: the lowest violated code now, or −1
    """
    t = xs[S_T]
    na = int(P[P_N_AXLES])
    first = -1
    ob = int(P[P_OFF_BOUT])
    # off map
    ok = known_at(tp, sphi, xs[S_BODY + RB_P], xs[S_BODY + RB_P + 1])
    Rb = rot[0]
    for a in range(na):
        Ra = rot[a + 1]
        for side in (1.0, -1.0):
            ht = P[P_HALF_TRACK] * side
            if not known_at(tp, sphi, xs[S_AXLE + RB * a + RB_P] + Ra[0, 1] * ht,
                            xs[S_AXLE + RB * a + RB_P + 1] + Ra[1, 1] * ht):
                ok = False
    if not ok:
        first = _record(viol, V_OFF_MAP, t, 1.0, 0.0, first)
    clear = body_clearance(P, tp, sph, sphi, obs, obs_fine, xs, Rb, 0.0)
    if clear < 0.0:
        first = _record(viol, V_COLLISION, t, clear, 0.0, first)
    roll = xs[ob + B_ROLL]
    if abs(roll) > P[P_ROLL_MAX]:
        first = _record(viol, V_ROLL, t, roll, P[P_ROLL_MAX], first)
    pitch = xs[ob + B_PITCH]
    if abs(pitch) > P[P_PITCH_MAX]:
        first = _record(viol, V_PITCH, t, pitch, P[P_PITCH_MAX], first)
    left = False
    right = False
    ow = int(P[P_OFF_WOUT])
    for w in range(2 * na):
        if xs[ow + W_SIZE * w + W_CONTACT] > 0.5:
            if w % 2 == 0:
                left = True
            else:
                right = True
    xi[I_GRACE_L] = 0 if left else xi[I_GRACE_L] + 1
    xi[I_GRACE_R] = 0 if right else xi[I_GRACE_R] + 1
    grace = P[P_GRACE_STEPS]
    if xi[I_GRACE_L] > grace:
        first = _record(viol, V_CONTACT_L, t, xi[I_GRACE_L] * P[P_DT], grace * P[P_DT], first)
    if xi[I_GRACE_R] > grace:
        first = _record(viol, V_CONTACT_R, t, xi[I_GRACE_R] * P[P_DT], grace * P[P_DT], first)
    v = xs[ob + B_V]
    vlim = P[P_V_MAX] + P[P_V_TOL]
    if abs(v) > vlim:
        first = _record(viol, V_SPEED, t, v, vlim, first)
    om = xs[ob + B_OMEGA]
    wlim = P[P_YAW_RATE_MAX] * (1.0 + P[P_V_TOL] / P[P_V_MAX])
    if abs(om) > wlim:
        first = _record(viol, V_YAW_RATE, t, om, wlim, first)
    umax = 0.0
    for w in range(u.shape[0]):
        if abs(u[w]) > abs(umax):
            umax = u[w]
    if abs(umax) > P[P_U_MAX] * (1.0 + 1e-9):
        first = _record(viol, V_TORQUE, t, umax, P[P_U_MAX], first)
    if math.isnan(xs[S_BODY + RB_P + 2]):
        first = _record(viol, V_OFF_MAP, t, math.nan, 0.0, first)
    return first


@njit(cache=True)
def check_state(P, tp, sph, sphi, obs, obs_fine, xs, xi, u, viol):
    """Evaluate the constraints once on a state (rotations computed here).

    :return: the lowest violated code, or −1; ``viol`` holds (t, value, limit) per code
    """
    na = int(P[P_N_AXLES])
    rot = np.zeros((na + 1, 3, 3))
    quat_to_rot(xs, S_BODY, rot[0])
    for a in range(na):
        quat_to_rot(xs, S_AXLE + RB * a, rot[a + 1])
    for c in range(viol.shape[0]):
        viol[c, 0] = -1.0
    return eval_constraints(P, tp, sph, sphi, obs, obs_fine, xs, xi, u, rot, viol)
