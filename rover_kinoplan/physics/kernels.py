"""Compiled step and rollout kernels (numba, ``cache=True``): the whole per-step physics.

Signatures (all arguments numpy arrays or scalars, so a planner's own ``@njit`` loop may call
them directly; ``TerrainArrays.args`` is the terrain tuple in this order)::

    step_kernel(P, tp, sph, sphi, part, adj_ptr, adj, edges, obs, obs_fine, scratch,
                xs, xi, u)                                   -> None   (one δt, in place)
    rollout_kernel(P, tp, sph, sphi, part, adj_ptr, adj, edges, obs, obs_fine, scratch,
                   xs, xi, U, check, stop, log, viol, peak)   -> int    (ticks simulated)

- ``P`` model parameters (float64, :mod:`.layout` ``P_*``); ``xs``/``xi`` the float/int state
- ``tp`` (T_SIZE,) terrain scalars; ``sph`` (n, 7) sphere centre, μ_s, μ_k and two
  neighbourhood bounds (see :mod:`.world`); ``sphi`` (n, 3) valid, sticky, particle index;
  ``part`` (p, 6); ``adj_ptr`` (p+1,), ``adj`` (2e, 2), ``edges`` (e, 3) the particle network;
  ``obs`` (m, 8), ``obs_fine`` (f + v, 3) obstacle discs and footprints;
  ``scratch`` (p,) int64 particle→slot map, all −1 between steps (single-threaded use)
- ``u`` (2·n_a,) wheel torques [N·m] (FL, FR, ML, MR, ...); ``U`` (k, 2·n_a) per control tick
- ``check``: evaluate the constraints after every step (slip: after every control tick, on
  its tick mean, :mod:`.tick_slip`); ``stop``: return at the first violation; ``log`` (k+1,
  15) rows in ``TRAJECTORY_COLUMNS`` order (or shape (0, 15) for none); ``viol``
  (N_VIOLATIONS, 3): first (t, value, limit) per constraint, t = −1 where none; ``peak`` (4,):
  largest tick-mean |slip_long|, |slip_lat|, then the largest per-step ones [m/s] (with
  ``check``)

One step (semi-implicit Euler at δt): gravity, chassis spring–dampers, wheel contacts and
friction, obstacle push, wheel spin dynamics (I·θ̈ = u + T_y, or held at zero when braked),
rigid-body integration of body and axles, soil particles, then the body outputs.

The helpers a step calls (contact, obstacles, rigid-body and chassis code, and the per-tick
controller helpers of :mod:`rover_kinoplan.planning.motion`) are compiled with
``inline='always'``, and ``step_core``, ``eval_constraints`` and ``slip_accumulate`` (the
per-step entry points) with ``_nrt=False``: they allocate nothing, and numba's reference
counting otherwise wraps every array handed to a helper in a pair of atomic updates — a
helper with eight array arguments cost 78 ns per call against 0.4 ns without (measured in
a compiled loop), and a step makes dozens of such calls.  Without reference counting a
step runs about twice as fast, with bit-identical results.  (``_nrt`` is a numba compile
option without a public name; numba is pinned in requirements.txt.)  The numba cache is
keyed by the kernel sources (:mod:`rover_kinoplan.numba_cache`), so a cached caller never
keeps an edited helper inlined.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from rover_kinoplan.physics.chassis import chassis_forces
from rover_kinoplan.physics.constraints_kernel import eval_constraints
from rover_kinoplan.physics.contact import MAX_PATCH, wheel_contact
from rover_kinoplan.physics.layout import (B_OMEGA, B_PITCH, B_ROLL, B_V, B_YAW, I_BRAKE,
                                           I_NACTIVE, I_PART, MAX_AXLES, P_AXLE_IXX,
                                           P_AXLE_IYY, P_AXLE_IZZ, P_AXLE_M, P_BODY_IXX,
                                           P_BODY_IYY, P_BODY_IZZ, P_BODY_M, P_CAPACITY, P_DT,
                                           P_G, P_N_AXLES, P_OFF_BOUT, P_OFF_SPIN,
                                           P_SLIP_LAT_MAX, P_SLIP_LONG_MAX, P_STEPS_PER_TICK,
                                           P_WHEEL_I, RB, RB_P, RB_V, RB_W, S_AXLE, S_BODY,
                                           S_T)
from rover_kinoplan.physics.obstacles import wheel_obstacles
from rover_kinoplan.physics.rigid import euler_zyx, integrate_body, quat_to_rot
from rover_kinoplan.physics.soil import soil_step
from rover_kinoplan.physics.tick_slip import slip_accumulate, tick_slip_check


@njit(cache=True)
def make_work(P):
    """Allocate the per-call scratch arrays of :func:`step_core`."""
    cap = int(P[P_CAPACITY])
    rot = np.zeros((MAX_AXLES + 1, 3, 3))
    ft = np.zeros((MAX_AXLES + 1, 6))
    pf = np.zeros((cap, 4))
    ptouch = np.zeros(cap, dtype=np.int64)
    plist = np.zeros(MAX_PATCH, dtype=np.int64)
    return rot, ft, pf, ptouch, plist


@njit(cache=True, inline='always')
def update_outputs(P, xs, Rb):
    """Refresh the body outputs v, ω, yaw, roll, pitch from the body state."""
    ob = int(P[P_OFF_BOUT])
    v = (xs[S_BODY + RB_V] * Rb[0, 0] + xs[S_BODY + RB_V + 1] * Rb[1, 0]
         + xs[S_BODY + RB_V + 2] * Rb[2, 0])
    yaw, roll, pitch = euler_zyx(Rb)
    xs[ob + B_V] = v
    xs[ob + B_OMEGA] = xs[S_BODY + RB_W + 2]
    xs[ob + B_YAW] = yaw
    xs[ob + B_ROLL] = roll
    xs[ob + B_PITCH] = pitch


# no reference counting: see the module docstring of physics.kernels
@njit(cache=True, _nrt=False)
def step_core(P, tp, sph, sphi, part, adj_ptr, adj, edges, obs, obs_fine, scratch, xs, xi, u,
              rot, ft, pf, ptouch, plist):
    """One δt in place (see the module docstring); the last five arguments are scratch."""
    na = int(P[P_N_AXLES])
    dt = P[P_DT]
    g = P[P_G]
    ospin = int(P[P_OFF_SPIN])
    for i in range(xi[I_NACTIVE]):
        scratch[xi[I_PART + i]] = i
    quat_to_rot(xs, S_BODY, rot[0])
    for a in range(na):
        quat_to_rot(xs, S_AXLE + RB * a, rot[a + 1])
    for b in range(na + 1):
        for k in range(6):
            ft[b, k] = 0.0
    ft[0, 2] = -P[P_BODY_M] * g
    for a in range(na):
        ft[a + 1, 2] = -P[P_AXLE_M] * g
    for a in range(na):
        chassis_forces(P, xs, a, rot[0], rot[a + 1], ft[0, 0:3], ft[0, 3:6],
                       ft[a + 1, 0:3], ft[a + 1, 3:6])
    for w in range(2 * na):
        a = w // 2
        Ra = rot[a + 1]
        Fa = ft[a + 1, 0:3]
        Ta = ft[a + 1, 3:6]
        ty = wheel_contact(P, tp, sph, sphi, part, scratch, xs, xi, w, Ra, Fa, Ta, pf, ptouch,
                           plist, dt)
        wheel_obstacles(P, obs, obs_fine, xs, w, Ra, Fa, Ta)
        if xi[I_BRAKE + w] != 0:
            # braked: the wheel is held to the axle, which takes the whole contact torque
            xs[ospin + 2 * w + 1] = 0.0
        else:
            # free wheel: T_y spins the wheel; the motor reaction -u acts on the axle
            rate = xs[ospin + 2 * w + 1] + (u[w] + ty) / P[P_WHEEL_I] * dt
            xs[ospin + 2 * w + 1] = rate
            xs[ospin + 2 * w] += rate * dt
            for k in range(3):
                Ta[k] -= (ty + u[w]) * Ra[k, 1]
    integrate_body(xs, S_BODY, P[P_BODY_M], P[P_BODY_IXX], P[P_BODY_IYY], P[P_BODY_IZZ],
                   ft[0, 0:3], ft[0, 3:6], dt, rot[0])
    for a in range(na):
        integrate_body(xs, S_AXLE + RB * a, P[P_AXLE_M], P[P_AXLE_IXX], P[P_AXLE_IYY],
                       P[P_AXLE_IZZ], ft[a + 1, 0:3], ft[a + 1, 3:6], dt, rot[a + 1])
    if xi[I_NACTIVE] > 0:
        soil_step(P, part, adj_ptr, adj, edges, scratch, xs, xi, pf, ptouch, dt)
    for i in range(xi[I_NACTIVE]):
        scratch[xi[I_PART + i]] = -1
    xs[S_T] += dt
    quat_to_rot(xs, S_BODY, rot[0])
    update_outputs(P, xs, rot[0])


@njit(cache=True)
def step_kernel(P, tp, sph, sphi, part, adj_ptr, adj, edges, obs, obs_fine, scratch, xs, xi,
                u):
    """One δt in place; allocates its scratch (use :func:`rollout_kernel` for many steps)."""
    rot, ft, pf, ptouch, plist = make_work(P)
    step_core(P, tp, sph, sphi, part, adj_ptr, adj, edges, obs, obs_fine, scratch, xs, xi, u,
              rot, ft, pf, ptouch, plist)


@njit(cache=True, inline='always')
def log_row(P, xs, u, row):
    """Write one ``TRAJECTORY_COLUMNS`` row (15,) of state ``xs`` with torques ``u``."""
    ob = int(P[P_OFF_BOUT])
    row[0] = xs[S_T]
    row[1] = xs[S_BODY + RB_P]
    row[2] = xs[S_BODY + RB_P + 1]
    row[3] = xs[S_BODY + RB_P + 2]
    row[4] = xs[ob + B_YAW]
    row[5] = xs[ob + B_ROLL]
    row[6] = xs[ob + B_PITCH]
    row[7] = xs[ob + B_V]
    row[8] = xs[ob + B_OMEGA]
    n = min(u.shape[0], row.shape[0] - 9)
    for k in range(row.shape[0] - 9):
        row[9 + k] = u[k] if k < n else 0.0


@njit(cache=True)
def rollout_kernel(P, tp, sph, sphi, part, adj_ptr, adj, edges, obs, obs_fine, scratch, xs,
                   xi, U, check, stop, log, viol, peak):
    """Simulate ``U.shape[0]`` control ticks (zero-order hold) in place.

    :return: number of ticks completed (less than ``U.shape[0]`` only when stopped by a
        violation)
    """
    rot, ft, pf, ptouch, plist = make_work(P)
    nsub = int(P[P_STEPS_PER_TICK])
    k = U.shape[0]
    acc = np.zeros((3, 2 * int(P[P_N_AXLES])))
    mean = np.zeros(2)
    for c in range(viol.shape[0]):
        viol[c, 0] = -1.0
    for c in range(peak.shape[0]):
        peak[c] = 0.0
    record = log.shape[0] > 0
    for tick in range(k):
        u = U[tick]
        if record:
            log_row(P, xs, u, log[tick])
        for s in range(nsub):
            step_core(P, tp, sph, sphi, part, adj_ptr, adj, edges, obs, obs_fine, scratch,
                      xs, xi, u, rot, ft, pf, ptouch, plist)
            if check:
                first = eval_constraints(P, tp, sph, sphi, obs, obs_fine, xs, xi, u, rot, viol)
                slip_accumulate(P, xs, acc, peak)
                if stop and first >= 0:
                    if record:
                        log_row(P, xs, u, log[tick + 1])
                    return tick + 1
        if check:
            code = tick_slip_check(acc, P[P_SLIP_LONG_MAX], P[P_SLIP_LAT_MAX], xs[S_T], mean,
                                   viol, peak)
            if stop and code >= 0:
                if record:
                    log_row(P, xs, u, log[tick + 1])
                return tick + 1
    if record:
        log_row(P, xs, U[k - 1] * 0.0 if k > 0 else np.zeros(1), log[k])
    return k
