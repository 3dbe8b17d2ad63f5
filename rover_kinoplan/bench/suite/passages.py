"""Narrow passages: dead-end corridors that need a reversal, and gaps in a full-width wall.

Walls are 0.3 m thick, 1 m tall boxes on gentle ground (≤ 2°, default friction).  The
corridor the construction keeps clear is the passage itself: its half width is the
passage's half width less 5 cm, at least footprint disc (0.50 m) + 0.2 m.
"""

from __future__ import annotations

import math

import numpy as np

from rover_kinoplan.bench.suite.relief import grid, scale_to_slope, spectral
from rover_kinoplan.bench.suite.task import Task
from rover_kinoplan.types import Pose2D

_SIZE = (14.0, 10.0)
_RES = 0.1
_WALL = 0.3               # wall thickness [m]
_HEIGHT = 1.0             # wall height [m]
#: passage widths, one per task [m] (footprint: 0.92 m over the wheels, disc radius 0.50 m)
WIDTHS = (1.6, 1.8, 1.7, 2.0)


def _box(x0: float, x1: float, y0: float, y1: float) -> dict:
    """An axis-aligned wall box covering [x0, x1] × [y0, y1] [m]."""
    return {'shape': 'box', 'center': [round(0.5 * (x0 + x1), 4), round(0.5 * (y0 + y1), 4)],
            'size': [round(x1 - x0, 4), round(y1 - y0, 4)], 'yaw': 0.0, 'height': _HEIGHT}


def passages(index: int) -> Task:
    """Tasks 0 and 1: start 1.4 m from the closed end of a 6 m dead-end corridor, facing it,
    goal behind the corridor's mouth (reached only by backing out: forward motion has 0.6 m
    of room, a forward U-turn needs 2 ρ_min + footprint ≈ 2.7 m of width and the rover cannot
    turn on the spot).  Tasks 2 and 3: one gap in a full-width wall at x = 7 m.

    Feasible by construction: the route runs along the passage's axis, which is clear for
    half the passage width on either side (≥ 0.8 m, the footprint disc being 0.50 m), and
    outside it the ground is open (no other obstacle) and gentle (≤ 2°).

    :param index: task number within the family, 0 ≤ index < 4
    :return: the task
    """
    rng = np.random.default_rng(14_800 + index)
    X, Y = grid(_SIZE, _RES)
    z = scale_to_slope(spectral(rng, X.shape, _RES, 3.6), _RES, 2.0)
    w = WIDTHS[index]
    yc = round(float(rng.uniform(4.0, 6.0)), 2)
    if index < 2:
        x0, x1 = 6.0, 12.0
        lo, hi = yc - 0.5 * w, yc + 0.5 * w
        obstacles = (_box(x0, x1 + _WALL, lo - _WALL, lo), _box(x0, x1 + _WALL, hi, hi + _WALL),
                     _box(x1, x1 + _WALL, lo, hi))
        start = Pose2D(x1 - 1.4, yc, 0.0)
        gy = round(float(rng.uniform(2.0, 8.0)), 2)
        theta = float(rng.choice([math.pi, 0.5 * math.pi, -0.5 * math.pi]))
        goal = Pose2D(2.5, gy, round(theta, 6))
        route = np.array([[start.x, yc], [x0 - 1.5, yc], [goal.x, goal.y]])
        reason = (f'dead-end corridor {w:g} m wide (clear along its axis), open gentle ground '
                  'outside it; start faces the closed end, so the route backs out')
    else:
        xw = 7.0
        lo, hi = yc - 0.5 * w, yc + 0.5 * w
        # the walls stop 2 cm short of the map border (a footprint must lie on the map); the
        # border itself is a wall for the rover
        obstacles = (_box(xw, xw + _WALL, 0.02, lo), _box(xw, xw + _WALL, hi, _SIZE[1] - 0.02))
        ys, yg = (round(float(v), 2) for v in rng.uniform(2.5, 7.5, 2))
        start, goal = Pose2D(2.0, ys, 0.0), Pose2D(12.0, yg, 0.0)
        route = np.array([[2.0, ys], [xw - 2.0, yc], [xw + _WALL + 2.0, yc], [12.0, yg]])
        reason = f'gap {w:g} m wide in a full-width wall, clear along its axis; gentle ground'
    return Task(f'passages-{index:02d}', 'passages', True, reason, z, _RES,
                np.zeros(X.shape, np.uint8), {}, obstacles, start, goal, route,
                0.5 * w - 0.05, 3.0)
