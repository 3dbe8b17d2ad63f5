"""Infeasible tasks, each with a proof: a walled-in goal, a goal on a slope beyond the
attitude bounds, and a μ = 0 lake that rises too much to coast across.

Tasks 0–2 are walled in, 3–5 steep, 6–8 lakes (:func:`infeasible`).
"""

from __future__ import annotations

import math

import numpy as np

from rover_kinoplan.bench.suite.relief import grid, scale_to_slope, spectral
from rover_kinoplan.bench.suite.task import Task
from rover_kinoplan.types import Pose2D

_RES = 0.1
#: inner half side of the wall ring around the goal, one per walled-in task [m]
RING_HALF = (1.6, 1.9, 2.3)
#: slope of the face the goal lies on, one per steep task [deg]
STEEP_DEG = (45.0, 48.0, 52.0)
#: (lake width [m], rise inside it [deg]), one per lake task
LAKES = ((5.0, 2.0), (6.0, 3.0), (7.0, 4.0))
#: largest body tilt at which roll and pitch both stay within 0.5 rad:
#: cos(tilt) = cos(roll) cos(pitch) ≥ cos²(0.5) → tilt ≤ 39.6° [deg]
MAX_TILT_DEG = math.degrees(math.acos(math.cos(0.5) ** 2))
#: the rover's contact points lie within this distance of its reference point [m]
#: (axles ±0.6 m, wheels ±0.46 m across, 0.2 m wheel radius, all with margin)
CONTACT_REACH = 1.0


def _walled(k: int) -> Task:
    """Goal inside a closed ring of four 0.3 m thick, 1 m tall walls.

    Infeasible: no path of the footprint disc (radius 0.50 m) crosses a wall, so the goal's
    free component differs from the start's (the planner's flood fill proves it).
    """
    rng = np.random.default_rng(14_900 + k)
    X, Y = grid((14.0, 10.0), _RES)
    z = scale_to_slope(spectral(rng, X.shape, _RES, 3.6), _RES, 2.0)
    s, t = RING_HALF[k], 0.3
    gx, gy = 10.0, round(float(rng.uniform(4.0, 6.0)), 2)
    walls = [((gx, gy + s + t / 2), (2 * s + 2 * t, t)), ((gx, gy - s - t / 2), (2 * s + 2 * t, t)),
             ((gx - s - t / 2, gy), (t, 2 * s)), ((gx + s + t / 2, gy), (t, 2 * s))]
    obstacles = tuple({'shape': 'box', 'center': [c[0], round(c[1], 4)], 'size': list(sz),
                       'yaw': 0.0, 'height': 1.0} for c, sz in walls)
    return Task(f'infeasible-{k:02d}', 'infeasible', False,
                f'walled-in goal: a closed ring of walls (inner half side {s:g} m) around it',
                z, _RES, np.zeros(X.shape, np.uint8), {}, obstacles,
                Pose2D(2.5, gy, 0.0), Pose2D(gx, gy, round(float(rng.uniform(-3.0, 3.0)), 6)))


def _steep(k: int) -> Task:
    """Goal in the middle of a full-width planar face of 45–52° (:data:`STEEP_DEG`).

    Infeasible: the goal must be reached at rest within 0.5 m, where every wheel contact
    (within :data:`CONTACT_REACH` of the rover) lies on the face, so the body is tilted by
    the face's angle; a tilt above :data:`MAX_TILT_DEG` (39.6°) has |roll| or |pitch|
    above 0.5 rad in every heading.  (At these angles μ_s 0.8 would not hold it either.)
    """
    alpha = math.radians(STEEP_DEG[k])
    X, Y = grid((14.0, 10.0), _RES)
    x0, length = 7.0, 4.0
    z = math.tan(alpha) * np.clip(X - x0, 0.0, length)
    theta = (0.0, 0.5 * math.pi, 0.25 * math.pi)[k]
    return Task(f'infeasible-{k + 3:02d}', 'infeasible', False,
                f'goal on a {STEEP_DEG[k]:g} deg face: body tilt > {MAX_TILT_DEG:.1f} deg '
                'breaks the 0.5 rad roll/pitch bounds in any heading',
                z, _RES, np.zeros(X.shape, np.uint8), {}, (),
                Pose2D(2.5, 5.0, 0.0), Pose2D(x0 + 0.5 * length, 5.0, round(theta, 6)))


def _lake(k: int) -> Task:
    """A full-width μ = 0 lake whose bed rises by β (2–4°) towards the goal's shore.

    Infeasible, by energy: once the rear wheels have left the near shore (reference point
    ≤ 0.8 m into the lake) no wheel has grip until the front wheels reach the far shore
    (reference point ≥ 0.8 m before it), so over W − 1.6 m the rover must climb
    (W − 1.6) tan β ≥ 0.119 m on its kinetic energy alone; at the speed bound (0.5 m/s plus
    its tolerance, < 0.55 m/s) that lifts it by at most v²/2g < 0.016 m.  The map border is a
    wall, so there is no way around.
    """
    width, rise = LAKES[k]
    a = 4.5
    b = a + width
    X, Y = grid((b + 3.5, 8.0), _RES)
    z = math.tan(math.radians(rise)) * np.clip(X - a, 0.0, width)
    labels = np.where((X >= a) & (X <= b), 1, 0).astype(np.uint8)
    classes = {1: {'name': 'frictionless', 'mu_static': 0.0, 'mu_kinetic': 0.0,
                   'sticky': False}}
    return Task(f'infeasible-{k + 6:02d}', 'infeasible', False,
                f'full-width mu = 0 lake {width:g} m wide rising {rise:g} deg: climbing it '
                'needs more kinetic energy than the speed bound allows',
                z, _RES, labels, classes, (), Pose2D(2.0, 4.0, 0.0), Pose2D(b + 1.5, 4.0, 0.0))


def infeasible(index: int) -> Task:
    """Infeasible task ``index`` (0–2 walled-in goal, 3–5 steep goal, 6–8 rising μ = 0 lake).

    :param index: task number within the family, 0 ≤ index < 9
    :return: the task (``feasible`` False, ``reason`` says why)
    """
    if index < 3:
        return _walled(index)
    if index < 6:
        return _steep(index - 3)
    return _lake(index - 6)
