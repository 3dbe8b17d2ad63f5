"""Slip velocity bound on the control-tick mean (DESIGN §5 "bounded slip velocities").

The physics reports each wheel's slip velocity after every physics step δt.  On a stiff
penalty contact that per-step value carries a numerical oscillation: at δt = 1 ms a wheel
rolling straight at constant torque shows spikes of 0.03–0.08 m/s whose tick mean is
0.01–0.03 m/s, and the spikes shrink about sevenfold at δt = 0.5 ms — an artefact of the
discretisation, not a slip of the wheel over the ground.  The slip bound therefore applies to
the slip velocity averaged over one control tick (the period the torques are held): the mean
of the signed per-step slip of each wheel over the steps it is in contact.  This is the one
definition: :func:`~.kernels.rollout_kernel` (hence ``physics.rollout`` and
``rover-kinoplan replay``) and the planner's motions (:mod:`rover_kinoplan.planning.motion`,
with its margin on the bounds) both use these functions; every other constraint is checked
per physics step (:mod:`.constraints_kernel`).  A single state has no tick, so
``physics.check`` does not judge slip.
"""

from __future__ import annotations

from numba import njit

from rover_kinoplan.physics.layout import (P_OFF_WOUT, V_SLIP_LAT, V_SLIP_LONG, W_CONTACT,
                                           W_SIZE, W_SLIP_LAT, W_SLIP_LONG)


# no reference counting: see the module docstring of physics.kernels
@njit(cache=True, _nrt=False)
def slip_accumulate(P, xs, acc, peak):
    """Add the current per-wheel slip to the tick sums.

    :param acc: (3, n_w) sums of slip_long [m/s], slip_lat [m/s] and steps in contact
    :param peak: (4,) its entries 2 and 3 are raised to the largest per-step |slip_long|,
        |slip_lat| of a wheel in contact [m/s] (reported beside the tick means)
    """
    ow = int(P[P_OFF_WOUT])
    for w in range(acc.shape[1]):
        o = ow + W_SIZE * w
        if xs[o + W_CONTACT] > 0.5:
            acc[0, w] += xs[o + W_SLIP_LONG]
            acc[1, w] += xs[o + W_SLIP_LAT]
            acc[2, w] += 1.0
            peak[2] = max(peak[2], abs(xs[o + W_SLIP_LONG]))
            peak[3] = max(peak[3], abs(xs[o + W_SLIP_LAT]))


@njit(cache=True, inline='always')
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


@njit(cache=True, inline='always')
def tick_slip_check(acc, long_max, lat_max, t, mean, viol, peak):
    """End of a control tick: judge the tick means, record first violations and peaks.

    :param acc: (3, n_w) tick sums (reset here)
    :param long_max: bound on the tick-mean |slip_long| [m/s] (``lat_max`` likewise)
    :param t: time at the end of the tick [s]
    :param mean: (2,) scratch, left holding the tick's largest |mean| slips [m/s]
    :param viol: (N_VIOLATIONS, 3) first (t, value, limit) per constraint, t < 0 = none yet
    :param peak: (4,) entries 0 and 1 are raised to the largest tick means [m/s]
    :return: V_SLIP_LONG or V_SLIP_LAT when a bound is exceeded this tick (long first), else −1
    """
    code = slip_tick_excess(acc, long_max, lat_max, mean)
    peak[0] = max(peak[0], mean[0])
    peak[1] = max(peak[1], mean[1])
    if mean[0] > long_max and viol[V_SLIP_LONG, 0] < 0.0:
        viol[V_SLIP_LONG, 0] = t
        viol[V_SLIP_LONG, 1] = mean[0]
        viol[V_SLIP_LONG, 2] = long_max
    if mean[1] > lat_max and viol[V_SLIP_LAT, 0] < 0.0:
        viol[V_SLIP_LAT, 0] = t
        viol[V_SLIP_LAT, 1] = mean[1]
        viol[V_SLIP_LAT, 2] = lat_max
    return code


#: names of the four entries of a slip ``peak`` array, in order [m/s]
PEAK_NAMES = ('tick_mean_long', 'tick_mean_lat', 'per_step_long', 'per_step_lat')


def peaks_dict(peak) -> dict:
    """``{name: value}`` of a (4,) slip ``peak`` array (see :data:`PEAK_NAMES`) [m/s]."""
    return dict(zip(PEAK_NAMES, map(float, peak)))
