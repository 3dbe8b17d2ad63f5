"""Total mechanical energy of a simulated state (validation of the integrator and the forces).

Sum of: kinetic energy of the body and the axles (translation + rotation) and of the wheel
spins; gravity of the bodies; the chassis springs (pivot ½dᵀKd plus the preload term
preload·d_z, torsional ½kθ² plus the limit springs); the contact springs ½k_cδ² of every
touching sphere; the soil particles (kinetic, anchor and edge springs; gravity and the anchor
preload cancel exactly).  Dampers and friction dissipate; with all of them zero this energy is
conserved by the dynamics, so its drift measures the integrator (symplectic Euler: bounded
oscillation, no secular drift).  The torsional potential uses the same small-angle reading of
the ZYX angles as :mod:`.chassis`, so it is exact only for small joint angles.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rover_kinoplan.physics.layout import (I_NACTIVE, I_PART, P_AXLE_IXX, P_AXLE_IYY,
                                           P_AXLE_IZZ, P_AXLE_M, P_AXLE_X, P_AXLE_Z,
                                           P_BODY_IXX, P_BODY_IYY, P_BODY_IZZ, P_BODY_M,
                                           P_G, P_K_CONTACT, P_K_LIMIT,
                                           P_K_PITCH, P_K_PIV_H, P_K_PIV_V, P_K_ROLL, P_K_STEER,
                                           P_K_YAW, P_LIM_PITCH, P_LIM_ROLL, P_N_AXLES,
                                           P_OFF_PART, P_OFF_SPIN, P_PHI_MAX, P_PRELOAD,
                                           P_WHEEL_I, P_WHEEL_R, PA_K, PA_M, PT_SIZE, RB, RB_P,
                                           RB_V, RB_W, S_AXLE, S_BODY, SPI_PART, SPI_VALID,
                                           T_NX, T_NY, T_RES, T_SPHERE_R, T_X0, T_Y0)
from rover_kinoplan.physics.contact import wheel_centre
from rover_kinoplan.physics.rigid import quat_to_rot


@njit(cache=True)
def _rigid_ke(xs, o, m, ixx, iyy, izz, R):
    quat_to_rot(xs, o, R)
    v2 = xs[o + RB_V] ** 2 + xs[o + RB_V + 1] ** 2 + xs[o + RB_V + 2] ** 2
    wx, wy, wz = xs[o + RB_W], xs[o + RB_W + 1], xs[o + RB_W + 2]
    bx = R[0, 0] * wx + R[1, 0] * wy + R[2, 0] * wz
    by = R[0, 1] * wx + R[1, 1] * wy + R[2, 1] * wz
    bz = R[0, 2] * wx + R[1, 2] * wy + R[2, 2] * wz
    return 0.5 * m * v2 + 0.5 * (ixx * bx * bx + iyy * by * by + izz * bz * bz)


@njit(cache=True)
def _lim(a, lim):
    if a > lim:
        return a - lim
    if a < -lim:
        return a + lim
    return 0.0


@njit(cache=True)
def total_energy(P, ter, xs, xi):
    """Total mechanical energy of the state [J] (see the module docstring).

    :param P: model parameters; ``ter`` the packed terrain; ``xs``/``xi`` the state

    :return: (total, kinetic, gravity, chassis, contact, soil) [J]
    """
    tp, sph, sphi, part, adj, edges = ter.tp, ter.sph, ter.sphi, ter.part, ter.adj, ter.edges
    adj_ptr = ter.adj_ptr
    na = int(P[P_N_AXLES])
    g = P[P_G]
    Rb = np.zeros((3, 3))
    Ra = np.zeros((3, 3))
    ke = _rigid_ke(xs, S_BODY, P[P_BODY_M], P[P_BODY_IXX], P[P_BODY_IYY], P[P_BODY_IZZ], Rb)
    grav = P[P_BODY_M] * g * xs[S_BODY + RB_P + 2]
    chassis = 0.0
    contact = 0.0
    ospin = int(P[P_OFF_SPIN])
    op = int(P[P_OFF_PART])
    scratch = {}
    for i in range(xi[I_NACTIVE]):
        scratch[xi[I_PART + i]] = i
    for a in range(na):
        oa = S_AXLE + RB * a
        ke += _rigid_ke(xs, oa, P[P_AXLE_M], P[P_AXLE_IXX], P[P_AXLE_IYY], P[P_AXLE_IZZ], Ra)
        grav += P[P_AXLE_M] * g * xs[oa + RB_P + 2]
        # pivot
        rx, rz = P[P_AXLE_X + a], P[P_AXLE_Z]
        d = np.zeros(3)
        for k in range(3):
            d[k] = xs[oa + RB_P + k] - (xs[S_BODY + RB_P + k] + Rb[k, 0] * rx + Rb[k, 2] * rz)
        d0 = Rb[0, 0] * d[0] + Rb[1, 0] * d[1] + Rb[2, 0] * d[2]
        d1 = Rb[0, 1] * d[0] + Rb[1, 1] * d[1] + Rb[2, 1] * d[2]
        d2 = Rb[0, 2] * d[0] + Rb[1, 2] * d[1] + Rb[2, 2] * d[2]
        chassis += 0.5 * P[P_K_PIV_H] * (d0 * d0 + d1 * d1) + 0.5 * P[P_K_PIV_V] * d2 * d2 \
            + P[P_PRELOAD] * d2
        # torsion
        Rr = Rb.T @ Ra
        yaw = math.atan2(Rr[1, 0], Rr[0, 0])
        pitch = math.asin(max(-1.0, min(1.0, -Rr[2, 0])))
        roll = math.atan2(Rr[2, 1], Rr[2, 2])
        kl = P[P_K_LIMIT]
        chassis += 0.5 * P[P_K_ROLL] * roll * roll + 0.5 * kl * _lim(roll, P[P_LIM_ROLL]) ** 2
        chassis += 0.5 * P[P_K_PITCH] * pitch * pitch \
            + 0.5 * kl * _lim(pitch, P[P_LIM_PITCH]) ** 2
        if a == 0:
            chassis += 0.5 * P[P_K_STEER] * yaw * yaw + 0.5 * kl * _lim(yaw, P[P_PHI_MAX]) ** 2
        else:
            chassis += 0.5 * P[P_K_YAW] * yaw * yaw
        # wheels: spin energy and contact springs
        for side in range(2):
            w = 2 * a + side
            ke += 0.5 * P[P_WHEEL_I] * xs[ospin + 2 * w + 1] ** 2
            nx_, ny_, nz_ = Ra[0, 1], Ra[1, 1], Ra[2, 1]
            cx, cy, cz = wheel_centre(P, xs, w, Ra)
            rad = P[P_WHEEL_R]
            rs = tp[T_SPHERE_R]
            res = tp[T_RES]
            nxg = int(tp[T_NX])
            j0 = max(0, int(math.floor((cx - rad - rs - tp[T_X0]) / res)))
            j1 = min(nxg - 1, int(math.ceil((cx + rad + rs - tp[T_X0]) / res)))
            i0 = max(0, int(math.floor((cy - rad - rs - tp[T_Y0]) / res)))
            i1 = min(int(tp[T_NY]) - 1, int(math.ceil((cy + rad + rs - tp[T_Y0]) / res)))
            for i in range(i0, i1 + 1):
                for j in range(j0, j1 + 1):
                    k = i * nxg + j
                    if sphi[k, SPI_VALID] == 0:
                        continue
                    p = sphi[k, SPI_PART]
                    if p >= 0 and p in scratch:
                        so = op + PT_SIZE * scratch[p]
                        sx, sy, sz = xs[so], xs[so + 1], xs[so + 2]
                    else:
                        sx, sy, sz = sph[k, 0], sph[k, 1], sph[k, 2]
                    dx, dy, dz = sx - cx, sy - cy, sz - cz
                    h = dx * nx_ + dy * ny_ + dz * nz_
                    px, py, pz = dx - h * nx_, dy - h * ny_, dz - h * nz_
                    rho = math.sqrt(px * px + py * py + pz * pz)
                    if rho <= rad:
                        dist = abs(h)
                    else:
                        s = rad / rho
                        ex = cx + px * s - sx
                        ey = cy + py * s - sy
                        ez = cz + pz * s - sz
                        dist = math.sqrt(ex * ex + ey * ey + ez * ez)
                    pen = rs - dist
                    if pen > 0.0:
                        contact += 0.5 * P[P_K_CONTACT] * pen * pen
    soil = 0.0
    for i in range(xi[I_NACTIVE]):
        p = xi[I_PART + i]
        o = op + PT_SIZE * i
        m = part[p, PA_M]
        soil += 0.5 * m * (xs[o + 3] ** 2 + xs[o + 4] ** 2 + xs[o + 5] ** 2)
        u2 = 0.0
        for k in range(3):
            u2 += (xs[o + k] - part[p, k]) ** 2
        soil += 0.5 * part[p, PA_K] * u2
        for e in range(adj_ptr[p], adj_ptr[p + 1]):
            q = adj[e, 0]
            ei = adj[e, 1]
            if q in scratch:
                if q < p:
                    continue          # counted once, from its lower-index end
                oq = op + PT_SIZE * scratch[q]
                qx, qy, qz = xs[oq], xs[oq + 1], xs[oq + 2]
            else:
                qx, qy, qz = part[q, 0], part[q, 1], part[q, 2]
            ln = math.sqrt((qx - xs[o]) ** 2 + (qy - xs[o + 1]) ** 2 + (qz - xs[o + 2]) ** 2)
            soil += 0.5 * edges[ei, 1] * (ln - edges[ei, 0]) ** 2
    total = ke + grav + chassis + contact + soil
    return total, ke, grav, chassis, contact, soil
