"""Wheel ↔ terrain contact against the smooth surface of the elevation grid.

A wheel is a disc of radius R centred at c, normal a (the axle's y axis).  The ground is the
bilinear surface of the elevation grid (docs/DESIGN.md §3), never the bumps of the terrain
spheres: the contact is the same on any grid that describes the same surface, and a planar
incline is a plane at every resolution.

**Contact point.**  The disc's deepest point below the surface is found by three
closest-point iterations: with the current surface normal m, the rim point farthest along −m
is q = c − R·(m − (m·a)a)/|m − (m·a)a|; the surface (height h, gradient, hence m) is then
evaluated under q.  On a plane the second iterate is exact; on a bilinear surface it converges
to the tangent-plane contact within the cell.  The penetration along the normal is
δ = (h(q) − q_z)·m_z (exact for a plane).

**Rigid ground.**  A penalty spring–damper at q: N = max(0, k·δ − c·v_n), v_n the approach
speed of the wheel's material point along m.

**Deformable ground** (soil modulus k_s > 0 at the sample nearest q): a rigid wheel pressed
into a Winkler bed of Kelvin–Voigt columns, per unit area p = k_s·z + c_s·ż ≥ 0 [Pa] (k_s
[N/m³], c_s [N·s/m³]).  The wheel of width b sinks δ; along the chord x ∈ [−a, a], a =
√(2Rδ − δ²), a column under the rim point at angle α (sin α = x/R) is compressed z = δ −
R(1 − cos α) at the rate ż = δ̇ + v_l·tan α (v_l the wheel centre's speed along the rolling
direction l = a × m, δ̇ its sinking speed), and presses on the rim element above it
radially (through the axle): b·p·dx along m and b·p·dx·tan α against l.  Six-point Gauss
quadrature over the chord integrates it.  At rest the load is b·k_s times the area of the
circular segment the wheel sinks by, and the elastic part is conservative (the potential
b·k_s·∫z²/2 dx); rolling, the front columns are compressed while the rear
ones relax, so the damped pressure leans backwards: a motion resistance that grows with c_s
and speed and that the wheel torque must overcome through friction.  Everything is per unit
area, so the same soil sinks the same under the same load at any grid.

**Friction**, once per wheel at q with μ of the nearest sample and the normal load N
(the m-component of the soil force on soil):

- sticky ground: elastic–plastic friction.  A tangential spring–damper on the elongation
  ``s`` stored in the state (the displacement of the wheel's material contact point from its
  ground anchor, kept in the tangent plane) carries the load while its force is inside the
  cone |f_t| ≤ μ(v)·N; beyond it the anchor is dragged along so that the force stays on the
  cone (the contact slides, ``I_SLIDE``), and it sticks again as soon as the spring force is
  back inside.  The cone follows a Stribeck curve over the slip speed v: μ(v) = μ_k +
  (μ_s − μ_k)·exp(−(v/v_s)²), v_s = ``physics.stribeck_speed`` — μ_s at the onset, μ_k in
  a developed slide.  Stiffness and damping scale with the normal load, k_t =
  k_ref·min(N/N_ref, 2) (N_ref = M g / n_wheels, k_ref = ``physics.sticky_stiffness``), so
  that the wheels share a tangential load in proportion to their loads.  Both choices set the onset of
  a slide on an incline: the compliant chassis still does not share the load exactly by
  wheel load, so one wheel reaches its cone before the rover does; it micro-slips near μ_s,
  hands load over and sticks again, and the rover as a whole breaks away at the rigid-body
  onset tan θ = μ_s.  (With one stiffness for every wheel and an immediate drop to μ_k, the
  least-loaded wheel broke away first and dragged the others along, 7–25 % below μ_s.)
  While ``init()`` settles a rover (``I_HOLD``) the cone is not enforced;
- frictional ground: μ_k·N against the slip velocity, linear below ``friction_reg_speed``.

Obstacles push wheels horizontally (:mod:`.obstacle_contact`).
"""

from __future__ import annotations

import math

from numba import njit

from rover_kinoplan.physics.layout import (I_HOLD, I_SLIDE, P_C_CONTACT, P_C_STICKY,
                                           P_HALF_TRACK, P_K_CONTACT, P_K_STICKY, P_N_REF,
                                           P_OFF_SPIN, P_OFF_STICK, P_OFF_WOUT, P_V_REG,
                                           P_V_STRIBECK, P_WHEEL_R, P_WHEEL_W, RB, RB_P, S_AXLE,
                                           SF_MU_K, SF_MU_S, SF_SOIL_C, SF_SOIL_K, SF_Z,
                                           SPI_STICKY, T_NX, T_NY, T_RES, T_X0, T_Y0,
                                           W_CONTACT, W_FT, W_MU_K, W_MU_S, W_N, W_PX, W_SIZE,
                                           W_SLIP_LAT, W_SLIP_LONG, W_TY)
from rover_kinoplan.physics.rigid import add_force_at, point_velocity

# six-point Gauss–Legendre rule on [-1, 1] (nodes, weights)
_GX = (-0.9324695142031521, -0.6612093864662645, -0.2386191860831969,
       0.2386191860831969, 0.6612093864662645, 0.9324695142031521)
_GW = (0.1713244923791704, 0.3607615730481386, 0.4679139345726910,
       0.4679139345726910, 0.3607615730481386, 0.1713244923791704)
CONTACT_ITERATIONS = 3
#: the sticky stiffness follows the wheel load up to this many nominal loads (a stiffer spring
#: would need a smaller step: config/stability.py estimates it at this load)
STICKY_LOAD_MAX = 2.0


@njit(cache=True, inline='always')
def sliding_mu(mu_s, mu_k, vt, vs):
    """Friction coefficient of a sliding sticky contact at slip speed ``vt`` [m/s]: μ_s at the
    onset, falling to μ_k over the Stribeck speed ``vs`` [m/s], μ_k + (μ_s − μ_k)·e^{−(v/vs)²}.
    """
    r = vt / vs
    return mu_k + (mu_s - mu_k) * math.exp(-r * r)


@njit(cache=True, inline='always')
def surface_at(ter, x, y):
    """The bilinear surface at (x, y) [m].

    :return: (h [m], ∂h/∂x, ∂h/∂y, k): k is the index of the sample nearest (x, y), or −1
        when (x, y) is off the grid or a corner of its cell is unknown (then h = 0)
    """
    tp, surf = ter.tp, ter.surf
    res = tp[T_RES]
    fx = (x - tp[T_X0]) / res
    fy = (y - tp[T_Y0]) / res
    nx = int(tp[T_NX])
    ny = int(tp[T_NY])
    if not (fx >= 0.0 and fy >= 0.0 and fx <= nx - 1 and fy <= ny - 1):
        return 0.0, 0.0, 0.0, -1
    j = min(int(fx), nx - 2)
    i = min(int(fy), ny - 2)
    u = fx - j
    v = fy - i
    k00 = i * nx + j
    z00 = surf[k00, SF_Z]
    z01 = surf[k00 + 1, SF_Z]
    z10 = surf[k00 + nx, SF_Z]
    z11 = surf[k00 + nx + 1, SF_Z]
    if not (math.isfinite(z00) and math.isfinite(z01) and math.isfinite(z10)
            and math.isfinite(z11)):
        return 0.0, 0.0, 0.0, -1
    h = (z00 * (1.0 - u) + z01 * u) * (1.0 - v) + (z10 * (1.0 - u) + z11 * u) * v
    hx = ((z01 - z00) * (1.0 - v) + (z11 - z10) * v) / res
    hy = ((z10 - z00) * (1.0 - u) + (z11 - z01) * u) / res
    k = (i + (1 if v >= 0.5 else 0)) * nx + j + (1 if u >= 0.5 else 0)
    return h, hx, hy, k


@njit(cache=True, inline='always')
def wheel_centre(P, xs, w, R):
    """World position (x, y, z) [m] of the centre of wheel ``w`` (left wheels at +y of the axle).

    :param P: model parameters
    :param xs: float state
    :param w: wheel index (2·axle + 0 left / 1 right)
    :param R: rotation matrix (3, 3) of the wheel's axle
    """
    oa = S_AXLE + RB * (w // 2)
    ht = P[P_HALF_TRACK] * (1.0 if w % 2 == 0 else -1.0)
    return (xs[oa + RB_P] + R[0, 1] * ht, xs[oa + RB_P + 1] + R[1, 1] * ht,
            xs[oa + RB_P + 2] + R[2, 1] * ht)


@njit(cache=True, inline='always')
def disc_contact(ter, cx, cy, cz, ax, ay, az, rad):
    """Deepest point of a disc below the bilinear surface (module docstring).

    :param cx: disc centre (cx, cy, cz) [m]; (ax, ay, az) its unit normal; ``rad`` radius [m]
    :return: (δ [m] penetration along the normal (≤ 0: no contact), q (3) the rim point [m],
        m (3) the unit surface normal there, k the nearest sample or −1 when off the known
        surface)
    """
    mx, my, mz = 0.0, 0.0, 1.0
    qx, qy, qz = cx, cy, cz
    h = 0.0
    k = -1
    for _ in range(CONTACT_ITERATIONS):
        ma = mx * ax + my * ay + mz * az
        dx, dy, dz = mx - ma * ax, my - ma * ay, mz - ma * az
        ln = math.sqrt(dx * dx + dy * dy + dz * dz)
        if ln < 1e-9:
            return -1.0, qx, qy, qz, mx, my, mz, -1    # disc lies in the tangent plane
        qx, qy, qz = cx - rad * dx / ln, cy - rad * dy / ln, cz - rad * dz / ln
        h, hx, hy, k = surface_at(ter, qx, qy)
        if k < 0:
            return -1.0, qx, qy, qz, mx, my, mz, -1
        inv = 1.0 / math.sqrt(1.0 + hx * hx + hy * hy)
        mx, my, mz = -hx * inv, -hy * inv, inv
    return (h - qz) * mz, qx, qy, qz, mx, my, mz, k


@njit(cache=True, inline='always')
def soil_force(P, xs, oa, cx, cy, cz, mx, my, mz, lx, ly, lz, pen, ks, cs):
    """Resultant of the Winkler–Kelvin–Voigt columns under a sunk wheel (module docstring).

    :param oa: state offset of the wheel's axle; (cx, cy, cz) wheel centre [m]
    :param mx: (mx, my, mz) surface normal, (lx, ly, lz) rolling direction (unit vectors)
    :param pen: sinkage δ [m] (> 0); ``ks`` soil modulus [N/m³]; ``cs`` damping [N·s/m³]
    :return: (F_m, F_l): the force components along m and l [N] (it passes through the
        wheel centre)
    """
    rad = P[P_WHEEL_R]
    pen = min(pen, rad)
    half = math.sqrt(max(0.0, 2.0 * rad * pen - pen * pen))
    vx, vy, vz = point_velocity(xs, oa, cx, cy, cz)
    vl = vx * lx + vy * ly + vz * lz
    sink = -(vx * mx + vy * my + vz * mz)
    fm = 0.0
    fl = 0.0
    for g in range(6):
        x = half * _GX[g]
        sa = x / rad
        ca = math.sqrt(max(1e-12, 1.0 - sa * sa))
        z = pen - rad * (1.0 - ca)
        p = ks * z + cs * (sink + vl * sa / ca)
        if p > 0.0:
            # a column of ground area b·dx presses on the rim element b·dx / cos α, radially
            f = p * half * _GW[g]
            fm += f
            fl -= f * sa / ca
    b = P[P_WHEEL_W]
    return b * fm, b * fl


@njit(cache=True, inline='always')
def wheel_contact(P, ter, xs, xi, w, R, F, T, dt):
    """Compute the contact of wheel ``w`` and accumulate its forces.

    :param P: model parameters
    :param ter: the packed terrain (:class:`~.world.KernelTerrain`)
    :param xs: float state (wheel outputs and sticky elongation are written)
    :param xi: int state (slide flag)
    :param w: wheel index (2·axle + 0 left / 1 right)
    :param R: rotation matrix (3, 3) of the wheel's axle
    :param F: (3,) force accumulator of the axle [N]; ``T`` (3,) torque about its centre [N*m]
    :param dt: step [s]
    :return: terrain torque on the wheel about its axle T_y [N*m]
    """
    surf, sphi = ter.surf, ter.sphi
    oa = S_AXLE + RB * (w // 2)
    ax, ay, az = R[0, 1], R[1, 1], R[2, 1]
    cx, cy, cz = wheel_centre(P, xs, w, R)
    rad = P[P_WHEEL_R]
    ow = int(P[P_OFF_WOUT]) + W_SIZE * w
    ost = int(P[P_OFF_STICK]) + 3 * w
    pen, qx, qy, qz, mx, my, mz, k = disc_contact(ter, cx, cy, cz, ax, ay, az, rad)
    if k < 0 or pen <= 0.0:
        for j in range(W_SIZE):
            xs[ow + j] = 0.0
        for j in range(3):
            xs[ost + j] = 0.0
        xi[I_SLIDE + w] = 0
        return 0.0
    # rolling (longitudinal) direction = axle axis × normal; lateral completes the frame
    lx, ly, lz = ay * mz - az * my, az * mx - ax * mz, ax * my - ay * mx
    ln = math.sqrt(lx * lx + ly * ly + lz * lz)
    lx, ly, lz = lx / ln, ly / ln, lz / ln
    tx_, ty_, tz_ = my * lz - mz * ly, mz * lx - mx * lz, mx * ly - my * lx
    # slip velocity of the wheel's material point at q (the ground is at rest)
    spin_rate = xs[int(P[P_OFF_SPIN]) + 2 * w + 1]
    rx, ry, rz = qx - cx, qy - cy, qz - cz
    vx, vy, vz = point_velocity(xs, oa, qx, qy, qz)
    vx += spin_rate * (ay * rz - az * ry)
    vy += spin_rate * (az * rx - ax * rz)
    vz += spin_rate * (ax * ry - ay * rx)
    vn = vx * mx + vy * my + vz * mz
    vtx, vty, vtz = vx - vn * mx, vy - vn * my, vz - vn * mz
    vt = math.sqrt(vtx * vtx + vty * vty + vtz * vtz)
    ks = surf[k, SF_SOIL_K]
    if ks > 0.0:
        N, fl = soil_force(P, xs, oa, cx, cy, cz, mx, my, mz, lx, ly, lz, pen, ks,
                           surf[k, SF_SOIL_C])
        # the soil's radial pressure passes through the wheel centre: no spin torque
        add_force_at(F, T, xs, oa, N * mx + fl * lx, N * my + fl * ly, N * mz + fl * lz,
                     cx, cy, cz)
        if N <= 0.0:
            N = 0.0
    else:
        N = P[P_K_CONTACT] * pen - P[P_C_CONTACT] * vn      # the ground never pulls
        if N < 0.0:
            N = 0.0
        add_force_at(F, T, xs, oa, N * mx, N * my, N * mz, qx, qy, qz)
    mu_s = surf[k, SF_MU_S]
    mu_k = surf[k, SF_MU_K]
    ftx = 0.0
    fty = 0.0
    ftz = 0.0
    if sphi[k, SPI_STICKY] != 0:
        # anchor spring elongation, kept in the current tangent plane; stiffness ∝ load
        s0, s1, s2 = xs[ost], xs[ost + 1], xs[ost + 2]
        sn = s0 * mx + s1 * my + s2 * mz
        s0 -= sn * mx
        s1 -= sn * my
        s2 -= sn * mz
        load = min(N / P[P_N_REF], STICKY_LOAD_MAX)
        kt = P[P_K_STICKY] * load
        ct = P[P_C_STICKY] * load
        # elastic–plastic: the spring sticks while its force is inside the cone; beyond it
        # the anchor is dragged along so that the force stays on the cone
        s0 += vtx * dt
        s1 += vty * dt
        s2 += vtz * dt
        ftx = -kt * s0 - ct * vtx
        fty = -kt * s1 - ct * vty
        ftz = -kt * s2 - ct * vtz
        ft_norm = math.sqrt(ftx * ftx + fty * fty + ftz * ftz)
        cap = sliding_mu(mu_s, mu_k, vt, P[P_V_STRIBECK]) * N
        xi[I_SLIDE + w] = 0
        if ft_norm > cap and xi[I_HOLD] == 0:
            xi[I_SLIDE + w] = 1
            scale = cap / ft_norm
            ftx *= scale
            fty *= scale
            ftz *= scale
            if kt > 1e-9:
                s0, s1, s2 = -ftx / kt, -fty / kt, -ftz / kt
            else:
                s0, s1, s2 = 0.0, 0.0, 0.0
        xs[ost] = s0
        xs[ost + 1] = s1
        xs[ost + 2] = s2
    else:
        # frictional: kinetic force opposing the slip, ramped below the regularisation speed
        scale = mu_k * N / max(vt, P[P_V_REG])
        ftx, fty, ftz = -scale * vtx, -scale * vty, -scale * vtz
        xs[ost] = 0.0
        xs[ost + 1] = 0.0
        xs[ost + 2] = 0.0
        xi[I_SLIDE + w] = 0
    add_force_at(F, T, xs, oa, ftx, fty, ftz, qx, qy, qz)
    # terrain torque about the axle: only friction has a lever about it (normal forces act
    # along the radius at q on rigid ground, through the centre on soil)
    tcx = ry * ftz - rz * fty
    tcy = rz * ftx - rx * ftz
    tcz = rx * fty - ry * ftx
    if ks <= 0.0:
        tcx += N * (ry * mz - rz * my)
        tcy += N * (rz * mx - rx * mz)
        tcz += N * (rx * my - ry * mx)
    ty = tcx * ax + tcy * ay + tcz * az
    xs[ow + W_N] = N
    xs[ow + W_CONTACT] = 1.0
    xs[ow + W_SLIP_LONG] = vtx * lx + vty * ly + vtz * lz
    xs[ow + W_SLIP_LAT] = vtx * tx_ + vty * ty_ + vtz * tz_
    xs[ow + W_TY] = ty
    xs[ow + W_MU_S] = mu_s
    xs[ow + W_MU_K] = mu_k
    xs[ow + W_PX] = qx
    xs[ow + W_PX + 1] = qy
    xs[ow + W_PX + 2] = qz
    xs[ow + W_FT] = math.sqrt(ftx * ftx + fty * fty + ftz * ftz)
    return ty
