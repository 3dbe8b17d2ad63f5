"""The control tick, compiled: the one loop every simulation in the package runs.

A control tick holds the wheel torques for ``physics.steps_per_tick`` physics steps
(zero-order hold).  :func:`control_tick` runs those steps and, with ``check``, evaluates every
per-step constraint after each step and the slip bounds on the tick means at the end
(:mod:`.constraints`).  ``physics.rollout`` (:func:`rollout_kernel`), the planner's motions
(:mod:`rover_kinoplan.planning.motion`), the closed-loop replay and the kinematic baseline
(:mod:`rover_kinoplan.replay`) all advance the rover through it, so a plan and every replay
of it are checked by exactly the same code.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from rover_kinoplan.physics.constraints import eval_constraints, record_numerical, \
    slip_accumulate, tick_slip_check
from rover_kinoplan.physics.layout import (P_N_AXLES, P_OFF_WOUT, P_STEPS_PER_TICK, S_T,
                                           W_SIZE, W_TY)
from rover_kinoplan.physics.timestep import (LIM_SLIP_LAT, LIM_SLIP_LONG, LIM_TY_GAIN, log_row,
                                         make_work, step_core)


# inlined into each loop that runs it: compiled as a function of its own, numba took twice as
# long to compile the step inside it (a cold start of 41 s instead of 22 s), for a 1-2 % faster step
@njit(cache=True, inline='always')
def control_tick(P, ter, work, xs, xi, u, check, stop):
    """Advance one control tick with the torques ``u`` held, in place.

    Per physics step: the step, the low-pass of the terrain torque into ``work.tyf``
    (gain ``work.limits[LIM_TY_GAIN]``; the planner's inverse dynamics reads it), then with
    ``check`` the per-step constraints (first violations into ``work.viol``) and the slip sums.
    At the end of the tick, with ``check``: each wheel's mean longitudinal slip into
    ``work.tick_slip_long`` and the tick-mean slip bounds ``work.limits[LIM_SLIP_*]``; without
    ``check``: only ``numerical`` (a non-finite rigid-body state, recorded in ``work.viol``),
    so that a diverged simulation is never silent.

    :param P: model parameters
    :param ter: the packed terrain
    :param work: the loop's :class:`~.timestep.Work`
    :param xs: float state; ``xi`` int state
    :param u: (2·n_a,) wheel torques [N·m]
    :param check: evaluate the constraints (``numerical`` is judged either way)
    :param stop: return at the first violating step (the tick is then cut short)
    :return: the code of a constraint violated during this tick (the first per-step one,
        else a slip bound; without ``check`` only V_NUMERICAL), or −1
    """
    nsub = int(P[P_STEPS_PER_TICK])
    ow = int(P[P_OFF_WOUT])
    alpha = work.limits[LIM_TY_GAIN]
    tyf = work.tyf
    code = -1
    for s in range(nsub):
        step_core(P, ter, work, xs, xi, u)
        for w in range(tyf.shape[0]):
            tyf[w] += alpha * (xs[ow + W_SIZE * w + W_TY] - tyf[w])
        if check:
            first = eval_constraints(P, ter, xs, xi, u, work.rot, work.viol)
            slip_accumulate(P, xs, work.acc, work.peak)
            if first >= 0:
                if stop:
                    return first
                if code < 0:
                    code = first
    if not check:
        # a diverged state is reported even unchecked: once per tick (it cannot recover, see
        # constraints.nonfinite_count), for well under 1 % of the tick's cost
        return record_numerical(P, xs, work.viol)
    if check:
        acc = work.acc
        for w in range(2 * int(P[P_N_AXLES])):
            work.tick_slip_long[w] = acc[0, w] / acc[2, w] if acc[2, w] > 0.0 else 0.0
        slip = tick_slip_check(acc, work.limits[LIM_SLIP_LONG], work.limits[LIM_SLIP_LAT],
                               xs[S_T], work.mean, work.viol, work.peak)
        if code < 0:
            code = slip
    return code


@njit(cache=True)
def rollout_kernel(P, ter, xs, xi, U, check, stop, log, viol, peak):
    """Simulate ``U.shape[0]`` control ticks (zero-order hold) in place.

    :param U: (k, 2·n_a) torques per control tick [N·m]
    :param check: evaluate the constraints (see :func:`control_tick`; ``numerical`` always)
    :param stop: return at the first violation (without ``check``: at a ``numerical`` one)
    :param log: (k+1, 15) rows in ``TRAJECTORY_COLUMNS`` order, written (or shape (0, 15)
        for none): the state at the start of every tick with its torques, then the final
        state with zero torques
    :param viol: (N_VIOLATIONS, 3) first (t, value, limit) per constraint, t = −1 where none
    :param peak: (4,) largest tick-mean |slip_long|, |slip_lat|, then the largest per-step
        ones [m/s] (with ``check``)
    :return: number of ticks completed (less than ``U.shape[0]`` only when stopped by a
        violation)
    """
    for c in range(viol.shape[0]):
        viol[c, 0] = -1.0
    for c in range(peak.shape[0]):
        peak[c] = 0.0
    work = make_work(P, viol, peak, np.zeros(0))
    k = U.shape[0]
    record = log.shape[0] > 0
    for tick in range(k):
        u = U[tick]
        if record:
            log_row(P, xs, u, log[tick])
        code = control_tick(P, ter, work, xs, xi, u, check, stop)
        if stop and code >= 0:
            if record:
                log_row(P, xs, u, log[tick + 1])
            return tick + 1
    if record:
        log_row(P, xs, U[k - 1] * 0.0 if k > 0 else np.zeros(1), log[k])
    return k
