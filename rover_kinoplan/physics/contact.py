"""Wheel ↔ terrain contact: penalty normal force per sphere, Coulomb friction per wheel patch.

A wheel is a disc of radius R centred at the wheel centre c with normal n (the axle's y axis).
A terrain sphere (centre s, radius r) touches it when the distance from s to the disc is below
r; the penetration δ = r − dist gives the spring force k·δ along the direction from s to the
closest disc point q, applied at q.  The sphere forces are aggregated into one patch per wheel:
spring normal force N_k = |Σ k·δ_i·e_i|, force-weighted point p̄ and normal n̄.  The penalty
damping c·δ̇ acts once per patch, with δ̇ the approach speed along n̄ of the wheel material point
at p̄ relative to the ground, and the total N = N_k + c·δ̇ is clamped at zero (the ground never
pulls).  Damping the patch rather than every sphere matters: a wheel crossing the scalloped
sphere envelope loads and unloads single spheres quickly even when the patch as a whole does
not move along its normal, and per-sphere damping would turn that into a spurious rolling
resistance (measured ≈ 10 % of g·sin α when sliding down an incline).
Friction is applied once per wheel at p̄ with the μ of
the sphere carrying the largest normal force:

- **sticky** regions: a tangential spring–damper on the elongation vector ``s`` stored in the
  state (the displacement of the wheel's material contact point from its anchor on the ground,
  projected on the tangent plane), capped by the Coulomb cone: above μ_s·N the contact slides
  with the kinetic force μ_k·N and re-sticks when the slip speed drops below ``stick_speed``;
- **frictional** regions: the kinetic force μ_k·N opposing the slip velocity, ramped linearly
  below the regularisation speed ``friction_reg_speed`` so that it is continuous at rest.

Spheres of deformable regions are particles: a touched particle is activated in the state's
particle table and the reaction of both the normal and the friction force acts on it.
Obstacles push wheels horizontally (:mod:`.obstacle_contact`).
"""

from __future__ import annotations

import math

from numba import njit

from rover_kinoplan.physics.layout import (I_NACTIVE, I_OVERFLOW, I_PART, I_SLIDE,
                                           P_C_CONTACT, P_C_STICKY, P_CAPACITY, P_HALF_TRACK,
                                           P_K_CONTACT, P_K_STICKY, P_OFF_PART, P_OFF_SPIN,
                                           P_OFF_STICK, P_OFF_WOUT, P_V_REG, P_V_STICK,
                                           P_WHEEL_R, PT_SIZE, RB, RB_P, S_AXLE, SPH_MU_K,
                                           SPH_MU_S, SPH_OFFB, SPH_ZB, SPI_PART,
                                           SPI_STICKY, SPI_VALID, T_BOUND_W, T_NX,
                                           T_NY, T_RES, T_SPHERE_R, T_X0, T_Y0, W_CONTACT, W_FT,
                                           W_MU_K, W_MU_S, W_N, W_PX, W_SIZE, W_SLIP_LAT,
                                           W_SLIP_LONG, W_TY)
from rover_kinoplan.physics.rigid import add_force_at, point_velocity

MAX_PATCH = 64     # particle contacts remembered per wheel for the friction reaction


@njit(cache=True, inline='always')
def activate_particle(P, ter, work, xs, xi, p):
    """Give particle ``p`` (at rest) a slot in the state's particle table.

    :return: the slot index, or −1 when the table is full (the particle then stays rigid and
        ``xi[I_OVERFLOW]`` counts the refusal)
    """
    n = xi[I_NACTIVE]
    part, scratch = ter.part, work.scratch
    if n >= int(P[P_CAPACITY]):
        xi[I_OVERFLOW] += 1
        return -1
    o = int(P[P_OFF_PART]) + PT_SIZE * n
    for k in range(3):
        xs[o + k] = part[p, k]
        xs[o + 3 + k] = 0.0
    xi[I_PART + n] = p
    xi[I_NACTIVE] = n + 1
    scratch[p] = n
    return n


@njit(cache=True, inline='always')
def sphere_window_bounds(ter, i0, i1, j0, j1):
    """Upper bounds over the samples i0..i1 × j0..j1 of the sphere centre z [m] and of the
    horizontal offset of a sphere centre from its grid point [m], from the neighbourhood
    bounds of the few samples whose (2W+1)² neighbourhoods tile the window; (+inf, +inf)
    when the terrain has no bounds (W = 0)."""
    tp, sph = ter.tp, ter.sph
    bw = int(tp[T_BOUND_W])
    if bw <= 0:
        return math.inf, math.inf
    nx = int(tp[T_NX])
    ny = int(tp[T_NY])
    zmax = -math.inf
    offmax = 0.0
    ic = i0 + bw
    while True:
        jc = j0 + bw
        while True:
            k = min(ic, ny - 1) * nx + min(jc, nx - 1)
            zmax = max(zmax, sph[k, SPH_ZB])
            offmax = max(offmax, sph[k, SPH_OFFB])
            if jc + bw >= j1:
                break
            jc += 2 * bw + 1
        if ic + bw >= i1:
            break
        ic += 2 * bw + 1
    return zmax, offmax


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
def wheel_contact(P, ter, work, xs, xi, w, R, F, T, dt):
    """Compute the contact of wheel ``w`` and accumulate its forces.

    :param P: model parameters
    :param ter: the packed terrain (:class:`~.world.KernelTerrain`)
    :param work: the step's scratch (:class:`~.timestep.Work`): ``scratch`` (p,) particle → slot
        map, valid for this step; ``pf`` (capacity, 4) force accumulator of the particle slots
        [N], column 3 is scratch (this wheel's normal load per slot), left at zero on return;
        ``ptouch`` (capacity,) int, 1 where a slot was touched this step; ``plist``
        (MAX_PATCH,) int scratch: slots touched by this wheel
    :param xs: float state (wheel outputs and sticky elongation are written)
    :param xi: int state (slide flag; particle table on activation)
    :param w: wheel index (2·axle + 0 left / 1 right)
    :param R: rotation matrix (3, 3) of the wheel's axle
    :param F: (3,) force accumulator of the axle [N]; ``T`` (3,) torque about its centre [N*m]
    :param dt: step [s]
    :return: terrain torque on the wheel about its axle T_y [N*m]
    """
    tp, sph, sphi = ter.tp, ter.sph, ter.sphi
    pf, ptouch, plist, scratch = work.pf, work.ptouch, work.plist, work.scratch
    oa = S_AXLE + RB * (w // 2)
    nx_, ny_, nz_ = R[0, 1], R[1, 1], R[2, 1]
    cx, cy, cz = wheel_centre(P, xs, w, R)
    rad = P[P_WHEEL_R]
    rs = tp[T_SPHERE_R]
    kc = P[P_K_CONTACT]
    cc = P[P_C_CONTACT]
    ospin = int(P[P_OFF_SPIN])
    spin_rate = xs[ospin + 2 * w + 1]
    # candidate window: horizontal bounding box of the disc grown by the sphere radius
    ex = rad * math.sqrt(max(0.0, 1.0 - nx_ * nx_)) + rs
    ey = rad * math.sqrt(max(0.0, 1.0 - ny_ * ny_)) + rs
    zlow = cz - rad * math.sqrt(max(0.0, 1.0 - nz_ * nz_))
    reach2 = (rad + rs) * (rad + rs)
    res = tp[T_RES]
    nxg = int(tp[T_NX])
    nyg = int(tp[T_NY])
    j0 = max(0, int(math.floor((cx - ex - tp[T_X0]) / res)))
    j1 = min(nxg - 1, int(math.ceil((cx + ex - tp[T_X0]) / res)))
    i0 = max(0, int(math.floor((cy - ey - tp[T_Y0]) / res)))
    i1 = min(nyg - 1, int(math.ceil((cy + ey - tp[T_Y0]) / res)))
    # Narrow the window with the terrain's neighbourhood bounds, exactly: a sphere can only
    # be within R + r of the centre if its horizontal distance is below
    # hr = sqrt((R + r)^2 - (c_z - z_max)^2), and its grid point lies at most off_max further.
    # On gentle ground this leaves a few of the ~60-95 samples of the window.
    zmax, offmax = sphere_window_bounds(ter, i0, i1, j0, j1)
    gap = cz - zmax
    if gap > 0.0:
        h2 = reach2 - gap * gap
        if h2 <= 0.0:
            i1 = i0 - 1          # every sphere around is out of reach: no contact
        else:
            hr = math.sqrt(h2) + offmax + 1e-9
            j0 = max(j0, int(math.floor((cx - hr - tp[T_X0]) / res)))
            j1 = min(j1, int(math.ceil((cx + hr - tp[T_X0]) / res)))
            i0 = max(i0, int(math.floor((cy - hr - tp[T_Y0]) / res)))
            i1 = min(i1, int(math.ceil((cy + hr - tp[T_Y0]) / res)))
    fsum = 0.0
    fnx = 0.0
    fny = 0.0
    fnz = 0.0
    qx_ = 0.0
    qy_ = 0.0
    qz_ = 0.0
    gvx = 0.0
    gvy = 0.0
    gvz = 0.0
    tcx = 0.0
    tcy = 0.0
    tcz = 0.0
    fmax = 0.0
    kbest = -1
    npatch = 0
    for i in range(i0, i1 + 1):
        base = i * nxg
        for j in range(j0, j1 + 1):
            k = base + j
            if sphi[k, SPI_VALID] == 0:
                continue
            pidx = sphi[k, SPI_PART]
            slot = -1
            if pidx >= 0:
                slot = scratch[pidx]
            if slot >= 0:
                so = int(P[P_OFF_PART]) + PT_SIZE * slot
                sx, sy, sz = xs[so], xs[so + 1], xs[so + 2]
            else:
                sx, sy, sz = sph[k, 0], sph[k, 1], sph[k, 2]
            if sz + rs <= zlow:
                continue
            dx = sx - cx
            dy = sy - cy
            dz = sz - cz
            if dx * dx + dy * dy + dz * dz >= reach2:
                continue          # farther than R + r from the wheel centre: cannot touch
            h = dx * nx_ + dy * ny_ + dz * nz_
            px = dx - h * nx_
            py = dy - h * ny_
            pz = dz - h * nz_
            rho = math.sqrt(px * px + py * py + pz * pz)
            if rho <= rad:
                qx, qy, qz = sx - h * nx_, sy - h * ny_, sz - h * nz_
            else:
                s = rad / rho
                qx, qy, qz = cx + px * s, cy + py * s, cz + pz * s
            ex_ = qx - sx
            ey_ = qy - sy
            ez_ = qz - sz
            dist = math.sqrt(ex_ * ex_ + ey_ * ey_ + ez_ * ez_)
            pen = rs - dist
            if pen <= 0.0 or dist < 1e-12:
                continue
            if pidx >= 0 and slot < 0:
                # first touch of a resting soil particle: it joins the active table
                slot = activate_particle(P, ter, work, xs, xi, pidx)
            ex_ /= dist
            ey_ /= dist
            ez_ /= dist
            rx, ry, rz = qx - cx, qy - cy, qz - cz
            f = kc * pen          # spring part per sphere (> 0); damping acts on the patch
            fx, fy, fz = f * ex_, f * ey_, f * ez_
            add_force_at(F, T, xs, oa, fx, fy, fz, qx, qy, qz)
            tcx += ry * fz - rz * fy
            tcy += rz * fx - rx * fz
            tcz += rx * fy - ry * fx
            fnx += fx
            fny += fy
            fnz += fz
            fsum += f
            qx_ += f * qx
            qy_ += f * qy
            qz_ += f * qz
            if f > fmax:
                fmax = f
                kbest = k
            if slot >= 0:
                pf[slot, 0] -= fx
                pf[slot, 1] -= fy
                pf[slot, 2] -= fz
                ptouch[slot] = 1
                if pf[slot, 3] == 0.0 and npatch < plist.shape[0]:
                    plist[npatch] = slot
                    npatch += 1
                pf[slot, 3] += f
                so = int(P[P_OFF_PART]) + PT_SIZE * slot
                gvx += f * xs[so + 3]
                gvy += f * xs[so + 4]
                gvz += f * xs[so + 5]
    ow = int(P[P_OFF_WOUT]) + W_SIZE * w
    ost = int(P[P_OFF_STICK]) + 3 * w
    if fsum <= 0.0:
        for k in range(W_SIZE):
            xs[ow + k] = 0.0
        for k in range(3):
            xs[ost + k] = 0.0
        xi[I_SLIDE + w] = 0
        return 0.0
    nmag = math.sqrt(fnx * fnx + fny * fny + fnz * fnz)
    if nmag < 1e-12:
        nmag = 1e-12
    nbx, nby, nbz = fnx / nmag, fny / nmag, fnz / nmag
    pbx, pby, pbz = qx_ / fsum, qy_ / fsum, qz_ / fsum
    mu_s = sph[kbest, SPH_MU_S]
    mu_k = sph[kbest, SPH_MU_K]
    sticky = sphi[kbest, SPI_STICKY]
    # slip velocity of the patch: wheel material point minus ground (particles) velocity
    vx, vy, vz = point_velocity(xs, oa, pbx, pby, pbz)
    rx, ry, rz = pbx - cx, pby - cy, pbz - cz
    vx += spin_rate * (ny_ * rz - nz_ * ry) - gvx / fsum
    vy += spin_rate * (nz_ * rx - nx_ * rz) - gvy / fsum
    vz += spin_rate * (nx_ * ry - ny_ * rx) - gvz / fsum
    vn = vx * nbx + vy * nby + vz * nbz
    vtx, vty, vtz = vx - vn * nbx, vy - vn * nby, vz - vn * nbz
    vt = math.sqrt(vtx * vtx + vty * vty + vtz * vtz)
    # longitudinal direction = axle axis × patch normal; lateral completes the frame
    lx = ny_ * nbz - nz_ * nby
    ly = nz_ * nbx - nx_ * nbz
    lz = nx_ * nby - ny_ * nbx
    ln = math.sqrt(lx * lx + ly * ly + lz * lz)
    if ln > 1e-9:
        lx, ly, lz = lx / ln, ly / ln, lz / ln
    tx_ = nby * lz - nbz * ly
    ty_ = nbz * lx - nbx * lz
    tz_ = nbx * ly - nby * lx
    # penalty damping on the patch: c times the approach rate along the patch normal, clamped
    # so that the total normal force never pulls
    fd = -cc * vn
    if nmag + fd < 0.0:
        fd = -nmag
    N = nmag + fd
    ftx = 0.0
    fty = 0.0
    ftz = 0.0
    if sticky != 0:
        # anchor spring elongation, kept in the current tangent plane
        s0, s1, s2 = xs[ost], xs[ost + 1], xs[ost + 2]
        sn = s0 * nbx + s1 * nby + s2 * nbz
        s0 -= sn * nbx
        s1 -= sn * nby
        s2 -= sn * nbz
        kt = P[P_K_STICKY]
        ct = P[P_C_STICKY]
        if xi[I_SLIDE + w] == 1 and vt < P[P_V_STICK]:
            xi[I_SLIDE + w] = 0       # slow enough: the contact sticks again
        if xi[I_SLIDE + w] == 0:
            s0 += vtx * dt
            s1 += vty * dt
            s2 += vtz * dt
            ftx = -kt * s0 - ct * vtx
            fty = -kt * s1 - ct * vty
            ftz = -kt * s2 - ct * vtz
            ft_norm = math.sqrt(ftx * ftx + fty * fty + ftz * ftz)
            if ft_norm > mu_s * N:
                # Coulomb cone exceeded: break away, slide with the kinetic force
                xi[I_SLIDE + w] = 1
                scale = mu_k * N / ft_norm
                ftx *= scale
                fty *= scale
                ftz *= scale
                s0, s1, s2 = -ftx / kt, -fty / kt, -ftz / kt
        else:
            scale = mu_k * N / max(vt, P[P_V_REG])
            ftx, fty, ftz = -scale * vtx, -scale * vty, -scale * vtz
            s0, s1, s2 = -ftx / kt, -fty / kt, -ftz / kt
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
    ftx += fd * nbx      # from here on: friction + normal damping, both applied at the patch
    fty += fd * nby
    ftz += fd * nbz
    add_force_at(F, T, xs, oa, ftx, fty, ftz, pbx, pby, pbz)
    tcx += ry * ftz - rz * fty
    tcy += rz * ftx - rx * ftz
    tcz += rx * fty - ry * ftx
    # the friction reaction acts on the touched particles in proportion to their load
    for m in range(npatch):
        slot = plist[m]
        share = pf[slot, 3] / fsum
        pf[slot, 0] -= share * ftx
        pf[slot, 1] -= share * fty
        pf[slot, 2] -= share * ftz
        pf[slot, 3] = 0.0
    ty = tcx * nx_ + tcy * ny_ + tcz * nz_
    xs[ow + W_N] = N
    xs[ow + W_CONTACT] = 1.0
    xs[ow + W_SLIP_LONG] = vtx * lx + vty * ly + vtz * lz
    xs[ow + W_SLIP_LAT] = vtx * tx_ + vty * ty_ + vtz * tz_
    xs[ow + W_TY] = ty
    xs[ow + W_MU_S] = mu_s
    xs[ow + W_MU_K] = mu_k
    xs[ow + W_PX] = pbx
    xs[ow + W_PX + 1] = pby
    xs[ow + W_PX + 2] = pbz
    ftx -= fd * nbx
    fty -= fd * nby
    ftz -= fd * nbz
    xs[ow + W_FT] = math.sqrt(ftx * ftx + fty * fty + ftz * ftz)
    return ty
