"""The constraints of docs/DESIGN.md §5: compiled evaluation on a simulated state, and their names.

Evaluated in :data:`NAMES` order after every physics step; each constraint's first violation
(time, value, limit) is recorded in a ``viol`` array (N_VIOLATIONS, 3), t < 0 = none yet.
Notes on the chosen measures:

- ``numerical``: the rigid-body state (position, quaternion, velocities of the body and of
  every axle) holds a NaN or an infinity, i.e. the explicit integration diverged; value = the
  number of non-finite slots, limit 0.  Judged first: a non-finite state makes every other
  measure meaningless, so they are not evaluated on it (its code is numbered last only so that
  the older codes keep their numbers).  Unlike the others it is judged with ``check`` off too,
  once per control tick (:func:`~.tick.control_tick`); a configuration the step cannot
  integrate is rejected before that (:mod:`rover_kinoplan.config.stability`).
- ``off_map``: a wheel centre or the body centre lies outside the grid, or on a cell with an
  unknown (NaN) sample among its four corners; value = 1.
- ``collision``: body box vs terrain spheres and obstacle discs (compiled, exact for spheres;
  :meth:`CollisionWorld.box_distance` is the slower fcl cross-check); value = clearance [m],
  bound ``P_CLEAR_MIN`` (0 m for the true model, ``planner.clearance_margin`` in the search).
- ``contact_left``/``contact_right``: no wheel of that side in contact for longer than the
  grace period ``physics.contact_grace`` (wheels bounce off small bumps); value = time [s].
- ``speed``: |v| ≤ V_max + ``physics.speed_tolerance``; ``yaw_rate``: |θ̇| ≤ θ̇_max·(1 +
  tolerance/V_max) (the same relative tolerance).
- ``torque``: max |u_i|.
- ``slip_long``/``slip_lat``: not per step but on the control-tick mean (below).

**Slip on the control-tick mean.**  The physics reports each wheel's slip velocity after every
physics step δt.  On a stiff penalty contact that per-step value carries a numerical
oscillation: at δt = 1 ms a wheel rolling straight at constant torque shows spikes of
0.03–0.08 m/s whose tick mean is 0.01–0.03 m/s, and the spikes shrink about sevenfold at
δt = 0.5 ms — an artefact of the discretisation, not a slip of the wheel over the ground.  The
slip bound therefore applies to the slip velocity averaged over one control tick (the period
the torques are held): the mean of the signed per-step slip of each wheel over the steps it is
in contact (:func:`slip_accumulate` per step, :func:`tick_slip_check` per tick, both called by
:func:`~.tick.control_tick`, the one tick loop of rollouts, replays and the planner's
motions).  A single state has no tick, so :func:`check` does not judge slip.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from rover_kinoplan.errors import KinoplanError
from rover_kinoplan.physics.layout import (B_OMEGA, B_PITCH, B_ROLL, B_V, I_GRACE_L,
                                           I_GRACE_R, N_VIOLATIONS, P_DT, P_GRACE_STEPS,
                                           P_HALF_TRACK, P_N_AXLES, P_OFF_BOUT, P_OFF_WOUT,
                                           P_CLEAR_MIN, P_PITCH_MAX, P_ROLL_MAX,
                                           P_U_MAX, P_V_MAX, P_V_TOL,
                                           P_YAW_RATE_MAX, RB, RB_P, S_AXLE, S_BODY, S_T,
                                           SPI_VALID, T_NX, T_NY, T_RES, T_X0, T_Y0,
                                           V_COLLISION, V_CONTACT_L, V_CONTACT_R, V_OFF_MAP,
                                           V_PITCH, V_ROLL, V_SLIP_LAT, V_SLIP_LONG, V_SPEED,
                                           V_NUMERICAL, V_TORQUE, V_YAW_RATE,
                                           VIOLATION_NAMES, W_CONTACT,
                                           W_SIZE, W_SLIP_LAT, W_SLIP_LONG)
from rover_kinoplan.physics.obstacle_contact import body_clearance
from rover_kinoplan.physics.rigid import quat_to_rot

#: constraint names in evaluation order (index = violation code)
NAMES = VIOLATION_NAMES


# ---- per step ------------------------------------------------------------------------------
@njit(cache=True, inline='always')
def known_at(ter, x, y):
    """True when (x, y) [m] lies on the grid with all four surrounding samples known."""
    tp, sphi = ter.tp, ter.sphi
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
def nonfinite_count(P, xs):
    """Number of NaN or infinite slots of the rigid bodies (body and axles) in ``xs``.

    About 52 comparisons: a few percent of a physics step.  A non-finite position, quaternion
    or velocity stays non-finite under the semi-implicit update, so a check once per control
    tick misses nothing (it only reports up to one tick late).
    """
    n = 0
    for k in range(S_BODY, S_AXLE + RB * int(P[P_N_AXLES])):
        if not math.isfinite(xs[k]):
            n += 1
    return n


@njit(cache=True, inline='always')
def record_numerical(P, xs, viol):
    """Record ``numerical`` when the rigid-body state is not finite.

    :return: V_NUMERICAL when it is not finite, else −1
    """
    bad = nonfinite_count(P, xs)
    if bad == 0:
        return -1
    return _record(viol, V_NUMERICAL, xs[S_T], float(bad), 0.0, -1)


@njit(cache=True, inline='always')
def _record(viol, code, t, value, limit, first):
    if viol[code, 0] < 0.0:
        viol[code, 0] = t
        viol[code, 1] = value
        viol[code, 2] = limit
    return code if first < 0 else first


# no reference counting: see the module docstring of physics.timestep
@njit(cache=True, _nrt=False)
def eval_constraints(P, ter, xs, xi, u, rot, viol):
    """Evaluate every per-step constraint on the current state; update the grace counters.

    Slip velocities are judged on their control-tick mean instead (:func:`tick_slip_check`).

    :param rot: (n_a + 1, 3, 3) body rotation (current) and axle rotations (at most one step
        old: only used to locate the wheels for the map test)
    :param viol: (N_VIOLATIONS, 3) first (t, value, limit) per constraint, t < 0 = none yet
    :return: V_NUMERICAL for a non-finite state (nothing else judged), else the lowest
        violated code now, or −1
    """
    t = xs[S_T]
    na = int(P[P_N_AXLES])
    if record_numerical(P, xs, viol) >= 0:
        return V_NUMERICAL      # diverged: nothing else can be judged on this state
    first = -1
    ob = int(P[P_OFF_BOUT])
    # off map
    ok = known_at(ter, xs[S_BODY + RB_P], xs[S_BODY + RB_P + 1])
    Rb = rot[0]
    for a in range(na):
        Ra = rot[a + 1]
        for side in (1.0, -1.0):
            ht = P[P_HALF_TRACK] * side
            if not known_at(ter, xs[S_AXLE + RB * a + RB_P] + Ra[0, 1] * ht,
                            xs[S_AXLE + RB * a + RB_P + 1] + Ra[1, 1] * ht):
                ok = False
    if not ok:
        first = _record(viol, V_OFF_MAP, t, 1.0, 0.0, first)
    clear = body_clearance(P, ter, xs, Rb, P[P_CLEAR_MIN])
    if clear < P[P_CLEAR_MIN]:
        first = _record(viol, V_COLLISION, t, clear, P[P_CLEAR_MIN], first)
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
    return first


@njit(cache=True)
def check_state(P, ter, xs, xi, u, viol):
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
    return eval_constraints(P, ter, xs, xi, u, rot, viol)


# ---- per control tick: slip -----------------------------------------------------------
# no reference counting: see the module docstring of physics.timestep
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


# ---- Python side ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Violation:
    """The first violation of one constraint.

    :param name: constraint name (one of :data:`NAMES`)
    :param t: simulated time of the violating step [s]
    :param value: measured value (units of the constraint: m, rad, s, m/s, rad/s or N·m)
    :param limit: the bound it exceeded
    """

    name: str
    t: float
    value: float
    limit: float

    def as_dict(self) -> dict:
        """JSON-ready dict."""
        return {'name': self.name, 't': self.t, 'value': self.value, 'limit': self.limit}

    def __str__(self) -> str:
        return f'{self.name} violated at t={self.t:.3f} s: value {self.value:.4g}, ' \
               f'limit {self.limit:.4g}'


def violations_from(viol: np.ndarray) -> dict[str, Violation]:
    """``{name: Violation}`` of the constraints with a recorded first violation."""
    return {NAMES[c]: Violation(NAMES[c], float(viol[c, 0]), float(viol[c, 1]),
                                float(viol[c, 2]))
            for c in range(N_VIOLATIONS) if viol[c, 0] >= 0.0}


def first_violation(viol: np.ndarray) -> Violation | None:
    """The earliest recorded violation (ties: evaluation order), or None."""
    found = violations_from(viol)
    if not found:
        return None
    return min(found.values(), key=lambda v: (v.t, NAMES.index(v.name)))


def check(model, packed, state, torques) -> Violation | None:
    """Evaluate every constraint on ``state`` with wheel torques ``torques``.

    The contact grace counters of the state are read, not advanced.

    :param model: :class:`~.model.RoverModel`
    :param packed: :class:`~.world.PackedTerrain`
    :param state: :class:`~.state.RoverState`
    :param torques: (2·n_a,) wheel torques [N·m]
    :return: the first violated constraint in evaluation order, or None
    """
    u = np.ascontiguousarray(torques, dtype=np.float64).reshape(-1)
    if u.shape != (model.n_wheels,):
        raise KinoplanError(f'torques: expected {model.n_wheels} values, got {u.size}')
    viol = np.zeros((N_VIOLATIONS, 3))
    xi = state.xi.copy()
    code = check_state(model.P, packed.arrays, state.xs, xi, u, viol)
    if code < 0:
        return None
    return Violation(NAMES[code], float(viol[code, 0]), float(viol[code, 1]),
                     float(viol[code, 2]))
