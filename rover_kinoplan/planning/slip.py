"""Slip velocity bound on the control-tick mean (DESIGN §5 "bounded slip velocities").

The physics reports each wheel's slip velocity after every physics step δt.  On a stiff
penalty contact that per-step value carries a numerical oscillation: at δt = 1 ms a wheel
rolling straight at constant torque shows spikes of 0.03–0.08 m/s whose tick mean is
0.01–0.03 m/s, and the spikes shrink about sevenfold at δt = 0.5 ms — an artefact of the
discretisation, not a slip of the wheel over the ground.  The planner therefore bounds the
slip velocity averaged over one control tick (10 ms, the period the torques are held): the
mean of the signed per-step slip of each wheel over the steps it is in contact.  The search
(:mod:`.motion`) and the replay (:func:`replay_kernel`, used by ``rover-kinoplan replay``)
apply the same definition; every other constraint stays per physics step (the physics
kernel's own slip test is switched off by :func:`tick_mean_slip_model`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numba import njit

from rover_kinoplan.physics.constraints_kernel import eval_constraints
from rover_kinoplan.physics.kernels import make_work, step_core
from rover_kinoplan.physics.layout import (P_N_AXLES, P_OFF_WOUT, P_SLIP_LAT_MAX,
                                           P_SLIP_LONG_MAX, S_T, V_SLIP_LAT, V_SLIP_LONG,
                                           W_CONTACT, W_SIZE, W_SLIP_LAT, W_SLIP_LONG)


def tick_mean_slip_model(model):
    """A copy of a rover model whose per-step slip constraints never trigger.

    :param model: :class:`~rover_kinoplan.physics.RoverModel`
    :return: the same dynamics with P_SLIP_LONG_MAX = P_SLIP_LAT_MAX = ∞ (only the
        constraint test reads them)
    """
    P = model.P.copy()
    P[P_SLIP_LONG_MAX] = math.inf
    P[P_SLIP_LAT_MAX] = math.inf
    return dataclasses.replace(model, P=P)


@njit(cache=True)
def slip_accumulate(P, xs, acc):
    """Add the current per-wheel slip to the tick sums.

    :param acc: (3, n_w) sums of slip_long [m/s], slip_lat [m/s] and steps in contact
    """
    ow = int(P[P_OFF_WOUT])
    for w in range(acc.shape[1]):
        o = ow + W_SIZE * w
        if xs[o + W_CONTACT] > 0.5:
            acc[0, w] += xs[o + W_SLIP_LONG]
            acc[1, w] += xs[o + W_SLIP_LAT]
            acc[2, w] += 1.0


@njit(cache=True)
def slip_tick_excess(acc, long_max, lat_max, out):
    """Compare the tick-mean slips with their bounds; reset the sums.

    :param acc: (3, n_w) sums of :func:`slip_accumulate`
    :param long_max: bound on |mean slip_long| [m/s]
    :param lat_max: bound on |mean slip_lat| [m/s]
    :param out: (2,) written with the largest |mean| slip_long and slip_lat [m/s]
    :return: V_SLIP_LONG or V_SLIP_LAT when that bound is exceeded (long first), else −1
    """
    out[0] = 0.0
    out[1] = 0.0
    for w in range(acc.shape[1]):
        n = acc[2, w]
        if n > 0.0:
            out[0] = max(out[0], abs(acc[0, w] / n))
            out[1] = max(out[1], abs(acc[1, w] / n))
        acc[0, w] = 0.0
        acc[1, w] = 0.0
        acc[2, w] = 0.0
    if out[0] > long_max:
        return V_SLIP_LONG
    if out[1] > lat_max:
        return V_SLIP_LAT
    return -1


@njit(cache=True)
def replay_kernel(P, tp, sph, sphi, part, adj_ptr, adj, edges, obs, obs_fine, scratch, xs, xi,
                  U, spt, long_max, lat_max, viol, peak):
    """Open-loop rollout of held torques with tick-mean slip bounds, never stopping.

    :param P: parameters of a :func:`tick_mean_slip_model` model
    :param U: torques per control tick (k, n_w) [N·m]
    :param spt: physics steps per control tick
    :param long_max: bound on the tick-mean slip_long [m/s]
    :param lat_max: bound on the tick-mean slip_lat [m/s]
    :param viol: (N_VIOLATIONS, 3) first (t, value, limit) per constraint (t < 0: none)
    :param peak: (4,) written with the largest tick-mean slip_long, slip_lat and the largest
        per-step |slip_long|, |slip_lat| over wheels in contact [m/s]
    :return: ticks simulated
    """
    rot, ft, pf, ptouch, plist = make_work(P)
    nw = 2 * int(P[P_N_AXLES])
    ow = int(P[P_OFF_WOUT])
    acc = np.zeros((3, nw))
    mean = np.zeros(2)
    for c in range(viol.shape[0]):
        viol[c, 0] = -1.0
    for i in range(4):
        peak[i] = 0.0
    for k in range(U.shape[0]):
        u = U[k]
        for s in range(spt):
            step_core(P, tp, sph, sphi, part, adj_ptr, adj, edges, obs, obs_fine, scratch,
                      xs, xi, u, rot, ft, pf, ptouch, plist)
            eval_constraints(P, tp, sph, sphi, obs, obs_fine, xs, xi, u, rot, viol)
            slip_accumulate(P, xs, acc)
            for w in range(nw):
                o = ow + W_SIZE * w
                if xs[o + W_CONTACT] > 0.5:
                    peak[2] = max(peak[2], abs(xs[o + W_SLIP_LONG]))
                    peak[3] = max(peak[3], abs(xs[o + W_SLIP_LAT]))
        slip_tick_excess(acc, long_max, lat_max, mean)
        peak[0] = max(peak[0], mean[0])
        peak[1] = max(peak[1], mean[1])
        if mean[0] > long_max and viol[V_SLIP_LONG, 0] < 0.0:
            viol[V_SLIP_LONG, 0] = xs[S_T]
            viol[V_SLIP_LONG, 1] = mean[0]
            viol[V_SLIP_LONG, 2] = long_max
        if mean[1] > lat_max and viol[V_SLIP_LAT, 0] < 0.0:
            viol[V_SLIP_LAT, 0] = xs[S_T]
            viol[V_SLIP_LAT, 1] = mean[1]
            viol[V_SLIP_LAT, 2] = lat_max
    return U.shape[0]
