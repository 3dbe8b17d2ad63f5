"""Each built-in task has a route the default rover can drive (turn radius rho_min).

A small hybrid-A* over (x, y, theta) with forward/backward arcs of radius rho_min and straight
steps searches for a route whose three body discs keep clear of obstacles, slippery cells,
blocked cells and slopes above 15 deg (sand is allowed).  This checks the scenario design,
not the planner: no dynamics, only curvature and clearance.
"""

import heapq
import math

import numpy as np
import pytest
from scipy import ndimage

from rover_kinoplan.config import KinoplanConfig
from rover_kinoplan.scenario import builtin_names, load_scenario
from rover_kinoplan.types import wrap_angle

STEP = 0.4                 # arc length of one primitive [m]
DISC_OFFSETS = (-0.5, 0.0, 0.5)   # body discs along the rover axis [m]
HALF_WIDTH = 0.5           # clearance each disc needs: 0.46 m half width over the wheels [m]


def clearance_map(t, steep_deg=15.0):
    gy, gx = np.gradient(t.grid.elevation, t.grid.resolution)
    steep = np.degrees(np.arctan(np.hypot(gx, gy))) > steep_deg
    forbidden = t.occupancy | t.regions.slippery_mask | steep
    return ndimage.distance_transform_edt(~forbidden) * t.grid.resolution


def drivable_route(t, start, goal, rho, *, max_expansions=60_000):
    """Length of a curvature-bounded clear route start -> goal, or None."""
    clear = clearance_map(t)
    res = t.grid.resolution
    ny, nx = clear.shape

    def ok(x, y, th):
        c, s = math.cos(th), math.sin(th)
        for o in DISC_OFFSETS:
            i, j = int(round((y + o * s) / res)), int(round((x + o * c) / res))
            if not (0 <= i < ny and 0 <= j < nx) or clear[i, j] < HALF_WIDTH:
                return False
        return True

    def key(x, y, th):
        return (int(round(x / 0.2)), int(round(y / 0.2)), int(round(th / (2 * math.pi / 48))) % 48)

    prims = [(d, k) for d in (1.0, -1.0) for k in (-1.0 / rho, 0.0, 1.0 / rho)]
    start_state = (start.x, start.y, start.theta)
    if not ok(*start_state):
        return None
    heap = [(start.distance(goal), 0.0, start_state)]
    seen = {key(*start_state)}
    for _ in range(max_expansions):
        if not heap:
            return None
        _, g, (x, y, th) = heapq.heappop(heap)
        if math.hypot(goal.x - x, goal.y - y) <= 0.5 and abs(wrap_angle(goal.theta - th)) <= 0.35:
            return g
        for d, kappa in prims:
            px, py, pth, good = x, y, th, True
            for _ in range(4):                       # 4 sub-steps of 0.1 m
                ds = d * STEP / 4
                pth_new = pth + kappa * ds
                if kappa:
                    px += (math.sin(pth_new) - math.sin(pth)) / kappa
                    py -= (math.cos(pth_new) - math.cos(pth)) / kappa
                else:
                    px += ds * math.cos(pth)
                    py += ds * math.sin(pth)
                pth = pth_new
                if not ok(px, py, pth):
                    good = False
                    break
            k = key(px, py, pth)
            if not good or k in seen:
                continue
            seen.add(k)
            g2 = g + STEP * (1.0 if d > 0 else 1.5)  # reversing costs a little more
            h = math.hypot(goal.x - px, goal.y - py)
            heapq.heappush(heap, (g2 + h, g2, (px, py, pth)))
    return None


@pytest.mark.parametrize('name', builtin_names())
def test_route_with_bounded_curvature_exists(name):
    s = load_scenario(name)
    rho = KinoplanConfig().rover.rho_min
    assert rho == pytest.approx(2.48, abs=0.01)
    length = drivable_route(s.terrain, s.start, s.goal, rho)
    assert length is not None, f'{name}: no curvature-bounded clear route'
    assert length < 3.0 * s.start.distance(s.goal)


def test_route_check_rejects_a_closed_world():
    """The checker itself can fail: close the fig5 detours with slippery ground."""
    s = load_scenario('fig5_slippery')
    labels = s.terrain.regions.labels.copy()
    labels[:, 95:125] = 1                      # a slippery band across the whole map
    from rover_kinoplan.terrain import build_terrain
    t = build_terrain(s.terrain.grid.elevation, 0.1, labels=labels,
                      classes={1: s.terrain.regions.classes[1]})
    assert drivable_route(t, s.start, s.goal, 2.48, max_expansions=20_000) is None
