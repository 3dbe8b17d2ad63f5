"""The physics time step, compiled (numba, ``cache=True``): one δt of the whole rover in place.

(Not ``step.py``: that name would be shadowed by ``physics.step``, the API's one-step function.)

Compiled code takes three kinds of argument:

- ``P`` (P_SIZE,) float64 model parameters (:mod:`.layout` ``P_*`` slots); ``xs`` / ``xi``
  the float / int state (:mod:`.layout`);
- ``ter``: the packed terrain, one :class:`~.world.KernelTerrain` named tuple of arrays,
  read-only (shared by every thread);
- ``work``: the per-loop scratch, one :class:`Work` named tuple made by :func:`make_work`
  (never shared between threads).

One step (semi-implicit Euler at δt): gravity, chassis spring–dampers, wheel contacts and
friction (rigid or soil, :mod:`.contact`), obstacle push, wheel spin dynamics (I·θ̈ = u + T_y,
or held at zero when braked), rigid-body integration of body and axles, then the body
outputs.  A control
tick of steps with the constraint checks is :func:`.tick.control_tick`.

The helpers a step calls (contact, obstacles, rigid-body and chassis code) are compiled with
``inline='always'`` (so is :func:`.tick.control_tick`, into each loop that runs it), and the
per-step entry points (:func:`step_core`, :func:`.constraints.eval_constraints`,
:func:`.constraints.slip_accumulate`) with ``_nrt=False``: they allocate nothing, and numba's
reference counting otherwise wraps every array handed to a helper in a pair of atomic
updates, which made a step about twice as slow with bit-identical results.  (``_nrt`` is a
numba compile option without a public name; numba is pinned in requirements.txt, and
``test/physics/test_compile_options.py`` guards the option.)  The numba cache is keyed by the
kernel sources (:mod:`rover_kinoplan.numba_cache`), so a cached caller never keeps an edited
helper inlined.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from rover_kinoplan.physics.chassis import chassis_forces
from rover_kinoplan.physics.contact import wheel_contact
from rover_kinoplan.physics.layout import (B_OMEGA, B_PITCH, B_ROLL, B_V, B_YAW, I_BRAKE,
                                           MAX_AXLES, N_VIOLATIONS, P_AXLE_IXX, P_AXLE_IYY,
                                           P_AXLE_IZZ, P_AXLE_M, P_BODY_IXX, P_BODY_IYY,
                                           P_BODY_IZZ, P_BODY_M, P_DT, P_G, P_N_AXLES,
                                           P_OFF_BOUT, P_OFF_SPIN, P_SLIP_LAT_MAX,
                                           P_SLIP_LONG_MAX, P_WHEEL_I, RB, RB_P, RB_V, RB_W,
                                           S_AXLE, S_BODY, S_T)
from rover_kinoplan.physics.obstacle_contact import wheel_obstacles
from rover_kinoplan.physics.rigid import euler_zyx, integrate_body, quat_to_rot

#: slots of ``Work.limits``
LIM_SLIP_LONG, LIM_SLIP_LAT, LIM_TY_GAIN = 0, 1, 2


class Work(NamedTuple):
    """Scratch of one simulation loop (made by :func:`make_work`; one per thread).

    Step scratch: ``rot`` (MAX_AXLES + 1, 3, 3) body then axle rotation matrices; ``ft``
    (MAX_AXLES + 1, 6) force (3) [N] and torque (3) [N·m] accumulators.

    Control-tick accumulators and outputs (:func:`.tick.control_tick`): ``acc`` (3, n_w) sums
    of slip_long, slip_lat [m/s] and steps in contact; ``mean`` (2,) the tick's largest |mean|
    slips [m/s]; ``tick_slip_long`` (n_w,) each wheel's mean longitudinal slip over the last
    tick [m/s]; ``viol`` (N_VIOLATIONS, 3) first (t, value, limit) per constraint; ``peak``
    (4,) slip peaks (:data:`.constraints.PEAK_NAMES`); ``limits`` (3,): the tick-mean slip
    bounds [m/s] (default the model's) and the gain α of the per-step low-pass of the terrain
    torque (0 = no filter); ``tyf`` (n_w,) that low-passed T_y [N·m].
    """

    rot: np.ndarray
    ft: np.ndarray
    acc: np.ndarray
    mean: np.ndarray
    tick_slip_long: np.ndarray
    viol: np.ndarray
    peak: np.ndarray
    limits: np.ndarray
    tyf: np.ndarray


@njit(cache=True)
def make_work(P, viol, peak, tyf):
    """Allocate the scratch of a simulation loop.

    :param P: model parameters
    :param viol: (N_VIOLATIONS, 3) array the loop records first violations in
    :param peak: (4,) array the loop records slip peaks in
    :param tyf: (n_w,) low-passed terrain torque to keep updated (or (0,): none)
    :return: :class:`Work` with ``limits`` = the model's slip bounds and no T_y filter
    """
    nw = 2 * int(P[P_N_AXLES])
    limits = np.zeros(3)
    limits[LIM_SLIP_LONG] = P[P_SLIP_LONG_MAX]
    limits[LIM_SLIP_LAT] = P[P_SLIP_LAT_MAX]
    return Work(np.zeros((MAX_AXLES + 1, 3, 3)), np.zeros((MAX_AXLES + 1, 6)),
                np.zeros((3, nw)), np.zeros(2), np.zeros(nw), viol, peak, limits, tyf)


@njit(cache=True)
def no_violations():
    """A fresh (N_VIOLATIONS, 3) violation record: none yet (t = −1)."""
    viol = np.zeros((N_VIOLATIONS, 3))
    for c in range(N_VIOLATIONS):
        viol[c, 0] = -1.0
    return viol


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


# no reference counting: see the module docstring
@njit(cache=True, _nrt=False)
def step_core(P, ter, work, xs, xi, u):
    """One δt in place (see the module docstring).

    :param u: (2·n_a,) wheel torques [N·m] (FL, FR, ML, MR, ...)
    """
    rot, ft = work.rot, work.ft
    na = int(P[P_N_AXLES])
    dt = P[P_DT]
    g = P[P_G]
    ospin = int(P[P_OFF_SPIN])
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
        ty = wheel_contact(P, ter, xs, xi, w, Ra, Fa, Ta, dt)
        wheel_obstacles(P, ter, xs, w, Ra, Fa, Ta)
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
    xs[S_T] += dt
    quat_to_rot(xs, S_BODY, rot[0])
    update_outputs(P, xs, rot[0])


@njit(cache=True)
def step_kernel(P, ter, xs, xi, u):
    """One δt in place; allocates its scratch (use :func:`.tick.rollout_kernel` for many
    steps)."""
    work = make_work(P, no_violations(), np.zeros(4), np.zeros(0))
    step_core(P, ter, work, xs, xi, u)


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
