"""Deformable soil: Newton dynamics of the displaced particles of a deformable region.

Each particle of :class:`~rover_kinoplan.terrain.ParticleNetwork` is tied to its rest position
by an anchor spring–damper preloaded with the particle weight (so the unloaded terrain is in
exact equilibrium: gravity and preload cancel at rest) and to its neighbours by visco-elastic
edges.  Only *active* particles are simulated; they live in a fixed-capacity table inside the
state (index, position, velocity), which keeps state copies cheap for search branches.

- A particle is activated when a wheel first touches its sphere (:mod:`.contact`) or when an
  active neighbour pulls it through an edge harder than ``particle_wake_force``.
- An inactive neighbour is treated as fixed at its rest position.
- A particle that is untouched this step, within ``particle_rest_disp`` of its rest position and
  slower than ``particle_rest_speed`` is retired (snapped back to rest, slot freed).
"""

from __future__ import annotations

import math

from numba import njit

from rover_kinoplan.physics.contact import activate_particle
from rover_kinoplan.physics.layout import (I_NACTIVE, I_PART, P_G, P_OFF_PART, P_REST_DISP,
                                           P_REST_SPEED, P_WAKE_FORCE, PA_C, PA_K, PA_M,
                                           PT_SIZE)


@njit(cache=True, inline='always')
def soil_step(P, ter, work, xs, xi, dt):
    """Advance the active particles by one semi-implicit Euler step.

    :param P: model parameters
    :param ter: the packed terrain; its particle network: ``part`` (p, 6) rest x, y, z [m],
        mass [kg], anchor stiffness [N/m], damping [N*s/m]; ``adj_ptr`` (p + 1,) CSR row
        pointers into ``adj`` (2e, 2) neighbour particle, edge index; ``edges`` (e, 3) rest
        length [m], stiffness [N/m], damping [N*s/m]
    :param work: the step's scratch: ``scratch`` (p,) particle → slot map (kept consistent
        with the table); ``pf`` (capacity, 4) wheel reaction forces on the slots [N] in
        columns 0..2 (column 3 is scratch), cleared on return; ``ptouch`` (capacity,) 1 where
        a wheel touched the slot this step (cleared)
    :param xs: float state; ``xi`` int state
    :param dt: step [s]
    """
    part, adj_ptr, adj, edges = ter.part, ter.adj_ptr, ter.adj, ter.edges
    scratch, pf, ptouch = work.scratch, work.pf, work.ptouch
    g = P[P_G]
    op = int(P[P_OFF_PART])
    wake = P[P_WAKE_FORCE]
    # pass 1: forces on every active slot (the table may grow while waking neighbours)
    i = 0
    while i < xi[I_NACTIVE]:
        p = xi[I_PART + i]
        o = op + PT_SIZE * i
        m = part[p, PA_M]
        k = part[p, PA_K]
        c = part[p, PA_C]
        fx = pf[i, 0] - k * (xs[o] - part[p, 0]) - c * xs[o + 3]
        fy = pf[i, 1] - k * (xs[o + 1] - part[p, 1]) - c * xs[o + 4]
        fz = pf[i, 2] - k * (xs[o + 2] - part[p, 2]) - c * xs[o + 5]
        fz += m * g        # anchor preload = particle weight ...
        fz -= m * g        # ... balancing gravity exactly at rest
        dsum = c           # damping coefficients acting on this particle's own velocity
        for e in range(adj_ptr[p], adj_ptr[p + 1]):
            q = adj[e, 0]
            ei = adj[e, 1]
            sq = scratch[q]
            if sq >= 0:
                oq = op + PT_SIZE * sq
                qx, qy, qz = xs[oq], xs[oq + 1], xs[oq + 2]
                qvx, qvy, qvz = xs[oq + 3], xs[oq + 4], xs[oq + 5]
            else:
                qx, qy, qz = part[q, 0], part[q, 1], part[q, 2]
                qvx, qvy, qvz = 0.0, 0.0, 0.0
            dx = qx - xs[o]
            dy = qy - xs[o + 1]
            dz = qz - xs[o + 2]
            ln = math.sqrt(dx * dx + dy * dy + dz * dz)
            if ln < 1e-12:
                continue
            dx /= ln
            dy /= ln
            dz /= ln
            rate = (qvx - xs[o + 3]) * dx + (qvy - xs[o + 4]) * dy + (qvz - xs[o + 5]) * dz
            f = edges[ei, 1] * (ln - edges[ei, 0]) + edges[ei, 2] * rate
            fx += f * dx
            fy += f * dy
            fz += f * dz
            dsum += edges[ei, 2]
            if sq < 0 and abs(f) > wake:
                activate_particle(P, ter, work, xs, xi, q)
        pf[i, 0] = fx
        pf[i, 1] = fy
        pf[i, 2] = fz
        pf[i, 3] = dsum
        i += 1
    # pass 2: integrate, velocities first, then positions.  The damping of the particle's own
    # velocity is taken implicitly (v' = (v + h/m (F + D v)) / (1 + h D / m), D = the sum of
    # its damper constants): explicit damping of a light particle with eight damped edges would
    # exceed the stability bound h D / m < 2 at the default step.
    n = xi[I_NACTIVE]
    for i in range(n):
        p = xi[I_PART + i]
        o = op + PT_SIZE * i
        hm = dt / part[p, PA_M]
        dd = pf[i, 3]
        den = 1.0 / (1.0 + hm * dd)
        for k in range(3):
            v = xs[o + 3 + k]
            v = (v + hm * (pf[i, k] + dd * v)) * den
            xs[o + 3 + k] = v
            xs[o + k] += v * dt
            pf[i, k] = 0.0
        pf[i, 3] = 0.0
    # pass 3: retire particles back at rest (from the end so that moves stay deterministic)
    eps_x = P[P_REST_DISP]
    eps_v = P[P_REST_SPEED]
    for i in range(n - 1, -1, -1):
        p = xi[I_PART + i]
        o = op + PT_SIZE * i
        touched = ptouch[i]
        ptouch[i] = 0
        if touched != 0:
            continue
        dx = xs[o] - part[p, 0]
        dy = xs[o + 1] - part[p, 1]
        dz = xs[o + 2] - part[p, 2]
        v2 = xs[o + 3] ** 2 + xs[o + 4] ** 2 + xs[o + 5] ** 2
        if dx * dx + dy * dy + dz * dz < eps_x * eps_x and v2 < eps_v * eps_v:
            last = xi[I_NACTIVE] - 1
            scratch[p] = -1
            if i != last:
                ol = op + PT_SIZE * last
                for k in range(PT_SIZE):
                    xs[o + k] = xs[ol + k]
                q = xi[I_PART + last]
                xi[I_PART + i] = q
                scratch[q] = i
                ptouch[i] = ptouch[last]
                ptouch[last] = 0
            xi[I_NACTIVE] = last
