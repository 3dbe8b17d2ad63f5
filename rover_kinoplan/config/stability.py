"""Stable-step estimate of the explicit physics (docs/DESIGN.md §4 Integration).

The physics integrates every spring–damper with semi-implicit (symplectic) Euler at
``physics.dt`` = h.  For one spring k with damping c on an effective mass m (ω² = k/m,
γ = c/m) one step maps (x, h·v) by the matrix [[1 − a, 1 − b], [−a, 1 − b]] with a = ω²h²,
b = γh: trace 2 − a − b, determinant 1 − b.  Both eigenvalues lie in the unit disc (Jury)
exactly when

    0 ≤ b ≤ 2   and   a + 2b ≤ 4,   i.e.   h ≤ h_lim = 4 / (γ + sqrt(γ² + 4ω²)),

which is ω·h < 2 without damping and γ·h < 2 without stiffness.
``test/config/test_stability.py`` checks this bound against the iteration itself.

The rover couples many such springs, so each **family** of spring–dampers is estimated on
its own with a conservative effective mass, and the step must stay below
:data:`SAFETY` · h_lim (see below).  Families and their rows (one row per direction of one
joint; the design attitude, every body frame aligned):

- ``pivot_*_h`` / ``pivot_*_v``: the pivot of each axle, x/y and z in body axes, between the
  axle centre and the body point at the same place (body mass and inertia through the lever
  arm, axle mass);
- ``roll_*`` / ``pitch_*``: the torsional joint of each axle about body x / y (body and axle
  inertia); ``yaw_*``: the middle and rear axles about z; ``steer_*``: the front axle about z;
  ``limit_stiffness``: past a joint limit the limit spring adds to roll, pitch and front yaw
  (the worst of the three, with that joint's damping);
- ``contact_*``: one normal penalty spring per wheel, vertical, at the contact point below
  the wheel (axle mass and inertia);
- ``sticky_*``: the tangential spring of one wheel's contact, longitudinal and lateral (axle
  mass and inertia, and the wheel's spin inertia for a free wheel; braked and free wheels are
  both estimated and the worse one counts).  Its stiffness and damping scale with the wheel
  load (docs/DESIGN.md §4); the estimate takes a wheel carrying :data:`STICKY_LOAD` times
  its nominal load.

Soil (a region's modulus and damping) is terrain data, not config: its springs are not
estimated here, and a divergence on soil is reported as the ``numerical`` violation.

For a family with stiffnesses k_i and dampings c_i per row and the inverse-mass matrix
W = J M⁻¹ Jᵀ of its rows, ω_i² = Σ_j √(k_i k_j)·|W_ij| and γ_i = Σ_j √(c_i c_j)·|W_ij| bound
the family's largest modal rates (Gershgorin; exact for the in-phase mode of equal joints,
e.g. every axle rolling against the body at once).

**Safety factor.**  The families act in parallel on the same bodies (an axle sits between
its pivot, its torsional joints and its wheel contacts), so the largest rate of the whole
rover exceeds each family's.  The check requires h ≤ SAFETY · h_lim with SAFETY = 0.6 (for an
undamped spring ω·h ≤ 1.2 instead of 2): two families at their bound on the same body then
still satisfy a + 2b ≤ 4 together.  ``test/physics/stability_repro.py`` measures where the
simulated rover actually diverges, one parameter at a time: the chassis joints at 0.88–1.2
h_lim (roll a little earlier than the estimate: coupling), so 0.6 keeps a margin of at least
1.45 in the step; the wheel contact much later (its normal force never pulls); the sticky
spring never diverges (its force is capped at μ_s·N) but beyond its limit it cannot hold a
braked rover on a slope.  Every parameter raised to its largest accepted value at once still
simulates finite (``test/physics/test_stability.py``).  The default physics needs at most 0.47
h_lim with 2 and 3 axles and 0.56 with 4 (the horizontal pivots, all axles in phase).

This module is pure Python (config layer): the masses and inertias come from
:class:`~.rover.RoverConfig` (the formulas the physics model packs).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from rover_kinoplan.config.physics import PhysicsConfig
from rover_kinoplan.config.rover import RoverConfig
from rover_kinoplan.errors import ConfigError

#: the configured step must not exceed this fraction of the theoretical limit h_lim
SAFETY = 0.6
#: wheel load, in nominal loads M g / (2 n_a), at which the sticky spring is estimated: the
#: load up to which its stiffness grows (``STICKY_LOAD_MAX`` of physics/contact.py)
STICKY_LOAD = 2.0


class StableStep(NamedTuple):
    """One parameter's estimate: ``(name, omega, dt_max)``.

    :param name: ``physics.<name>`` parameter
    :param omega: its rate [rad/s]: √(k/m) for a stiffness, c/m for a damping
    :param dt_max: largest step the check accepts for its joint (both its stiffness and
        damping counted, :data:`SAFETY` applied) [s]
    """

    name: str
    omega: float
    dt_max: float


class JointEstimate(NamedTuple):
    """The worst row of one spring family (what :func:`check_stable_step` reports).

    :param joint: readable name, e.g. ``'axle roll joint'``
    :param stiffness: ``physics`` name of its stiffness; ``damping`` of its damping
    :param k: stiffness of the worst row [N/m or N*m/rad]; ``c`` its damping
    :param omega: ω = √(Σ√(k_i k_j)|W_ij|) [rad/s]; ``gamma`` γ likewise from the dampings [1/s]
    :param w: the row's inverse effective mass Σ|W_ij| [1/kg or 1/(kg*m^2)]
    :param dt_limit: theoretical limit h_lim [s]; ``dt_max`` = SAFETY · h_lim [s]
    :param dt: the configured ``physics.dt`` [s]
    """

    joint: str
    stiffness: str
    damping: str
    k: float
    c: float
    omega: float
    gamma: float
    w: float
    dt_limit: float
    dt_max: float
    dt: float


def step_limit(omega: float, gamma: float) -> float:
    """Theoretical stability limit h_lim = 4 / (γ + √(γ² + 4ω²)) of semi-implicit Euler [s].

    :param omega: undamped rate √(k/m) [rad/s]
    :param gamma: damping rate c/m [1/s]
    :return: the largest stable step (inf for ω = γ = 0)
    """
    den = gamma + math.sqrt(gamma * gamma + 4.0 * omega * omega)
    return math.inf if den <= 0.0 else 4.0 / den


# ---- inverse-mass matrices of the spring families --------------------------------------
# A generalised velocity has the dofs: body v (3), body ω (3), per axle v (3), ω (3), per wheel
# spin (1).  A row is a sparse {dof: coefficient} Jacobian of one spring's relative velocity.

def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _inv_mass(rover: RoverConfig) -> list[float]:
    ib, ia = rover.body_inertia, rover.axle_inertia
    na = rover.n_axles
    inv = [1.0 / rover.body_mass] * 3 + [1.0 / i for i in ib]
    for _ in range(na):
        inv += [1.0 / rover.axle_mass] * 3 + [1.0 / i for i in ia]
    return inv + [1.0 / rover.wheel_inertia] * (2 * na)


def _body(k):
    return k


def _axle(rover, a, k):
    return 6 + 6 * a + k


def _spin(rover, w):
    return 6 + 6 * rover.n_axles + w


def _row(entries) -> dict:
    row: dict[int, float] = {}
    for dof, v in entries:
        if v != 0.0:
            row[dof] = row.get(dof, 0.0) + v
    return row


def _gram(rows, inv) -> list[list[float]]:
    return [[sum(v * inv[d] * rj.get(d, 0.0) for d, v in ri.items()) for rj in rows]
            for ri in rows]


E = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def _pivot_rows(rover, axis):
    rows = []
    for a, xa in enumerate(rover.axle_x):
        lever = _cross((xa, 0.0, rover.axle_z), E[axis])
        rows.append(_row([(_axle(rover, a, axis), 1.0), (_body(axis), -1.0)]
                         + [(_body(3 + j), -lever[j]) for j in range(3)]))
    return rows


def _torsion_rows(rover, axis, axles):
    return [_row([(_axle(rover, a, 3 + axis), 1.0), (_body(3 + axis), -1.0)]) for a in axles]


def _wheel_point(rover, w):
    side = 1.0 if w % 2 == 0 else -1.0
    return (0.0, side * rover.track / 2.0, -rover.wheel_radius)


def _contact_rows(rover):
    rows = []
    for w in range(2 * rover.n_axles):
        a = w // 2
        arm = _cross(_wheel_point(rover, w), E[2])
        rows.append(_row([(_axle(rover, a, 2), 1.0)]
                         + [(_axle(rover, a, 3 + j), arm[j]) for j in range(3)]))
    return rows


def _sticky_rows(rover, braked):
    """Tangential (x, y) velocity of each wheel's contact point.  A free wheel's contact
    torque about its axle spins the wheel (not the axle); a braked wheel is the axle's."""
    rows = []
    for w in range(2 * rover.n_axles):
        a = w // 2
        r = _wheel_point(rover, w)
        for axis in (0, 1):
            arm = _cross(r, E[axis])
            ent = [(_axle(rover, a, axis), 1.0)]
            for j in range(3):
                if braked or j != 1:
                    ent.append((_axle(rover, a, 3 + j), arm[j]))
            if not braked and axis == 0:
                ent.append((_spin(rover, w), -rover.wheel_radius))
            rows.append(_row(ent))
    return rows


def _worst(rows_k_c, inv, joint, stiffness, damping, dt) -> JointEstimate:
    """The row of largest step demand of one family: rows with their (k, c)."""
    rows = [r for r, _, _ in rows_k_c]
    W = _gram(rows, inv)
    best = None
    for i, (_, ki, ci) in enumerate(rows_k_c):
        om2 = sum(math.sqrt(ki * kj) * abs(W[i][j]) for j, (_, kj, _) in enumerate(rows_k_c))
        gam = sum(math.sqrt(ci * cj) * abs(W[i][j]) for j, (_, _, cj) in enumerate(rows_k_c))
        wsum = sum(abs(x) for x in W[i])
        lim = step_limit(math.sqrt(om2), gam)
        est = JointEstimate(joint, stiffness, damping, ki, ci, math.sqrt(om2), gam, wsum, lim,
                            SAFETY * lim, dt)
        if best is None or est.dt_limit < best.dt_limit:
            best = est
    return best


def joint_estimates(rover: RoverConfig, physics: PhysicsConfig) -> list[JointEstimate]:
    """The worst row of every spring family (module docstring), in ``PhysicsConfig`` order.

    :param rover: rover section (masses, inertias, geometry)
    :param physics: physics section (stiffnesses, dampings, δt)
    :return: one :class:`JointEstimate` per family
    """
    ph, dt = physics, physics.dt
    inv = _inv_mass(rover)
    na = rover.n_axles
    out = []
    out.append(_worst([(r, ph.contact_stiffness, ph.contact_damping)
                       for r in _contact_rows(rover)], inv, 'wheel contact',
                      'contact_stiffness', 'contact_damping', dt))
    kt, ct = STICKY_LOAD * ph.sticky_stiffness, STICKY_LOAD * ph.sticky_damping
    out.append(min((_worst([(r, kt, ct) for r in _sticky_rows(rover, braked)], inv,
                           f'sticky contact ({"braked" if braked else "free"} wheel, '
                           f'{STICKY_LOAD:g} x nominal load)',
                           'sticky_stiffness', 'sticky_damping', dt)
                    for braked in (False, True)), key=lambda e: e.dt_limit))
    hrows = [(r, ph.pivot_stiffness_h, ph.pivot_damping_h)
             for axis in (0, 1) for r in _pivot_rows(rover, axis)]
    vrows = [(r, ph.pivot_stiffness_v, ph.pivot_damping_v) for r in _pivot_rows(rover, 2)]
    # the pivot is one 3-D spring per axle: its x, y and z rows couple through the body's
    # rotation, so they are estimated together and each row reports its own parameter
    both = _gram([r for r, _, _ in hrows + vrows], inv)
    for name, lo, hi in (('h', 0, len(hrows)), ('v', len(hrows), len(hrows) + len(vrows))):
        allrows = hrows + vrows
        best = None
        for i in range(lo, hi):
            _, ki, ci = allrows[i]
            om2 = sum(math.sqrt(ki * kj) * abs(both[i][j]) for j, (_, kj, _) in
                      enumerate(allrows))
            gam = sum(math.sqrt(ci * cj) * abs(both[i][j]) for j, (_, _, cj) in
                      enumerate(allrows))
            lim = step_limit(math.sqrt(om2), gam)
            est = JointEstimate(f'axle pivot ({"horizontal" if name == "h" else "vertical"})',
                                f'pivot_stiffness_{name}', f'pivot_damping_{name}', ki, ci,
                                math.sqrt(om2), gam, sum(abs(x) for x in both[i]), lim,
                                SAFETY * lim, dt)
            if best is None or est.dt_limit < best.dt_limit:
                best = est
        out.append(best)
    every = range(na)
    out.append(_worst([(r, ph.roll_stiffness, ph.roll_damping)
                       for r in _torsion_rows(rover, 0, every)], inv, 'axle roll joint',
                      'roll_stiffness', 'roll_damping', dt))
    out.append(_worst([(r, ph.pitch_stiffness, ph.pitch_damping)
                       for r in _torsion_rows(rover, 1, every)], inv, 'axle pitch joint',
                      'pitch_stiffness', 'pitch_damping', dt))
    out.append(_worst([(r, ph.yaw_stiffness, ph.yaw_damping)
                       for r in _torsion_rows(rover, 2, range(1, na))], inv,
                      'middle/rear axle yaw joint', 'yaw_stiffness', 'yaw_damping', dt))
    out.append(_worst([(r, ph.steer_stiffness, ph.steer_damping)
                       for r in _torsion_rows(rover, 2, [0])], inv, 'front axle yaw (steering)',
                      'steer_stiffness', 'steer_damping', dt))
    kl = ph.limit_stiffness
    lim = [_worst([(r, k + kl, c) for r in _torsion_rows(rover, axis, axles)], inv,
                  f'{joint} past its limit', 'limit_stiffness', damping, dt)
           for axis, axles, k, c, joint, damping in (
               (0, every, ph.roll_stiffness, ph.roll_damping, 'axle roll joint', 'roll_damping'),
               (1, every, ph.pitch_stiffness, ph.pitch_damping, 'axle pitch joint',
                'pitch_damping'),
               (2, [0], ph.steer_stiffness, ph.steer_damping, 'front axle yaw',
                'steer_damping'))]
    out.append(min(lim, key=lambda e: e.dt_limit))
    return out


def stable_step_estimate(rover: RoverConfig, physics: PhysicsConfig) -> list[StableStep]:
    """``(parameter name, ω [rad/s], max stable δt [s])`` of every stiffness and damping.

    ω is √(k/m) for a stiffness and c/m for a damping (m the row's effective mass); the step
    bound is the one of its joint (stiffness and damping together, :data:`SAFETY` applied).

    :param rover: rover section
    :param physics: physics section
    :return: one entry per ``physics`` stiffness/damping parameter
    """
    out = []
    for e in joint_estimates(rover, physics):
        out.append(StableStep(e.stiffness, e.omega, e.dt_max))
        if e.stiffness != 'limit_stiffness':
            out.append(StableStep(e.damping, e.gamma, e.dt_max))
    return out


def check_stable_step(rover: RoverConfig, physics: PhysicsConfig) -> None:
    """Reject a rover/physics combination the physics step cannot integrate stably.

    :param rover: rover section
    :param physics: physics section
    :raises ConfigError: (INVALID_REQUEST) naming the parameter, its value, ``physics.dt`` and
        the largest stable step (and the largest stable value of the parameter at that step)
    """
    bad = [e for e in joint_estimates(rover, physics) if physics.dt > e.dt_max * (1.0 + 1e-12)]
    if not bad:
        return
    # a joint's own stiffness is blamed before the limit spring that adds to it
    own = [e for e in bad if e.stiffness != 'limit_stiffness']
    worst = max(own or bad, key=lambda e: e.dt / e.dt_max)
    raise ConfigError(stability_message(worst, physics, rover))


def _passes(rover, physics) -> bool:
    return all(physics.dt <= e.dt_max * (1.0 + 1e-12) for e in joint_estimates(rover, physics))


def largest_stable_value(rover: RoverConfig, physics: PhysicsConfig, name: str) -> float:
    """Largest value of ``physics.<name>`` the check accepts, the others as they are.

    :return: the value (relative accuracy 1e-4), or 0.0 when none is accepted
    """
    import dataclasses
    lo, hi = 0.0, max(getattr(physics, name), 1e-6)
    if not _passes(rover, dataclasses.replace(physics, **{name: lo})):
        return 0.0
    while _passes(rover, dataclasses.replace(physics, **{name: hi})):
        lo, hi = hi, 2.0 * hi
    while hi - lo > 1e-4 * hi:
        mid = 0.5 * (lo + hi)
        if _passes(rover, dataclasses.replace(physics, **{name: mid})):
            lo = mid
        else:
            hi = mid
    return lo


_UNITS = {'contact': 'N/m', 'sticky': 'N/m', 'pivot': 'N/m'}


def _unit(name: str) -> str:
    linear = name.split('_')[0] in _UNITS
    if 'damping' in name:
        return 'N*s/m' if linear else 'N*m*s/rad'
    return 'N/m' if linear else 'N*m/rad'


def stability_message(e: JointEstimate, physics: PhysicsConfig,
                      rover: RoverConfig | None = None) -> str:
    """One readable line for an unstable joint (see :func:`check_stable_step`)."""
    rover = rover or RoverConfig()
    H = e.dt / SAFETY
    # blame the term that uses up more of a + 2b <= 4: (ωH)² for the stiffness, 2γH damping
    damped = 2.0 * e.gamma * H > (e.omega * H) ** 2
    name = e.damping if damped else e.stiffness
    value = getattr(physics, name)
    unit = _unit(name)
    best = largest_stable_value(rover, physics, name)
    largest = (f'largest stable {name} at this step: {best:.3g} {unit}' if best > 0.0 else
               f'no value of {name} is stable at this step with the other parameters')
    return (f'physics.{name}: {value:.6g} {unit} is too large for the {e.joint} at '
            f'physics.dt = {e.dt:.6g} s (omega = {e.omega:.4g} rad/s, damping rate '
            f'{e.gamma:.4g} 1/s): the largest stable step is {e.dt_max:.3g} s '
            f'({SAFETY:g} x the semi-implicit Euler limit {e.dt_limit:.3g} s); {largest}')
