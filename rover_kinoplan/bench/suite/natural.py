"""Natural-terrain families: crater fields with rocks, boulder fields, fractal rough ground.

All three keep a corridor of half width :data:`~.relief.CORRIDOR_HW` (footprint disc + 0.5 m)
free of obstacles along a known route, on default ground (μ_s 0.8, μ_k 0.6), with every
slope inside it far below the search's attitude bounds (roll/pitch 0.5 rad × margin 0.8 =
22.9°); see each generator for the numbers.
"""

from __future__ import annotations

import math

import numpy as np

from rover_kinoplan.bench.suite.relief import (CORRIDOR_HW, grid, heading, inside, pareto,
                                               point_route_distance, route_distance,
                                               scale_to_slope, spectral)
from rover_kinoplan.bench.suite.task import Task
from rover_kinoplan.types import Pose2D

_SIZE = (14.0, 10.0)      # map side lengths (x, y) [m]


def _straight_route(rng: np.random.Generator) -> np.ndarray:
    """Start near x = 2 m, goal near x = 12 m, both 3.5–6.5 m from the lower edge."""
    y0, y1 = rng.uniform(3.5, 6.5, 2)
    return np.array([[2.0, y0], [12.0, y1]])


def _poses(route: np.ndarray) -> tuple[Pose2D, Pose2D]:
    """Start and goal at the route's ends, both heading along its first/last segment."""
    th0, th1 = heading(route[0], route[1]), heading(route[-2], route[-1])
    return (Pose2D(float(route[0, 0]), float(route[0, 1]), round(th0, 6)),
            Pose2D(float(route[-1, 0]), float(route[-1, 1]), round(th1, 6)))


def crater(X: np.ndarray, Y: np.ndarray, cx: float, cy: float, radius: float) -> np.ndarray:
    """Height of one simple crater: a parabolic bowl 0.2 R deep below the surroundings and a
    rim 0.06 R high at r = R, falling off as (R/r)³ outside (continuous at the rim).

    :param X: sample x (ny, nx) [m]
    :param Y: sample y (ny, nx) [m]
    :param cx: centre x [m]
    :param cy: centre y [m]
    :param radius: rim radius R [m]
    :return: height change (ny, nx) [m]
    """
    depth, rim = 0.2 * radius, 0.06 * radius
    r = np.hypot(X - cx, Y - cy)
    inside = -depth + (depth + rim) * (r / radius) ** 2
    outside = rim * (radius / np.maximum(r, 1e-9)) ** 3
    return np.where(r <= radius, inside, outside)


def craters(index: int) -> Task:
    """Crater field with rocks on a 14 m × 10 m map at 0.1 m.

    Crater radii follow a power law p(R) ∝ R^−2.5 on [0.4, 2.5] m, rocks (cylinders 0.4–0.8 m
    tall) p(r) ∝ r^−3 on [0.08, 0.45] m, half of them strewn on crater rims as ejecta.
    Feasible by construction: a crater is only placed when its centre is more than
    2 R + half width from the straight start–goal route (beyond 2 R its rim tail is under
    0.0075 R high and 0.6° steep), a rock only when its disc stays outside the corridor, and
    the background relief is scaled to ≤ 3°; so the corridor (half width footprint + 0.5 m)
    is obstacle-free, default ground and gentler than about 4°.

    :param index: task number within the family (seeds the generator)
    :return: the task
    """
    rng = np.random.default_rng(14_100 + index)
    res = 0.1
    X, Y = grid(_SIZE, res)
    route = _straight_route(rng)
    z = scale_to_slope(spectral(rng, X.shape, res, 3.5), res, 3.0)
    kept = []
    for radius in pareto(rng, 45, 0.4, 2.5, 2.5):
        cx, cy = rng.uniform(0.0, _SIZE[0]), rng.uniform(0.0, _SIZE[1])
        if point_route_distance((cx, cy), route) < 2.0 * radius + CORRIDOR_HW:
            continue
        z = z + crater(X, Y, cx, cy, radius)
        kept.append((cx, cy, radius))
    obstacles = []
    for r in pareto(rng, 50, 0.08, 0.45, 3.0):
        if kept and rng.uniform() < 0.5:          # ejecta on a rim
            cx, cy, R = kept[rng.integers(len(kept))]
            a, rr = rng.uniform(0.0, 2.0 * math.pi), R * rng.uniform(0.9, 1.2)
            x, y = cx + rr * math.cos(a), cy + rr * math.sin(a)
        else:
            x, y = rng.uniform(0.0, _SIZE[0]), rng.uniform(0.0, _SIZE[1])
        if (not inside(x, y, r, _SIZE)
                or point_route_distance((x, y), route) < CORRIDOR_HW + r + 0.05):
            continue
        obstacles.append({'shape': 'cylinder', 'center': [round(x, 4), round(y, 4)],
                          'radius': round(float(r), 4),
                          'height': round(float(rng.uniform(0.4, 0.8)), 3)})
    start, goal = _poses(route)
    return Task(f'craters-{index:02d}', 'craters', True,
                'craters kept > 2R + half width and rocks kept outside a corridor of half '
                f'width {CORRIDOR_HW:.2f} m along the straight start-goal route; background '
                '<= 3 deg',
                z, res, np.zeros(X.shape, np.uint8), {}, tuple(obstacles), start, goal,
                route, CORRIDOR_HW, 5.0)


def boulders(index: int) -> Task:
    """Boulder field on a 14 m × 10 m map at 0.1 m: cylinders and yawed boxes.

    Boulder sizes follow p(s) ∝ s^−2.5 on [0.15, 0.7] m (radius, or half the box diagonal).
    Feasible by construction: the route is a two-segment polyline (start, a waypoint at
    x = 7 m, goal; a turn of at most about 35°, wider than the turning radius allows inside
    a 2 m wide corridor), and a boulder is kept only when its bounding circle stays outside
    the corridor of half width footprint + 0.5 m; background relief ≤ 4°.

    :param index: task number within the family (seeds the generator)
    :return: the task
    """
    rng = np.random.default_rng(14_200 + index)
    res = 0.1
    X, Y = grid(_SIZE, res)
    y0, ym, y1 = rng.uniform(3.5, 6.5, 3)
    route = np.array([[2.0, y0], [7.0, ym], [12.0, y1]])
    z = scale_to_slope(spectral(rng, X.shape, res, 3.3), res, 4.0)
    obstacles = []
    for s in pareto(rng, 40, 0.15, 0.7, 2.5):
        x, y = rng.uniform(0.0, _SIZE[0]), rng.uniform(0.0, _SIZE[1])
        if (not inside(x, y, s, _SIZE)
                or point_route_distance((x, y), route) < CORRIDOR_HW + s + 0.05):
            continue
        h = round(float(rng.uniform(0.4, 1.0)), 3)
        if rng.uniform() < 0.5:
            obstacles.append({'shape': 'cylinder', 'center': [round(x, 4), round(y, 4)],
                              'radius': round(float(s), 4), 'height': h})
        else:
            a = rng.uniform(0.3, 1.0)            # aspect: side lengths from the half diagonal
            w, l = 2 * s * math.sin(math.atan(a)), 2 * s * math.cos(math.atan(a))
            obstacles.append({'shape': 'box', 'center': [round(x, 4), round(y, 4)],
                              'size': [round(l, 4), round(w, 4)],
                              'yaw': round(float(rng.uniform(-math.pi, math.pi)), 4),
                              'height': h})
    start, goal = _poses(route)
    return Task(f'boulders-{index:02d}', 'boulders', True,
                f'boulders kept outside a corridor of half width {CORRIDOR_HW:.2f} m along a '
                'two-segment route; background <= 4 deg',
                z, res, np.zeros(X.shape, np.uint8), {}, tuple(obstacles), start, goal,
                route, CORRIDOR_HW, 5.0)


#: grid spacings of the fractal tasks [m], one per task
FRACTAL_RES = (0.05, 0.08, 0.1, 0.15, 0.2)


def fractal(index: int) -> Task:
    """Rough fractal ground (spectral synthesis, P(k) ∝ k^−β, β ∈ [3, 3.8]) on a 12 m × 8 m
    map at 0.05–0.2 m (one grid spacing per task, :data:`FRACTAL_RES`).

    Feasible by construction: the heights are scaled so that the steepest sample anywhere is
    12°, well below the search's 22.9° attitude bound; no obstacles, default ground.  Under
    the body: every point of the body box is within about 0.45 m (horizontally) of a wheel
    contact, so the ground under it rises at most 0.45 tan 12° ≈ 0.1 m above that contact,
    less than the 0.4 m from the ground to the body's underside.

    :param index: task number within the family, 0 ≤ index < 5
    :return: the task
    """
    rng = np.random.default_rng(14_300 + index)
    res = FRACTAL_RES[index]
    size = (12.0, 8.0)
    X, Y = grid(size, res)
    z = scale_to_slope(spectral(rng, X.shape, res, float(rng.uniform(3.0, 3.8))), res, 12.0)
    y0, y1 = rng.uniform(2.5, 5.5, 2)
    route = np.array([[2.0, y0], [10.0, y1]])
    start, goal = _poses(route)
    return Task(f'fractal-{index:02d}', 'fractal', True,
                f'fractal relief at {res:g} m scaled to a steepest sample of 12 deg; no '
                'obstacles',
                z, res, np.zeros(X.shape, np.uint8), {}, (), start, goal, route,
                CORRIDOR_HW, 12.0 + 1e-6)
