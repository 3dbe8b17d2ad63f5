"""The small physics API of docs/DESIGN.md §4: :func:`init`, :func:`step`, :func:`rollout`.

All per-step work runs in the compiled kernels (:mod:`.timestep`, :mod:`.tick`); these functions
only check inputs, place the rover and unpack results.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from rover_kinoplan.errors import ErrorCode, KinoplanError
from rover_kinoplan.physics import layout as L
from rover_kinoplan.physics.constraints import (Violation, first_violation, peaks_dict,
                                               violations_from)
from rover_kinoplan.physics.rigid import rotation_matrix, set_quat_from_euler
from rover_kinoplan.physics.state import RoverState
from rover_kinoplan.physics.timestep import step_kernel
from rover_kinoplan.physics.tick import rollout_kernel
from rover_kinoplan.types import TRAJECTORY_COLUMNS


@dataclass
class Rollout:
    """Result of :func:`rollout`.

    :param log: (ticks + 1, 15) rows in ``TRAJECTORY_COLUMNS`` order: the state at the start
        of every tick with the torques applied during it, then the final state (torques 0);
        empty (0, 15) when not recorded.  The six torque columns hold wheels FL..RR; a 2-axle
        rover leaves the last two 0, a 4-axle rover's rear pair is not logged
    :param violation: the first violated constraint, or None
    :param violations: first violation of every violated constraint, by name
    :param ticks: control ticks simulated
    :param slip_peaks: largest slip velocities seen [m/s] (with ``check``): ``tick_mean_long``,
        ``tick_mean_lat`` (what the bounds judge, :mod:`.constraints`), ``per_step_long``,
        ``per_step_lat``
    """

    log: np.ndarray
    violation: Violation | None
    violations: dict = field(default_factory=dict)
    ticks: int = 0
    slip_peaks: dict = field(default_factory=dict)

    @property
    def feasible(self) -> bool:
        """True when no constraint was violated."""
        return self.violation is None


def _torques(model, torques, ndim: int) -> np.ndarray:
    u = np.ascontiguousarray(torques, dtype=np.float64)
    nw = model.n_wheels
    if ndim == 1:
        u = u.reshape(-1)
        if u.shape != (nw,):
            raise KinoplanError(f'torques: expected {nw} values (one per wheel), got {u.size}')
    else:
        if u.ndim == 1 and u.size == nw:
            u = u.reshape(1, nw)
        if u.ndim != 2 or u.shape[1] != nw:
            raise KinoplanError(f'torques: expected shape (ticks, {nw}), got {u.shape}')
    if not np.all(np.isfinite(u)):
        raise KinoplanError('torques: contain NaN or infinite values')
    return u


def step(model, packed, state: RoverState, torques) -> None:
    """Advance ``state`` by one physics step δt in place.

    :param model: :class:`~.model.RoverModel`
    :param packed: :class:`~.world.PackedTerrain`
    :param state: the state (modified)
    :param torques: (2·n_a,) wheel torques [N·m], order FL, FR, ML, MR, RL, RR
    """
    u = _torques(model, torques, 1)
    step_kernel(model.P, packed.arrays, state.xs, state.xi, u)


def rollout(model, packed, state: RoverState, torques, *, check: bool = True,
            record: bool = True, stop: bool = True, brake=None) -> Rollout:
    """Simulate control ticks with torques held per tick (zero-order hold), in place.

    :param model: :class:`~.model.RoverModel`
    :param packed: :class:`~.world.PackedTerrain`
    :param state: the state (advanced in place)
    :param torques: (k, 2·n_a) torques per control tick [N·m]
    :param check: evaluate the constraints after every step (slip on its control-tick mean,
        after every tick); ``numerical`` is judged either way
    :param record: fill :attr:`Rollout.log`
    :param stop: return at the first violation (without ``check`` only ``numerical``, a
        non-finite rigid-body state, is judged: once per control tick, never silently)
    :param brake: None keeps the state's brake flags; else a bool or (2·n_a,) bools set before
        simulating (a braked wheel is held at zero rate and its torque ignored; the flags stay
        set in the state)
    :return: the :class:`Rollout`
    """
    U = _torques(model, torques, 2)
    if brake is not None:
        state.set_brakes(brake)
    k = U.shape[0]
    log = np.zeros((k + 1 if record else 0, len(TRAJECTORY_COLUMNS)))
    viol = np.zeros((L.N_VIOLATIONS, 3))
    peak = np.zeros(4)
    ticks = rollout_kernel(model.P, packed.arrays, state.xs, state.xi, U, bool(check),
                           bool(stop), log, viol, peak)
    if record:
        log = log[:ticks + 1]
    return Rollout(log, first_violation(viol), violations_from(viol), int(ticks),
                   peaks_dict(peak))


def _surface(terrain, x: float, y: float) -> tuple[float, np.ndarray]:
    h = float(terrain.grid.height(x, y))
    n = np.asarray(terrain.grid.normal(x, y), dtype=np.float64).reshape(3)
    return h, n


def static_sinkage(model, soil_modulus: float, load: float | None = None) -> float:
    """Penetration δ [m] of one wheel carrying ``load`` at rest, along the surface normal.

    Rigid ground (``soil_modulus`` 0): the penalty spring, δ = N / k_contact.  Soil: the
    Winkler bed of :mod:`.contact` at rest, b·k_s·A(δ) = N with A(δ) = R²·asin(a/R) −
    a·(R − δ), a = √(2Rδ − δ²), the area of the circular segment the wheel sinks by (solved by
    bisection to 1e-9 m).

    :param model: :class:`~.model.RoverModel`
    :param soil_modulus: k_s [N/m³], 0 for rigid ground
    :param load: normal load N [N] (default: the nominal wheel load M g / (2 n_a))
    """
    N = float(model.P[L.P_N_REF]) if load is None else float(load)
    if soil_modulus <= 0.0:
        return N / model.physics.contact_stiffness
    R, b = model.rover.wheel_radius, model.rover.wheel_width

    def force(d):
        a = math.sqrt(max(0.0, 2.0 * R * d - d * d))
        return b * soil_modulus * (R * R * math.asin(min(1.0, a / R)) - a * (R - d))

    lo, hi = 0.0, R
    if force(hi) < N:
        return R
    while hi - lo > 1e-9:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if force(mid) < N else (lo, mid)
    return 0.5 * (lo + hi)


def place(model, packed, pose) -> RoverState:
    """Place the rover on the terrain at ``pose``, each wheel already pressed into the ground
    by its static penetration at the nominal load (not settled, at rest).

    Each axle sits on the bilinear surface under its wheels (wheel centre R − δ above it
    along the local normal, δ = :func:`static_sinkage` on the sample's ground, rolled to the
    two wheel heights); the body frame is fitted to the axle centres (pitch from front vs
    rear, roll = mean axle roll).  No drop: a drop would load the sticky contacts with an
    impact.

    :raises KinoplanError: (START_OUTSIDE_MAP) when a wheel is off the map or on unknown
        terrain
    """
    terrain = packed.terrain
    rv = model.rover
    x, y, th = float(pose.x), float(pose.y), float(pose.theta)
    if not all(map(math.isfinite, (x, y, th))):
        raise KinoplanError('pose: x, y and theta must be finite', ErrorCode.INVALID_REQUEST)
    c, s = math.cos(th), math.sin(th)
    ht = rv.track / 2.0
    R = rv.wheel_radius
    xs = np.zeros(model.sizes['xs'])
    xi = np.zeros(model.sizes['xi'], dtype=np.int64)
    pitch = 0.0
    rolls = [0.0] * model.n_axles
    for _ in range(3):
        # axles at their body-frame spacing along the pitched body, wheels at the track
        # along the rolled axle: the pivots start at rest (no internal stress to lock in)
        centres = []
        for a, xa in enumerate(model.axle_x):
            ax_, lat = xa * math.cos(pitch), ht * math.cos(rolls[a])
            zs = []
            for side in (1.0, -1.0):
                wx = x + c * ax_ - s * side * lat
                wy = y + s * ax_ + c * side * lat
                if not bool(terrain.is_known(wx, wy)):
                    raise KinoplanError(f'pose: wheel {2 * a + (side < 0)} at ({wx:.2f}, '
                                        f'{wy:.2f}) is off the map or on unknown terrain',
                                        ErrorCode.START_OUTSIDE_MAP)
                h, n = _surface(terrain, wx, wy)
                i, j = terrain.grid.world_to_index(wx, wy)
                ks = float(terrain.regions.soil_modulus[int(round(float(i))),
                                                        int(round(float(j)))])
                zs.append(h + (R - static_sinkage(model, ks)) / max(abs(n[2]), 0.2))
            centres.append((x + c * ax_, y + s * ax_, 0.5 * (zs[0] + zs[1])))
            rolls[a] = math.atan2(zs[0] - zs[1], 2.0 * lat)
        centres = np.array(centres)
        span = (model.axle_x[0] - model.axle_x[-1]) * math.cos(pitch)
        pitch = -math.atan2(centres[0, 2] - centres[-1, 2], span)
    roll = float(np.mean(rolls))
    set_quat_from_euler(xs, L.S_BODY, th, roll, pitch)
    Rb = rotation_matrix(xs[L.S_BODY + L.RB_Q:L.S_BODY + L.RB_Q + 4])
    pb = np.zeros(3)
    for a, xa in enumerate(model.axle_x):
        o = L.S_AXLE + L.RB * a
        xs[o + L.RB_P:o + L.RB_P + 3] = centres[a]
        set_quat_from_euler(xs, o, th, rolls[a], pitch)
        pb += centres[a] - Rb @ np.array([xa, 0.0, model.axle_z])
    xs[L.S_BODY + L.RB_P:L.S_BODY + L.RB_P + 3] = pb / model.n_axles
    return RoverState(model, xs, xi)


def zero_velocities(state: RoverState) -> None:
    """Set every velocity of ``state`` to zero (bodies, wheel rates)."""
    xs = state.xs
    m = state.model
    for o in [L.S_BODY] + [L.S_AXLE + L.RB * a for a in range(m.n_axles)]:
        xs[o + L.RB_V:o + L.RB_V + 6] = 0.0
    so = m.sizes['spin']
    xs[so + 1:so + 2 * m.n_wheels:2] = 0.0
    wo = m.sizes['wout']
    for w in range(m.n_wheels):
        xs[wo + L.W_SIZE * w + L.W_SLIP_LONG] = 0.0
        xs[wo + L.W_SIZE * w + L.W_SLIP_LAT] = 0.0
    bo = m.sizes['bout']
    xs[bo + L.B_V] = 0.0
    xs[bo + L.B_OMEGA] = 0.0


def _kinetic_energy(model, state: RoverState) -> float:
    """Kinetic energy of body and axles [J] (rotation with the mean principal inertia)."""
    xs, rv = state.xs, model.rover
    P = model.P
    out = 0.0
    for o, m, inertia in [(L.S_BODY, rv.body_mass, P[L.P_BODY_IXX:L.P_BODY_IZZ + 1])] + [
            (L.S_AXLE + L.RB * a, rv.axle_mass, P[L.P_AXLE_IXX:L.P_AXLE_IZZ + 1])
            for a in range(model.n_axles)]:
        v = xs[o + L.RB_V:o + L.RB_V + 3]
        w = xs[o + L.RB_W:o + L.RB_W + 3]
        out += 0.5 * m * float(v @ v) + 0.5 * float(np.mean(inertia)) * float(w @ w)
    return out


def init(model, packed, pose, *, settle_time: float | None = None) -> RoverState:
    """Settle the rover on the terrain at ``pose`` = (x, y, θ) into a full resting state.

    The rover is placed on the surface (:func:`place`) and simulated with all wheels braked
    for ``settle_time`` (default ``physics.settle_time``): the first two thirds with the
    sticky contacts held (no break-away, so the settling transient cannot start a slide) and
    kinetic damping (every velocity is zeroed after a control tick in which the kinetic
    energy fell: the rover walks down to its static equilibrium without overshooting it), the
    last third free, with the Coulomb cone enforced — a rover that cannot stand at the pose
    starts to slide or tip there.  Then every residual velocity is zeroed, the clock reset to 0 and the
    brakes released.  Sticky contacts keep their anchors.

    :param model: :class:`~.model.RoverModel`
    :param packed: :class:`~.world.PackedTerrain`
    :param pose: :class:`~rover_kinoplan.types.Pose2D` (or anything with x, y, theta)
    :param settle_time: simulated settling time [s]
    :return: the settled state
    :raises KinoplanError: (INVALID_REQUEST) when the settling diverges (``numerical``)
    """
    state = place(model, packed, pose)
    T = model.physics.settle_time if settle_time is None else float(settle_time)
    ticks = int(round(T / model.physics.control_dt))
    held = (2 * ticks) // 3
    zero = np.zeros((1, model.n_wheels))
    energy = 0.0
    for k in range(ticks):
        state.xi[L.I_HOLD] = 1 if k < held else 0
        r = rollout(model, packed, state, zero, check=False, record=False, brake=True)
        if r.violation is not None:     # only 'numerical' is judged unchecked
            raise KinoplanError(f'init: the settling simulation diverged ({r.violation}); '
                                'the physics springs are too stiff for physics.dt',
                                ErrorCode.INVALID_REQUEST)
        if k < held:
            # kinetic damping: once the kinetic energy has passed a peak, the rover is at
            # its lowest point of that swing; restarting from rest there walks it down to
            # the static equilibrium without the overshoot (which could tip a rover that
            # stands, near its tip-over limit)
            e = _kinetic_energy(model, state)
            if e < energy:
                zero_velocities(state)
                e = 0.0
            energy = e
    zero_velocities(state)
    state.xs[L.S_T] = 0.0
    state.xi[L.I_GRACE_L] = 0
    state.xi[L.I_GRACE_R] = 0
    state.set_brakes(False)
    return state


def rebase(state: RoverState, model) -> RoverState:
    """The same physical state on ``model``: the same rover with another physics step δt.

    Every physical quantity carries over unchanged (poses, velocities, spin angles and rates,
    sticky anchors).  The contact-grace counters count physics steps, so they
    are rescaled to measure the same time at the new step.

    :param state: a state of a model with the same rover (same array layout)
    :param model: the target :class:`~.model.RoverModel`
    :return: an independent state of ``model``
    :raises KinoplanError: when the layouts differ (another rover)
    """
    if state.xs.shape != (model.sizes['xs'],) or state.xi.shape != (model.sizes['xi'],):
        raise KinoplanError('rebase: the state belongs to a rover with another layout')
    out = RoverState(model, state.xs.copy(), state.xi.copy())
    ratio = state.model.physics.dt / model.physics.dt
    for k in (L.I_GRACE_L, L.I_GRACE_R):
        out.xi[k] = int(round(out.xi[k] * ratio))
    return out
