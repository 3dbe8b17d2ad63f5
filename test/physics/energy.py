"""Total mechanical energy of a simulated state (validation of the integrator and the forces).

Sum of: kinetic energy of the body and the axles (translation + rotation) and of the wheel
spins; gravity of the bodies; the chassis springs (pivot ½dᵀKd plus the preload term
preload·d_z, torsional ½kθ² plus the limit springs); the wheel–ground springs: ½k_c·δ² of a
wheel on rigid ground, and on soil the elastic energy of the Winkler columns under it,
b·k_s·∫z²/2 dx over the chord (:mod:`rover_kinoplan.physics.contact`, integrated here with a
64-point midpoint rule, independent of the kernel's Gauss rule).  Dampers and friction
dissipate; with all of them zero this energy is conserved by the dynamics, so its drift
measures the integrator (symplectic Euler: bounded oscillation, no secular drift).  The
torsional potential uses the same small-angle reading of the ZYX angles as :mod:`.chassis`,
so it is exact only for small joint angles.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rover_kinoplan.physics.contact import disc_contact, wheel_centre
from rover_kinoplan.physics.layout import (P_AXLE_IXX, P_AXLE_IYY, P_AXLE_IZZ, P_AXLE_M,
                                           P_AXLE_X, P_AXLE_Z, P_BODY_IXX, P_BODY_IYY,
                                           P_BODY_IZZ, P_BODY_M, P_G, P_K_CONTACT, P_K_LIMIT,
                                           P_K_PITCH, P_K_PIV_H, P_K_PIV_V, P_K_ROLL,
                                           P_K_STEER, P_K_YAW, P_LIM_PITCH, P_LIM_ROLL,
                                           P_N_AXLES, P_OFF_SPIN, P_PHI_MAX, P_PRELOAD,
                                           P_WHEEL_I, P_WHEEL_R, P_WHEEL_W, RB, RB_P, RB_V,
                                           RB_W, S_AXLE, S_BODY, SF_SOIL_K)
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
def soil_energy(rad, b, ks, pen, n=64):
    """Elastic energy b·k_s·∫z²/2 dx of the columns under a wheel sunk ``pen`` [m] [J]."""
    pen = min(pen, rad)
    half = math.sqrt(max(0.0, 2.0 * rad * pen - pen * pen))
    e = 0.0
    for i in range(n):
        x = -half + (i + 0.5) * 2.0 * half / n
        z = pen - (rad - math.sqrt(max(0.0, rad * rad - x * x)))
        if z > 0.0:
            e += 0.5 * z * z * 2.0 * half / n
    return b * ks * e


@njit(cache=True)
def total_energy(P, ter, xs, xi):
    """Total mechanical energy of the state [J] (see the module docstring).

    :param P: model parameters; ``ter`` the packed terrain; ``xs``/``xi`` the state
    :return: (total, kinetic, gravity, chassis, ground springs) [J]
    """
    na = int(P[P_N_AXLES])
    g = P[P_G]
    Rb = np.zeros((3, 3))
    Ra = np.zeros((3, 3))
    ke = _rigid_ke(xs, S_BODY, P[P_BODY_M], P[P_BODY_IXX], P[P_BODY_IYY], P[P_BODY_IZZ], Rb)
    grav = P[P_BODY_M] * g * xs[S_BODY + RB_P + 2]
    chassis = 0.0
    ground = 0.0
    ospin = int(P[P_OFF_SPIN])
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
        # wheels: spin energy and the ground springs
        for side in range(2):
            w = 2 * a + side
            ke += 0.5 * P[P_WHEEL_I] * xs[ospin + 2 * w + 1] ** 2
            cx, cy, cz = wheel_centre(P, xs, w, Ra)
            pen, _, _, _, _, _, _, k = disc_contact(ter, cx, cy, cz, Ra[0, 1], Ra[1, 1],
                                                    Ra[2, 1], P[P_WHEEL_R])
            if k < 0 or pen <= 0.0:
                continue
            ks = ter.surf[k, SF_SOIL_K]
            if ks > 0.0:
                ground += soil_energy(P[P_WHEEL_R], P[P_WHEEL_W], ks, pen)
            else:
                ground += 0.5 * P[P_K_CONTACT] * pen * pen
    total = ke + grav + chassis + ground
    return total, ke, grav, chassis, ground
