"""Ground families: low-friction bands, μ = 0 strips, side slopes, deformable sand.

Every task here has full-width features across a straight route along x (so there is no
detour: the rover has to cross them) and gives, in its generator docstring, the mechanical
reason why the crossing is possible.
"""

from __future__ import annotations

import math

import numpy as np

from rover_kinoplan.bench.suite.relief import (CORRIDOR_HW, grid, scale_to_slope, smoothstep,
                                               spectral)
from rover_kinoplan.bench.suite.task import Task
from rover_kinoplan.types import Pose2D

_SIZE = (14.0, 8.0)       # map side lengths (x, y) [m]
_RES = 0.1
_Y = 4.0                  # route line y [m]


def _straight(x0: float = 2.0, x1: float = 12.0, y: float = _Y):
    """Route along x at height y, start heading +x, goal heading +x."""
    route = np.array([[x0, y], [x1, y]])
    return route, Pose2D(x0, y, 0.0), Pose2D(x1, y, 0.0)


def _profile(x: np.ndarray, knots_x, slopes) -> np.ndarray:
    """Height along x of piecewise-constant slopes: slope ``slopes[k]`` [rad] between
    ``knots_x[k]`` and ``knots_x[k+1]`` [m], flat before the first knot and after the last.

    :return: heights like ``x`` [m] (0 at the first knot)
    """
    z = np.zeros_like(x)
    for (a, b), s in zip(zip(knots_x[:-1], knots_x[1:]), slopes):
        z += math.tan(s) * (np.clip(x, a, b) - a)
    return z


def low_friction(index: int) -> Task:
    """Full-width low-friction bands (μ_k ∈ [0.05, 0.15], μ_s = μ_k + 0.03) on ramps of up
    to 5° along the route (14 m × 8 m at 0.1 m).

    Feasible by construction: the ground depends on x only (no side slope); inside a band
    the slope along the route is at most min(5°, atan(0.6 μ_k)), so the traction the wheels
    can transmit (μ_k N) is at least 1/0.6 = 1.67 times what holding the rover on the
    slope takes (m g sin α ≈ m g tan α at these angles), when climbing or braking alike;
    between bands, default ground with slopes ≤ 5°.

    :param index: task number within the family (seeds the generator)
    :return: the task
    """
    rng = np.random.default_rng(14_400 + index)
    X, Y = grid(_SIZE, _RES)
    x = X[0]
    n_bands = 1 + index % 3
    # band k lies in the k-th of n equal slots of [3.5, 10.5] m, 1–2.5 m wide, 0.5 m apart
    slot = 7.0 / n_bands
    edges = []
    for k in range(n_bands):
        w = rng.uniform(1.0, min(2.5, slot - 0.5))
        a = 3.5 + k * slot + rng.uniform(0.0, slot - 0.5 - w)
        edges.append((a, a + w))
    labels = np.zeros(X.shape, np.uint8)
    classes = {}
    knots, slopes = [2.5], []
    for k, (a, b) in enumerate(edges, start=1):
        mu = round(float(rng.uniform(0.05, 0.15)), 3)
        classes[k] = {'name': f'ice{k}', 'mu_static': round(mu + 0.03, 3), 'mu_kinetic': mu}
        labels[:, (x >= a) & (x <= b)] = k
        s_max = min(math.radians(5.0), math.atan(0.6 * mu))
        # default ground before the band, then the band's own ramp
        knots += [a, b]
        slopes += [rng.uniform(-1.0, 1.0) * math.radians(5.0),
                   rng.choice([-1.0, 1.0]) * rng.uniform(0.5, 1.0) * s_max]
    knots.append(11.5)
    slopes.append(rng.uniform(-1.0, 1.0) * math.radians(5.0))
    z = _profile(X, knots, slopes)
    z -= z.min()
    route, start, goal = _straight()
    mus = ', '.join(f'{c["mu_kinetic"]:g}' for c in classes.values())
    return Task(f'low_friction-{index:02d}', 'low_friction', True,
                f'{n_bands} full-width band(s) with mu_k {mus}, slope along the route in each '
                '<= min(5 deg, atan(0.6 mu_k)); no side slope',
                z, _RES, labels, classes, (), start, goal, route, CORRIDOR_HW, 5.0 + 1e-6)


#: widths of the μ = 0 strips, one per task [m]
STRIP_WIDTHS = (0.5, 0.8, 1.1, 1.5)
#: level ground kept on either side of a μ = 0 strip [m]
STRIP_APRON = 1.5


def mu0_strips(index: int) -> Task:
    """One full-width μ = 0 strip (0.5–1.5 m wide, :data:`STRIP_WIDTHS`) across a straight
    route (14 m × 8 m at 0.1 m), crossable only by momentum.

    Feasible by construction: the ground is exactly level on the strip and
    :data:`STRIP_APRON` m either side of it, so on the strip no tangential force acts and
    the rover keeps its speed and heading; with the wheelbase (1.2 m) comparable to the
    strip, some wheels keep grip for most of the crossing.  A rover arriving straight at
    speed v > 0 leaves the strip straight at speed v.  Outside the aprons, gentle fractal
    relief (≤ 3°) on default ground.

    :param index: task number within the family, 0 ≤ index < 4
    :return: the task
    """
    rng = np.random.default_rng(14_500 + index)
    X, Y = grid(_SIZE, _RES)
    width = STRIP_WIDTHS[index]
    a = round(float(rng.uniform(6.0, 8.0 - width)), 1)
    b = a + width
    relief = scale_to_slope(spectral(rng, X.shape, _RES, 3.5), _RES, 3.0)
    # fade the relief out towards the aprons so the strip and aprons are exactly level
    dist = np.maximum(np.maximum(a - STRIP_APRON - X, X - b - STRIP_APRON), 0.0)
    z = relief * smoothstep(dist / 2.0)
    z[dist <= 0.0] = 0.0                 # exactly level, not merely rounding-small
    labels = np.where((X >= a - 1e-9) & (X <= b + 1e-9), 1, 0).astype(np.uint8)
    classes = {1: {'name': 'frictionless', 'mu_static': 0.0, 'mu_kinetic': 0.0,
                   'sticky': False}}
    route, start, goal = _straight()
    return Task(f'mu0_strips-{index:02d}', 'mu0_strips', True,
                f'mu = 0 strip {width:g} m wide at x = {a:g} m, level ground on it and '
                f'{STRIP_APRON:g} m either side: crossed straight by momentum',
                z, _RES, labels, classes, (), start, goal, route, CORRIDOR_HW, 5.0)


#: side-slope angles, one per task [deg] (roll bound 0.5 rad = 28.6°, searched with × 0.8)
SIDE_SLOPES_DEG = (14.0, 16.0, 18.0, 19.5)


def side_slopes(index: int) -> Task:
    """A hillside crossed along its contour (14 m × 10 m at 0.1 m): the rover drives at a
    roll of 14–19.5° (:data:`SIDE_SLOPES_DEG`), up to 68 % of the roll bound.

    Feasible by construction: the ground is the plane z = tan α · y plus fractal bumps of at
    most 1.5°; along the contour route the roll stays below α + 1.5° ≤ 21°, under the
    search's bound (0.8 × 0.5 rad = 22.9°), and tan 21° = 0.38 is far below the lateral
    friction μ_k 0.6, so the rover neither tips nor slides sideways.

    :param index: task number within the family, 0 ≤ index < 4
    :return: the task
    """
    rng = np.random.default_rng(14_600 + index)
    size = (14.0, 10.0)
    X, Y = grid(size, _RES)
    alpha = math.radians(SIDE_SLOPES_DEG[index])
    z = math.tan(alpha) * Y + scale_to_slope(spectral(rng, X.shape, _RES, 3.5), _RES, 1.5)
    y = round(float(rng.uniform(4.0, 6.0)), 2)
    route, start, goal = _straight(y=y)
    return Task(f'side_slopes-{index:02d}', 'side_slopes', True,
                f'contour route across a {SIDE_SLOPES_DEG[index]:g} deg hillside '
                '(+ <= 1.5 deg bumps): roll below the search bound, tan(slope) < mu_k',
                z, _RES, np.zeros(X.shape, np.uint8), {}, (), start, goal, route,
                CORRIDOR_HW, SIDE_SLOPES_DEG[index] + 1.5 + 0.5)


def sand(index: int) -> Task:
    """Deformable sand across the route (14 m × 8 m at 0.1 m): even tasks a full-width band,
    odd ones overlapping patches straddling the route.

    Feasible by construction: the soil modulus k_s is 3–6 × 10⁶ N/m³, at least as stiff as
    the built-in ``sand_crossing`` (3 × 10⁶ N/m³, planned and replayed without violation in
    test/test_golden.py), with the same damping (8 × 10⁴ N·s/m³) and friction (0.6 / 0.5);
    the ground is gentle (≤ 3°) everywhere, and nothing else is in the way.

    :param index: task number within the family (seeds the generator)
    :return: the task
    """
    rng = np.random.default_rng(14_700 + index)
    X, Y = grid(_SIZE, _RES)
    z = scale_to_slope(spectral(rng, X.shape, _RES, 3.6), _RES, 3.0)
    modulus = round(float(rng.uniform(3.0e6, 6.0e6)), -4)
    if index % 2 == 0:
        a = rng.uniform(4.0, 6.0)
        mask = (X >= a) & (X <= a + rng.uniform(2.0, 4.0))
        kind = 'full-width band'
    else:
        mask = np.zeros(X.shape, bool)
        for _ in range(3):
            cx, cy = rng.uniform(4.5, 9.5), rng.uniform(3.0, 5.0)
            rx, ry = rng.uniform(1.0, 2.0), rng.uniform(1.2, 2.5)
            mask |= ((X - cx) / rx) ** 2 + ((Y - cy) / ry) ** 2 <= 1.0
        kind = 'three patches'
    labels = mask.astype(np.uint8) * 2
    classes = {2: {'name': 'sand', 'mu_static': 0.6, 'mu_kinetic': 0.5,
                   'deformable': {'modulus': modulus, 'damping': 8.0e4}}}
    route, start, goal = _straight()
    return Task(f'sand-{index:02d}', 'sand', True,
                f'deformable sand ({kind}, k_s = {modulus:.3g} N/m^3 >= the built-in '
                'sand_crossing), ground <= 3 deg',
                z, _RES, labels, classes, (), start, goal, route, CORRIDOR_HW, 3.0 + 1e-6)
