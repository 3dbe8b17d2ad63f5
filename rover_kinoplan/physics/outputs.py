"""Reading a simulated state in compiled code: what the body and the wheels do now.

The planner's motions and the replays' controllers read the state through these inline
accessors, so the state layout (:mod:`.layout`) stays the physics' own business.  Every
value is the physics' output of the last step (``RoverState`` has the same views in Python).
"""

from __future__ import annotations

from numba import njit

from rover_kinoplan.physics.layout import (B_OMEGA, B_PITCH, B_ROLL, B_V, B_YAW, P_N_AXLES,
                                           P_OFF_BOUT, P_OFF_SPIN, P_OFF_WOUT, RB_P, S_BODY,
                                           W_CONTACT, W_MU_K, W_MU_S, W_N, W_SIZE, W_SLIP_LAT,
                                           W_SLIP_LONG, W_TY)


@njit(cache=True, inline='always')
def body_planar(P, xs):
    """The body's planar state.

    :return: (x [m], y [m], yaw [rad], forward speed v [m/s], yaw rate ω [rad/s]) of the body
        reference point C_A
    """
    ob = int(P[P_OFF_BOUT])
    return (xs[S_BODY + RB_P], xs[S_BODY + RB_P + 1], xs[ob + B_YAW], xs[ob + B_V],
            xs[ob + B_OMEGA])


@njit(cache=True, inline='always')
def body_attitude(P, xs):
    """:return: (roll, pitch) of the body [rad] (ZYX angles)"""
    ob = int(P[P_OFF_BOUT])
    return xs[ob + B_ROLL], xs[ob + B_PITCH]


@njit(cache=True, inline='always')
def wheel_outputs(P, xs, contact, normal, mu_s, ty, rate, slat):
    """Fill per-wheel (n_w,) arrays: in contact (1.0 / 0.0), normal force [N], μ_s under the
    patch, terrain torque T_y [N·m], spin rate [rad/s], lateral slip velocity [m/s]."""
    nw = 2 * int(P[P_N_AXLES])
    ow = int(P[P_OFF_WOUT])
    osp = int(P[P_OFF_SPIN])
    for w in range(nw):
        o = ow + W_SIZE * w
        contact[w] = xs[o + W_CONTACT]
        normal[w] = xs[o + W_N]
        mu_s[w] = xs[o + W_MU_S]
        ty[w] = xs[o + W_TY]
        slat[w] = xs[o + W_SLIP_LAT]
        rate[w] = xs[osp + 2 * w + 1]


@njit(cache=True, inline='always')
def wheel_in_contact(P, xs, w):
    """True when wheel ``w`` touches the ground."""
    return xs[int(P[P_OFF_WOUT]) + W_SIZE * w + W_CONTACT] > 0.5


@njit(cache=True, inline='always')
def wheel_slip(P, xs, w):
    """:return: (longitudinal, lateral) slip velocity of wheel ``w``'s patch [m/s]"""
    o = int(P[P_OFF_WOUT]) + W_SIZE * w
    return xs[o + W_SLIP_LONG], xs[o + W_SLIP_LAT]


@njit(cache=True, inline='always')
def wheel_static_grip(P, xs, w):
    """μ_s·N of wheel ``w`` [N]: the friction force it can hold before it slides (0 in the air)."""
    o = int(P[P_OFF_WOUT]) + W_SIZE * w
    return xs[o + W_MU_S] * xs[o + W_N] if xs[o + W_CONTACT] > 0.5 else 0.0


@njit(cache=True, inline='always')
def wheel_kinetic_grip(P, xs, w):
    """μ_k·N of wheel ``w`` [N]: the friction force it can bring while sliding (0 in the air)."""
    o = int(P[P_OFF_WOUT]) + W_SIZE * w
    return xs[o + W_MU_K] * xs[o + W_N] if xs[o + W_CONTACT] > 0.5 else 0.0
