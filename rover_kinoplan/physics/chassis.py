"""Passive compliant chassis: spring–dampers between the main body and each axle.

The paper's hybrid model keeps the axles rigid and models the chassis links and passive
joints as discrete spring–dampers.  Here every axle a is tied to the body by

- a **pivot**: the axle centre versus its attachment point r_a on the body (body frame
  (x_a, 0, z_a)); the offset d = R_bᵀ (p_a − p_b − R_b r_a) is resisted by a diagonal
  stiffness (k_h, k_h, k_v) and damping in body axes.  The vertical spring is a suspension-like
  compliance, preloaded with the body weight share m_b·g/n_a so that the design attitude is the
  unloaded rest state, letting every axle keep its wheels on uneven ground.  The body's reaction
  acts at the axle centre, so the pair of forces has one line of action (angular momentum is
  conserved, and the forces derive from the potential ½ dᵀKd);
- three **torsional spring–dampers** on the relative attitude R_rel = R_bᵀ R_a, read as ZYX
  angles (yaw ϕ, roll, pitch) and applied about the body axes (small-angle form): roll and
  pitch are compliant with stiff limit springs past their travel; the yaw of the middle and rear
  axles is held stiffly; the front axle yaws freely (a weak centring spring) within ±φ_max,
  with a stiff limit spring outside.
"""

from __future__ import annotations

import math

from numba import njit

from rover_kinoplan.physics.layout import (P_AXLE_X, P_AXLE_Z, P_C_PITCH, P_C_PIV_H,
                                           P_C_PIV_V, P_C_ROLL, P_C_STEER, P_C_YAW, P_K_LIMIT,
                                           P_K_PITCH, P_K_PIV_H, P_K_PIV_V, P_K_ROLL,
                                           P_K_STEER, P_K_YAW, P_LIM_PITCH, P_LIM_ROLL,
                                           P_PHI_MAX, P_PRELOAD, RB, RB_P, RB_V, RB_W, S_AXLE,
                                           S_BODY)


@njit(cache=True, inline='always')
def _limit(angle, lim, k):
    """Extra restoring torque of a joint-limit spring [N*m] (zero inside ±lim)."""
    if angle > lim:
        return -k * (angle - lim)
    if angle < -lim:
        return -k * (angle + lim)
    return 0.0


@njit(cache=True, inline='always')
def chassis_forces(P, xs, a, Rb, Ra, Fb, Tb, Fa, Ta):
    """Accumulate the pivot and joint forces between the body and axle ``a``.

    :param P: model parameters
    :param xs: state vector
    :param a: axle index (0 = front)
    :param Rb: body rotation (3, 3); ``Ra`` the axle's
    :param Fb: (3,) body force accumulator [N]; ``Tb`` (3,) body torque about its centre [N*m]
    :param Fa: (3,) axle force accumulator [N]; ``Ta`` (3,) axle torque [N*m]
    """
    ob = S_BODY
    oa = S_AXLE + RB * a
    rx = P[P_AXLE_X + a]
    rz = P[P_AXLE_Z]
    # attachment point of the pivot on the body, world axes
    ax = xs[ob + RB_P] + Rb[0, 0] * rx + Rb[0, 2] * rz
    ay = xs[ob + RB_P + 1] + Rb[1, 0] * rx + Rb[1, 2] * rz
    az = xs[ob + RB_P + 2] + Rb[2, 0] * rx + Rb[2, 2] * rz
    px, py, pz = xs[oa + RB_P], xs[oa + RB_P + 1], xs[oa + RB_P + 2]
    dwx, dwy, dwz = px - ax, py - ay, pz - az
    # velocity of the axle centre relative to the body point at the same place
    bwx, bwy, bwz = xs[ob + RB_W], xs[ob + RB_W + 1], xs[ob + RB_W + 2]
    lx = px - xs[ob + RB_P]
    ly = py - xs[ob + RB_P + 1]
    lz = pz - xs[ob + RB_P + 2]
    vwx = xs[oa + RB_V] - (xs[ob + RB_V] + bwy * lz - bwz * ly)
    vwy = xs[oa + RB_V + 1] - (xs[ob + RB_V + 1] + bwz * lx - bwx * lz)
    vwz = xs[oa + RB_V + 2] - (xs[ob + RB_V + 2] + bwx * ly - bwy * lx)
    # into body axes
    d0 = Rb[0, 0] * dwx + Rb[1, 0] * dwy + Rb[2, 0] * dwz
    d1 = Rb[0, 1] * dwx + Rb[1, 1] * dwy + Rb[2, 1] * dwz
    d2 = Rb[0, 2] * dwx + Rb[1, 2] * dwy + Rb[2, 2] * dwz
    e0 = Rb[0, 0] * vwx + Rb[1, 0] * vwy + Rb[2, 0] * vwz
    e1 = Rb[0, 1] * vwx + Rb[1, 1] * vwy + Rb[2, 1] * vwz
    e2 = Rb[0, 2] * vwx + Rb[1, 2] * vwy + Rb[2, 2] * vwz
    kh, ch = P[P_K_PIV_H], P[P_C_PIV_H]
    f0 = -kh * d0 - ch * e0
    f1 = -kh * d1 - ch * e1
    f2 = -P[P_K_PIV_V] * d2 - P[P_C_PIV_V] * e2 - P[P_PRELOAD]
    # force on the axle in world axes; the body gets the opposite one at the same point
    fx = Rb[0, 0] * f0 + Rb[0, 1] * f1 + Rb[0, 2] * f2
    fy = Rb[1, 0] * f0 + Rb[1, 1] * f1 + Rb[1, 2] * f2
    fz = Rb[2, 0] * f0 + Rb[2, 1] * f1 + Rb[2, 2] * f2
    Fa[0] += fx
    Fa[1] += fy
    Fa[2] += fz
    Fb[0] -= fx
    Fb[1] -= fy
    Fb[2] -= fz
    Tb[0] -= ly * fz - lz * fy
    Tb[1] -= lz * fx - lx * fz
    Tb[2] -= lx * fy - ly * fx
    # relative attitude R_rel = Rb^T Ra, ZYX angles
    r00 = Rb[0, 0] * Ra[0, 0] + Rb[1, 0] * Ra[1, 0] + Rb[2, 0] * Ra[2, 0]
    r10 = Rb[0, 1] * Ra[0, 0] + Rb[1, 1] * Ra[1, 0] + Rb[2, 1] * Ra[2, 0]
    r20 = Rb[0, 2] * Ra[0, 0] + Rb[1, 2] * Ra[1, 0] + Rb[2, 2] * Ra[2, 0]
    r21 = Rb[0, 2] * Ra[0, 1] + Rb[1, 2] * Ra[1, 1] + Rb[2, 2] * Ra[2, 1]
    r22 = Rb[0, 2] * Ra[0, 2] + Rb[1, 2] * Ra[1, 2] + Rb[2, 2] * Ra[2, 2]
    yaw = math.atan2(r10, r00)
    s = -r20
    s = 1.0 if s > 1.0 else (-1.0 if s < -1.0 else s)
    pitch = math.asin(s)
    roll = math.atan2(r21, r22)
    # relative angular velocity in body axes
    awx = xs[oa + RB_W] - bwx
    awy = xs[oa + RB_W + 1] - bwy
    awz = xs[oa + RB_W + 2] - bwz
    w0 = Rb[0, 0] * awx + Rb[1, 0] * awy + Rb[2, 0] * awz
    w1 = Rb[0, 1] * awx + Rb[1, 1] * awy + Rb[2, 1] * awz
    w2 = Rb[0, 2] * awx + Rb[1, 2] * awy + Rb[2, 2] * awz
    kl = P[P_K_LIMIT]
    t0 = -P[P_K_ROLL] * roll - P[P_C_ROLL] * w0 + _limit(roll, P[P_LIM_ROLL], kl)
    t1 = -P[P_K_PITCH] * pitch - P[P_C_PITCH] * w1 + _limit(pitch, P[P_LIM_PITCH], kl)
    if a == 0:
        t2 = -P[P_K_STEER] * yaw - P[P_C_STEER] * w2 + _limit(yaw, P[P_PHI_MAX], kl)
    else:
        t2 = -P[P_K_YAW] * yaw - P[P_C_YAW] * w2
    tx = Rb[0, 0] * t0 + Rb[0, 1] * t1 + Rb[0, 2] * t2
    ty = Rb[1, 0] * t0 + Rb[1, 1] * t1 + Rb[1, 2] * t2
    tz = Rb[2, 0] * t0 + Rb[2, 1] * t1 + Rb[2, 2] * t2
    Ta[0] += tx
    Ta[1] += ty
    Ta[2] += tz
    Tb[0] -= tx
    Tb[1] -= ty
    Tb[2] -= tz
