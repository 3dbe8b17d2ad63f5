"""Reachability over frictionless ground by energy: the flood fill that knows momentum.

Where every wheel stands on μ_s = μ_k = 0 ground no wheel can push, whatever its torque: the
motors only spin the wheels, and the forces on the rover are gravity, the frictionless
normal forces of the ground and the obstacles' frictionless spring–dampers.  On such ground
the rover's energy per unit weight, E = z_G + |v_G|²/2g + I_z θ̇²/2Mg (z_G the height of the
centre of mass G of the whole rover), cannot grow: on a plane the normal forces are
perpendicular to it and only gravity acts along it; on curved ground the check keeps a margin
(:data:`MARGIN`).  Where a wheel has grip the speed and yaw-rate bounds cap E at the height
of G plus the kinetic energy those bounds allow (:func:`kinetic_height`).

So a cell of frictionless ground is reachable only through a chain of frictionless cells
from a cell with grip whose energy cap is high enough for G to rise to every cell on the
chain.  :func:`energy_reachable` computes the best such cap for every cell (a widest-path
search: the cap of a chain is the smallest of its cells' caps) and answers whether the
goal's disc is reached.  It is a necessary condition, an over-approximation of the reachable
set on the footprint-free grid: a goal it does not reach is unreachable (the suite's rising
μ = 0 lakes, :mod:`rover_kinoplan.bench.suite.infeasible`), a goal it reaches may still be
unreachable.

Height of G.  With every wheel on the ground, G lies h cos τ above the foot P of the normal
through it on the plane of the wheel contacts (τ the body tilt, h the height of G above flat
ground at rest, :func:`com_height_flat`); P is h sin τ sideways of the reference point.  Over
the contact reach around each cell the ground is fitted by a least-squares plane
(:func:`local_planes`: height c at the cell, slope, largest residual r); the contact plane
lies within r of it, so its tilt is at most the fitted one plus atan(2r/d) (track d) and

    c − r − δ + h cos τ − h sin τ tan τ  ≤  z_G  ≤  c + r + δ + h + h sin τ tan τ (+ MARGIN)

with δ the largest static sinkage (:class:`MomentumReach` ``g_lo``, ``g_hi``).
"""

from __future__ import annotations

import heapq
import math

import numpy as np
from scipy import ndimage

from rover_kinoplan.config.physics import PhysicsConfig
from rover_kinoplan.config.rover import RoverConfig

G = 9.81
#: energy margin [m of height] for what the bounds above do not cover: the suspension and
#: contact springs moving G relative to the contact plane, rocking of the body beyond the
#: contact plane's tilt, pitch and roll rates (unbounded by the constraints), and the work
#: the frictionless normal forces can do on curved ground
MARGIN = 0.02
#: most frictionless footprint-free cells the bound searches (a 50 m × 50 m lake at 0.1 m)
MAX_CELLS = 250_000


def contact_reach(rover: RoverConfig) -> float:
    """Largest horizontal distance from the reference point to a wheel's ground contact [m]:
    half the diagonal over the outer wheel rims.

    :param rover: rover parameters
    """
    return math.hypot(0.5 * rover.length + rover.wheel_radius,
                      0.5 * (rover.track + rover.wheel_width))


def com_height_flat(rover: RoverConfig, sinkage: float) -> float:
    """Height h of the rover's centre of mass above flat ground at rest [m].

    The axle centres stand R − δ above the ground and the body centre −axle_z above them
    (:func:`rover_kinoplan.physics.place`).

    :param rover: rover parameters
    :param sinkage: static penetration δ of a wheel [m]
    """
    axle = rover.wheel_radius - sinkage
    body = axle - rover.axle_z
    return (rover.body_mass * body + rover.n_axles * rover.axle_mass * axle) / rover.total_mass


def kinetic_height(rover: RoverConfig, physics: PhysicsConfig) -> float:
    """Largest kinetic energy per unit weight the constraints allow where a wheel has grip [m].

    The forward speed is bounded by V_max + tolerance, the sideways speed of the body by the
    lateral slip bound plus the yaw rate times half the wheelbase (the wheels' lateral slip is
    bounded), the yaw rate by θ̇_max (1 + tolerance/V_max).

    :param rover: rover parameters
    :param physics: physics parameters (tolerances, slip bound)
    """
    v_fwd = rover.v_max + physics.speed_tolerance
    w = rover.yaw_rate_max * (1.0 + physics.speed_tolerance / max(rover.v_max, 1e-9))
    v_lat = physics.slip_lat_max + w * 0.5 * rover.length
    i_zz = rover.body_inertia[2] + rover.n_axles * rover.axle_inertia[2]
    i_zz += sum(rover.axle_mass * x * x for x in rover.axle_x)
    return (v_fwd ** 2 + v_lat ** 2) / (2.0 * G) + i_zz * w * w / (2.0 * rover.total_mass * G)


def local_planes(z: np.ndarray, res: float, radius: float):
    """Least-squares plane of the samples within ``radius`` of every sample.

    Over a disc centred on the sample the fit decouples: the height at the centre is the
    disc mean and each slope component is Σ dx·z / Σ dx².  Samples near the window border
    use the nearest border value (they lie outside what the caller consults).

    :param z: heights (ny, nx) [m], finite
    :param res: sample spacing [m]
    :param radius: disc radius [m]
    :return: (centre height (ny, nx) [m], slope magnitude tan β (ny, nx) [-], largest
        |residual| over the disc (ny, nx) [m])
    """
    k = int(math.ceil(radius / res))
    offs = [(di, dj) for di in range(-k, k + 1) for dj in range(-k, k + 1)
            if (di * di + dj * dj) * res * res <= radius * radius]
    zp = np.pad(z, k, mode='edge')
    ny, nx = z.shape

    def shifted(di, dj):
        return zp[k + di:k + di + ny, k + dj:k + dj + nx]

    n = len(offs)
    s2 = sum((di * res) ** 2 for di, _ in offs)
    mean = sum(shifted(di, dj) for di, dj in offs) / n
    gy = sum(shifted(di, dj) * (di * res) for di, dj in offs) / s2
    gx = sum(shifted(di, dj) * (dj * res) for di, dj in offs) / s2
    resid = np.zeros_like(z)
    for di, dj in offs:
        np.maximum(resid, np.abs(shifted(di, dj) - mean - gy * di * res - gx * dj * res),
                   out=resid)
    return mean, np.hypot(gx, gy), resid


class MomentumReach:
    """Energy-bounded reachability of one terrain for one rover (built once per planner).

    :param terrain: the terrain (``grid``, ``regions.mu_static``/``mu_kinetic``,
        ``regions.soil_modulus``)
    :param rover: rover parameters
    :param physics: physics parameters
    :param free: the planner's free space (:class:`.freespace.FreeSpace`: its footprint-free
        mask of the reference point and its position → sample lookup)
    :param sinkage: static wheel penetration on rigid ground [m]
    :param soil_sinkage: largest static wheel penetration on the terrain's soils [m]
    """

    def __init__(self, terrain, rover: RoverConfig, physics: PhysicsConfig, free,
                 sinkage: float, soil_sinkage: float):
        self.grid = terrain.grid
        res = self.grid.resolution
        reg = terrain.regions
        friction = (np.asarray(reg.mu_static) > 0.0) | (np.asarray(reg.mu_kinetic) > 0.0)
        self._space = free
        self.free = np.asarray(free.free, bool)
        #: no wheel can touch ground with friction: every friction sample (a wheel may use
        #: the neighbouring samples of its contact point) is beyond the contact reach
        reach = contact_reach(rover) + res * math.sqrt(2.0)
        if friction.all():
            self.no_grip = np.zeros(friction.shape, bool)
        else:
            dist = ndimage.distance_transform_edt(~friction) * res if friction.any() \
                else np.full(friction.shape, np.inf)
            self.no_grip = dist > reach
        n_free = int((self.no_grip & self.free).sum())
        # the widest-path search runs in Python, ~2 µs a cell: beyond MAX_CELLS frictionless
        # cells it would cost more than it can save, so the bound abstains there
        self.active = 0 < n_free <= MAX_CELLS
        if not self.active:
            return
        z = np.asarray(self.grid.elevation, float)
        if not np.isfinite(z[self.free]).all():
            self.active = False
            return
        # only the frictionless cells and the grip cells beside them are ever consulted
        rows, cols = np.nonzero(self.no_grip)
        pad = int(math.ceil(reach / res)) + 2
        ny, nx = z.shape
        i0, i1 = max(0, rows.min() - pad), min(ny, rows.max() + pad + 1)
        j0, j1 = max(0, cols.min() - pad), min(nx, cols.max() + pad + 1)
        c, slope, resid = local_planes(z[i0:i1, j0:j1], res, reach)
        delta = max(sinkage, soil_sinkage)
        h = com_height_flat(rover, sinkage)
        # the contact plane's tilt: the local plane's, plus what a residual r can add
        tau = np.arctan(slope) + np.arctan(2.0 * resid / rover.track)
        tilt_shift = h * np.sin(tau) * np.tan(tau)
        #: lower and upper bounds of the height of G over each cell [m] (−∞/+∞ outside the
        #: window, where they are never used)
        self.g_lo = np.full(z.shape, np.inf)
        self.g_hi = np.full(z.shape, -np.inf)
        self.g_lo[i0:i1, j0:j1] = c - resid - delta + h * np.cos(tau) - tilt_shift
        self.g_hi[i0:i1, j0:j1] = c + resid + delta + h + tilt_shift + MARGIN
        self.kinetic = kinetic_height(rover, physics)

    def reached(self, start_ij: tuple[int, int]) -> np.ndarray:
        """Cells the reference point may reach from rest at ``start_ij`` (bool, (ny, nx)).

        Grip cells connected through grip cells are reached together; frictionless cells
        carry the best energy cap of a chain into them (a max-heap over the caps).
        """
        free, ng = self.free, self.no_grip
        grip = free & ~ng
        eight = np.ones((3, 3), bool)
        labels, _ = ndimage.label(grip, structure=eight)
        ny, nx = free.shape
        cap = np.full(free.shape, -np.inf)
        comp_done = np.zeros(labels.max() + 1, bool)
        boxes = ndimage.find_objects(labels)
        heap: list[tuple[float, int, int]] = []
        reached = np.zeros(free.shape, bool)

        def open_component(k: int) -> None:
            comp_done[k] = True
            box = boxes[k - 1]
            cells = labels[box] == k
            reached[box][cells] = True
            # frictionless neighbours of the component, each with its best entry cap
            ii, jj = np.nonzero(cells)
            ii, jj = ii + box[0].start, jj + box[1].start
            for di in (-1, 0, 1):
                for dj in (-1, 0, 1):
                    a, b = ii + di, jj + dj
                    ok = (a >= 0) & (a < ny) & (b >= 0) & (b < nx)
                    a, b, src = a[ok], b[ok], (ii[ok], jj[ok])
                    nbr = free[a, b] & ng[a, b]
                    for p, q, c in zip(a[nbr], b[nbr], self.g_hi[src][nbr] + self.kinetic):
                        push(int(p), int(q), float(c))

        def push(i: int, j: int, c: float) -> None:
            c = min(c, self.g_hi[i, j] + self.kinetic)
            if c > cap[i, j] and self.g_lo[i, j] <= c:
                cap[i, j] = c
                heapq.heappush(heap, (-c, i, j))

        si, sj = start_ij
        if labels[si, sj]:
            open_component(int(labels[si, sj]))
        elif free[si, sj]:
            push(si, sj, float(self.g_hi[si, sj]))  # at rest: no kinetic energy
        while heap:
            c, i, j = heapq.heappop(heap)
            c = -c
            if c < cap[i, j]:
                continue
            reached[i, j] = True
            for di in (-1, 0, 1):
                for dj in (-1, 0, 1):
                    a, b = i + di, j + dj
                    if not (0 <= a < ny and 0 <= b < nx) or not free[a, b]:
                        continue
                    k = int(labels[a, b])
                    if k:
                        if not comp_done[k] and self.g_lo[a, b] <= c:
                            open_component(k)
                    else:
                        push(a, b, c)
        return reached

    def goal_unreachable(self, start, goal, tol_xy: float) -> str | None:
        """Why no trajectory can end within ``tol_xy`` of the goal, or None when the energy
        bound does not prove it (always None on a map without frictionless ground).

        :param start: start pose (x, y) [m]
        :param goal: goal pose (x, y) [m]
        :param tol_xy: goal radius [m]
        """
        if not self.active:
            return None
        start_ij = self._space.index(start.x, start.y)
        if start_ij is None:
            return None
        reached = self.reached(start_ij)
        g = self.grid
        ny, nx = self.free.shape
        res = g.resolution
        gi, gj = g.world_to_index(goal.x, goal.y)
        r = int(math.ceil(tol_xy / res)) + 1
        i0, i1 = max(0, int(gi) - r), min(ny, int(gi) + r + 2)
        j0, j1 = max(0, int(gj) - r), min(nx, int(gj) + r + 2)
        ii, jj = np.mgrid[i0:i1, j0:j1]
        near = np.hypot((ii - float(gi)) * res, (jj - float(gj)) * res) <= tol_xy + res
        if reached[i0:i1, j0:j1][near].any():
            return None
        return ('the goal lies beyond frictionless ground that the rover cannot cross: the '
                f'speed bound gives it at most {self.kinetic * 100.0:.1f} cm of climb on '
                'momentum where no wheel has grip')
