"""Obstacles and the rover body in compiled code: wheel push-back and body clearance.

Obstacles are packed as their hierarchical disc covers (docs/DESIGN.md §3): one coarse
bounding disc per obstacle (``obs`` rows: cx, cy, r, top z, first fine disc, count, first
polygon vertex, vertex count) and the finest-level discs
(``obs_fine`` rows: cx, cy, r).  Every disc is a vertical cylinder from the ground to the
obstacle top.

- A wheel (seen from above: the segment c ± R·f along its rolling direction f) that enters an
  obstacle footprint below its top is pushed out horizontally by a penalty spring–damper, so a
  wheel cannot drive through an obstacle.  The footprint polygons are stored after the fine
  discs in ``obs_fine`` (rows x, y, 0; ``obs`` columns 6, 7 = first row, vertex count).
- :func:`body_clearance` is the smallest signed distance between the body box and the terrain
  spheres / obstacle discs (< 0: collision), used by the ``collision`` constraint.
"""

from __future__ import annotations

import math

from numba import njit

from rover_kinoplan.physics.layout import (OB_COUNT, OB_FIRST, OB_NPOLY, OB_POLY, OB_TOP,
                                           P_BOX_HX, P_BOX_HY, P_BOX_HZ, P_C_CONTACT,
                                           P_HALF_TRACK, P_K_CONTACT, P_WHEEL_R, RB, RB_P,
                                           S_AXLE, S_BODY, SPH_OFFB, SPH_ZB, SPI_VALID,
                                           T_BOUND_W, T_NX, T_NY, T_RES, T_SPHERE_R, T_X0,
                                           T_Y0)
from rover_kinoplan.physics.rigid import add_force_at, point_velocity
from rover_kinoplan.physics.world import OBSTACLE_QUERY_REACH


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
def obstacle_range(ter, x, y, need):
    """The obstacles that may lie within ``need`` of (x, y) (module ``world``, ``obk``).

    :param need: reach the caller needs beyond an obstacle's bounding radius [m]
    :return: ``(listed, lo, hi)``: obstacle ``ter.obk_list[q]`` for q in lo..hi−1 when
        ``listed``, else every obstacle b = q in 0..m−1 (more reach than the buckets cover,
        a point outside them, or no buckets)
    """
    obk = ter.obk
    m = ter.obs.shape[0]
    if obk.shape[0] < 5 or need > OBSTACLE_QUERY_REACH:
        return False, 0, m
    side = obk[2]
    nbx = int(obk[3])
    nby = int(obk[4])
    fj = (x - obk[0]) / side
    fi = (y - obk[1]) / side
    if not (0.0 <= fj < nbx and 0.0 <= fi < nby):
        return False, 0, m
    q = int(fi) * nbx + int(fj)
    return True, ter.obk_start[q], ter.obk_start[q + 1]


@njit(cache=True, inline='always')
def _segment_disc(cx, cy, fx, fy, half, dx, dy):
    """Closest point of the segment c ± half·f to (dx, dy) and its distance [m]."""
    t = (dx - cx) * fx + (dy - cy) * fy
    t = half if t > half else (-half if t < -half else t)
    px = cx + t * fx
    py = cy + t * fy
    return px, py, math.hypot(px - dx, py - dy)


@njit(cache=True, inline='always')
def _inside_depth(obs_fine, first, count, px, py):
    """Depth of (px, py) inside polygon ``obs_fine[first:first+count, :2]`` and the closest
    boundary point; depth ≤ 0 when outside (even–odd rule)."""
    inside = False
    best = 1e18
    bx, by = px, py
    j = first + count - 1
    for i in range(first, first + count):
        x1, y1 = obs_fine[j, 0], obs_fine[j, 1]
        x2, y2 = obs_fine[i, 0], obs_fine[i, 1]
        if (y2 > py) != (y1 > py):
            xc = x2 + (py - y2) * (x1 - x2) / (y1 - y2)
            if px < xc:
                inside = not inside
        ex, ey = x1 - x2, y1 - y2
        L2 = ex * ex + ey * ey
        t = ((px - x2) * ex + (py - y2) * ey) / L2 if L2 > 0.0 else 0.0
        t = 1.0 if t > 1.0 else (0.0 if t < 0.0 else t)
        qx, qy = x2 + t * ex, y2 + t * ey
        d2 = (qx - px) ** 2 + (qy - py) ** 2
        if d2 < best:
            best = d2
            bx, by = qx, qy
        j = i
    if not inside:
        return 0.0, bx, by
    return math.sqrt(best), bx, by


@njit(cache=True, inline='always')
def wheel_obstacles(P, ter, xs, w, R, F, T):
    """Accumulate the horizontal push of obstacles on wheel ``w`` onto its axle.

    Seen from above the wheel is the segment c ± R·f along its rolling direction f; five
    points along it are tested against the obstacle footprint polygons (rows
    ``obs[b, OB_POLY]`` .. of ``obs_fine``), after a coarse test against the bounding disc.
    An inside point is pushed out toward the nearest boundary point by a penalty spring–damper
    (the union of fine discs has valleys between discs along which a thin wheel could slip,
    so the exact footprint is used here; the body test uses the disc cover).
    """
    obs, obs_fine = ter.obs, ter.obs_fine
    if obs.shape[0] == 0:
        return
    a = w // 2
    oa = S_AXLE + RB * a
    side = 1.0 if w % 2 == 0 else -1.0
    ht = P[P_HALF_TRACK] * side
    cx = xs[oa + RB_P] + R[0, 1] * ht
    cy = xs[oa + RB_P + 1] + R[1, 1] * ht
    cz = xs[oa + RB_P + 2] + R[2, 1] * ht
    rad = P[P_WHEEL_R]
    # rolling direction seen from above = axle axis × z
    fx, fy = R[1, 1], -R[0, 1]
    fn = math.hypot(fx, fy)
    if fn < 1e-9:
        return
    fx /= fn
    fy /= fn
    listed, lo, hi = obstacle_range(ter, cx, cy, rad)
    for q in range(lo, hi):
        b = ter.obk_list[q] if listed else q
        if cz - rad >= obs[b, OB_TOP]:
            continue
        _, _, d = _segment_disc(cx, cy, fx, fy, rad, obs[b, 0], obs[b, 1])
        if d >= obs[b, 2]:
            continue
        first = int(obs[b, OB_POLY])
        count = int(obs[b, OB_NPOLY])
        for m in range(5):
            s = (m - 2) * 0.5 * rad
            px, py = cx + s * fx, cy + s * fy
            depth, qx, qy = _inside_depth(obs_fine, first, count, px, py)
            if depth <= 0.0:
                continue
            ex = (qx - px) / depth
            ey = (qy - py) / depth
            vx, vy, _ = point_velocity(xs, oa, px, py, cz)
            f = P[P_K_CONTACT] * depth - P[P_C_CONTACT] * (vx * ex + vy * ey)
            if f > 0.0:
                add_force_at(F, T, xs, oa, f * ex, f * ey, 0.0, px, py, cz)


@njit(cache=True, inline='always')
def body_clearance(P, ter, xs, Rb, cap):
    """Smallest signed distance between the body box and terrain spheres / obstacles [m].

    The box (half extents ``P_BOX_H*``) is centred at the body reference point.  Spheres are
    tested exactly (point-to-box distance minus radius) inside the grid window under the box;
    obstacle discs as vertical cylinders against the box footprint below the obstacle top.

    :param cap: clearances above ``cap`` [m] are reported as ``cap``; spheres whose top lies
        more than ``cap`` below the box are skipped (the constraint only needs the sign, so it
        passes 0 and pays only for spheres reaching above the box bottom)
    :return: clearance [m], exact up to ``cap``; negative when penetrating
    """
    tp, sph, sphi, obs, obs_fine = ter.tp, ter.sph, ter.sphi, ter.obs, ter.obs_fine
    hx, hy, hz = P[P_BOX_HX], P[P_BOX_HY], P[P_BOX_HZ]
    bx, by, bz = xs[S_BODY + RB_P], xs[S_BODY + RB_P + 1], xs[S_BODY + RB_P + 2]
    # horizontal and vertical reach of the box
    ex = abs(Rb[0, 0]) * hx + abs(Rb[0, 1]) * hy + abs(Rb[0, 2]) * hz
    ey = abs(Rb[1, 0]) * hx + abs(Rb[1, 1]) * hy + abs(Rb[1, 2]) * hz
    ez = abs(Rb[2, 0]) * hx + abs(Rb[2, 1]) * hy + abs(Rb[2, 2]) * hz
    zlow = bz - ez
    rs = tp[T_SPHERE_R]
    res = tp[T_RES]
    best = cap
    j0 = max(0, int(math.floor((bx - ex - rs - tp[T_X0]) / res)))
    j1 = min(int(tp[T_NX]) - 1, int(math.ceil((bx + ex + rs - tp[T_X0]) / res)))
    i0 = max(0, int(math.floor((by - ey - rs - tp[T_Y0]) / res)))
    i1 = min(int(tp[T_NY]) - 1, int(math.ceil((by + ey + rs - tp[T_Y0]) / res)))
    nx = int(tp[T_NX])
    if zlow - (sphere_window_bounds(ter, i0, i1, j0, j1)[0] + rs) > best:
        i1 = i0 - 1     # even the highest sphere top is farther below the box than ``best``
    for i in range(i0, i1 + 1):
        for j in range(j0, j1 + 1):
            k = i * nx + j
            if sphi[k, SPI_VALID] == 0:
                continue
            sz = sph[k, 2]
            if zlow - (sz + rs) > best:
                continue      # its top is farther below the box than the best clearance yet
            dx, dy, dz = sph[k, 0] - bx, sph[k, 1] - by, sz - bz
            # into box axes, clamp, distance
            u = Rb[0, 0] * dx + Rb[1, 0] * dy + Rb[2, 0] * dz
            v = Rb[0, 1] * dx + Rb[1, 1] * dy + Rb[2, 1] * dz
            s = Rb[0, 2] * dx + Rb[1, 2] * dy + Rb[2, 2] * dz
            ou = max(abs(u) - hx, 0.0)
            ov = max(abs(v) - hy, 0.0)
            os = max(abs(s) - hz, 0.0)
            dist = math.sqrt(ou * ou + ov * ov + os * os)
            if dist == 0.0:
                dist = -min(hx - abs(u), hy - abs(v), hz - abs(s))
            c = dist - rs
            if c < best:
                best = c
    # an obstacle is needed when its bounding disc's clearance to the footprint is below
    # best + 1e-9 ≤ cap + 1e-9, i.e. its centre within r + the footprint's half diagonal +
    # cap + 1e-9 of the box centre
    listed, lo, hi = obstacle_range(ter, bx, by, math.hypot(hx, hy) + max(best, 0.0) + 1e-6)
    for q in range(lo, hi):
        b = ter.obk_list[q] if listed else q
        if zlow >= obs[b, OB_TOP]:
            continue
        # every fine disc lies inside the obstacle's bounding disc, so none is nearer than
        # it: an obstacle whose bounding disc is not nearer than the best clearance yet is
        # skipped, with exactly the same result (the margin keeps rounding from dropping a
        # fine disc tangent to the bounding one).  Scanning every fine disc of every
        # obstacle at every step doubled the cost of a step on fig7_obstacles.
        if _disc_clearance(Rb, bx, by, hx, hy, obs[b, 0], obs[b, 1], obs[b, 2]) >= best + 1e-9:
            continue
        first = int(obs[b, OB_FIRST])
        for m in range(first, first + int(obs[b, OB_COUNT])):
            c = _disc_clearance(Rb, bx, by, hx, hy, obs_fine[m, 0], obs_fine[m, 1],
                                obs_fine[m, 2])
            if c < best:
                best = c
    return best


@njit(cache=True, inline='always')
def _disc_clearance(Rb, bx, by, hx, hy, cx, cy, r):
    """Signed horizontal distance [m] from the body box footprint (yaw only) to a disc.

    :param Rb: body rotation matrix (3, 3); ``bx``, ``by`` box centre [m]; ``hx``, ``hy``
        half extents [m]
    :param cx: disc centre x [m]; ``cy`` y; ``r`` radius [m]
    :return: distance, negative inside (minus the depth of the centre in the footprint)
    """
    dx, dy = cx - bx, cy - by
    cyaw = math.hypot(Rb[0, 0], Rb[1, 0])
    fx, fy = Rb[0, 0] / cyaw, Rb[1, 0] / cyaw
    u = dx * fx + dy * fy
    v = -dx * fy + dy * fx
    ou = max(abs(u) - hx, 0.0)
    ov = max(abs(v) - hy, 0.0)
    if ou == 0.0 and ov == 0.0:
        return -min(hx - abs(u), hy - abs(v)) - r
    return math.hypot(ou, ov) - r
