"""Rigid-body helpers for compiled code: quaternions, rotations, semi-implicit Euler.

A rigid body occupies 13 consecutive floats of the state (see :mod:`.layout`): position p (3)
[m], unit quaternion q = (w, x, y, z) body→world (4), linear velocity v (3) [m/s], angular
velocity ω in world axes (3) [rad/s].  Forces and torques are accumulated in world axes.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rover_kinoplan.physics.layout import RB_P, RB_Q, RB_V, RB_W


@njit(cache=True, inline='always')
def quat_to_rot(xs, o, R):
    """Write the rotation matrix of the quaternion at ``xs[o + RB_Q : +4]`` into ``R`` (3, 3)."""
    w = xs[o + RB_Q]
    x = xs[o + RB_Q + 1]
    y = xs[o + RB_Q + 2]
    z = xs[o + RB_Q + 3]
    R[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    R[0, 1] = 2.0 * (x * y - w * z)
    R[0, 2] = 2.0 * (x * z + w * y)
    R[1, 0] = 2.0 * (x * y + w * z)
    R[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    R[1, 2] = 2.0 * (y * z - w * x)
    R[2, 0] = 2.0 * (x * z - w * y)
    R[2, 1] = 2.0 * (y * z + w * x)
    R[2, 2] = 1.0 - 2.0 * (x * x + y * y)


@njit(cache=True, inline='always')
def euler_zyx(R):
    """Yaw θ, roll φ, pitch ψ (ZYX convention, REP 103) of a rotation matrix [rad].

    :param R: rotation matrix (3, 3)
    :return: (yaw, roll, pitch)
    """
    yaw = math.atan2(R[1, 0], R[0, 0])
    s = -R[2, 0]
    if s > 1.0:
        s = 1.0
    elif s < -1.0:
        s = -1.0
    pitch = math.asin(s)
    roll = math.atan2(R[2, 1], R[2, 2])
    return yaw, roll, pitch


@njit(cache=True)
def set_quat_from_euler(xs, o, yaw, roll, pitch):
    """Write the ZYX quaternion of (yaw, roll, pitch) [rad] into the body at offset ``o``."""
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    xs[o + RB_Q] = cr * cp * cy + sr * sp * sy
    xs[o + RB_Q + 1] = sr * cp * cy - cr * sp * sy
    xs[o + RB_Q + 2] = cr * sp * cy + sr * cp * sy
    xs[o + RB_Q + 3] = cr * cp * sy - sr * sp * cy


@njit(cache=True, inline='always')
def integrate_body(xs, o, mass, ixx, iyy, izz, F, T, dt, R):
    """Advance one rigid body by semi-implicit (symplectic) Euler.

    Velocities are updated first from the forces, then the pose from the new velocities; the
    quaternion is renormalised every step.  Euler's equations use the principal inertia in
    body axes, including the gyroscopic term ω × Iω.

    :param xs: state vector (modified in place)
    :param o: offset of the body's 13 slots
    :param mass: mass [kg]
    :param ixx: principal inertia about body x [kg*m^2] (iyy, izz likewise)
    :param F: total force, world axes (3,) [N]
    :param T: total torque about the centre of mass, world axes (3,) [N*m]
    :param dt: step [s]
    :param R: scratch (3, 3) holding the current rotation matrix of the body
    """
    inv_m = 1.0 / mass
    for k in range(3):
        xs[o + RB_V + k] += F[k] * inv_m * dt
    # angular velocity and torque in body axes
    wx, wy, wz = xs[o + RB_W], xs[o + RB_W + 1], xs[o + RB_W + 2]
    bx = R[0, 0] * wx + R[1, 0] * wy + R[2, 0] * wz
    by = R[0, 1] * wx + R[1, 1] * wy + R[2, 1] * wz
    bz = R[0, 2] * wx + R[1, 2] * wy + R[2, 2] * wz
    tx = R[0, 0] * T[0] + R[1, 0] * T[1] + R[2, 0] * T[2]
    ty = R[0, 1] * T[0] + R[1, 1] * T[1] + R[2, 1] * T[2]
    tz = R[0, 2] * T[0] + R[1, 2] * T[1] + R[2, 2] * T[2]
    ax = (tx - (by * izz * bz - bz * iyy * by)) / ixx
    ay = (ty - (bz * ixx * bx - bx * izz * bz)) / iyy
    az = (tz - (bx * iyy * by - by * ixx * bx)) / izz
    bx += ax * dt
    by += ay * dt
    bz += az * dt
    wx = R[0, 0] * bx + R[0, 1] * by + R[0, 2] * bz
    wy = R[1, 0] * bx + R[1, 1] * by + R[1, 2] * bz
    wz = R[2, 0] * bx + R[2, 1] * by + R[2, 2] * bz
    xs[o + RB_W] = wx
    xs[o + RB_W + 1] = wy
    xs[o + RB_W + 2] = wz
    for k in range(3):
        xs[o + RB_P + k] += xs[o + RB_V + k] * dt
    # q <- q + dt/2 * (0, ω) ⊗ q, then normalise
    qw, qx, qy, qz = xs[o + RB_Q], xs[o + RB_Q + 1], xs[o + RB_Q + 2], xs[o + RB_Q + 3]
    h = 0.5 * dt
    nw = qw + h * (-wx * qx - wy * qy - wz * qz)
    nx = qx + h * (wx * qw + wy * qz - wz * qy)
    ny = qy + h * (-wx * qz + wy * qw + wz * qx)
    nz = qz + h * (wx * qy - wy * qx + wz * qw)
    n = 1.0 / math.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
    xs[o + RB_Q] = nw * n
    xs[o + RB_Q + 1] = nx * n
    xs[o + RB_Q + 2] = ny * n
    xs[o + RB_Q + 3] = nz * n


@njit(cache=True, inline='always')
def point_velocity(xs, o, px, py, pz):
    """Velocity of the material point (px, py, pz) [m] of the body at offset ``o`` [m/s]."""
    rx = px - xs[o + RB_P]
    ry = py - xs[o + RB_P + 1]
    rz = pz - xs[o + RB_P + 2]
    wx, wy, wz = xs[o + RB_W], xs[o + RB_W + 1], xs[o + RB_W + 2]
    return (xs[o + RB_V] + wy * rz - wz * ry,
            xs[o + RB_V + 1] + wz * rx - wx * rz,
            xs[o + RB_V + 2] + wx * ry - wy * rx)


@njit(cache=True, inline='always')
def add_force_at(F, T, xs, o, fx, fy, fz, px, py, pz):
    """Accumulate a force (fx, fy, fz) [N] applied at world point p [m] onto body ``o``."""
    rx = px - xs[o + RB_P]
    ry = py - xs[o + RB_P + 1]
    rz = pz - xs[o + RB_P + 2]
    F[0] += fx
    F[1] += fy
    F[2] += fz
    T[0] += ry * fz - rz * fy
    T[1] += rz * fx - rx * fz
    T[2] += rx * fy - ry * fx


def rotation_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix (3, 3) of a unit quaternion (w, x, y, z), for Python-side code."""
    R = np.empty((3, 3))
    xs = np.zeros(RB_Q + 4)
    xs[RB_Q:RB_Q + 4] = q
    quat_to_rot(xs, 0, R)
    return R
