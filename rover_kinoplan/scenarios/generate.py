"""Deterministic generator of the built-in scenarios (docs/DESIGN.md §6, brief T).

``python -m rover_kinoplan.scenarios.generate [--out DIR]`` writes, for every scenario,
``NAME.yaml`` + ``NAME_elevation.npy`` (float32 [m]) + ``NAME_regions.npy`` (uint8 labels)
into ``rover_kinoplan/scenarios/data/``.  Every map is 20 m x 20 m at 0.1 m (201 x 201
samples) with smooth seeded relief (hills and bumps, slopes <= 11 deg) plus the feature the
scenario is about.  Same code + same seeds = the same files (a test checks it).
"""

from __future__ import annotations

import argparse
import math
import pathlib

import numpy as np
import yaml

N = 201                     # samples per side
RES = 0.1                   # [m]
SIZE = (N - 1) * RES        # 20 m
GENTLE_SLOPE = math.radians(11.0)
DATA_DIR = pathlib.Path(__file__).resolve().parent / 'data'

SLIPPERY = {'name': 'slippery', 'mu_static': 0.0, 'mu_kinetic': 0.0, 'sticky': False}
SAND = {'name': 'sand', 'mu_static': 0.6, 'mu_kinetic': 0.5,
        'deformable': {'modulus': 3.0e6, 'damping': 8.0e4}}
DEFAULT = {'mu_static': 0.8, 'mu_kinetic': 0.6}


def grid_xy() -> tuple[np.ndarray, np.ndarray]:
    """World coordinates (X, Y) of every sample, arrays (N, N) [m] (row = y, column = x)."""
    v = np.arange(N) * RES
    return np.meshgrid(v, v)


def gaussians(rng: np.random.Generator, n: int, amp: tuple[float, float],
              sigma: tuple[float, float], box=(0.0, SIZE, 0.0, SIZE)) -> np.ndarray:
    """Sum of ``n`` random Gaussian hills (signed amplitudes) [m]."""
    X, Y = grid_xy()
    z = np.zeros_like(X)
    for _ in range(n):
        cx, cy = rng.uniform(box[0], box[1]), rng.uniform(box[2], box[3])
        a = rng.uniform(*amp) * rng.choice([-1.0, 1.0])
        s = rng.uniform(*sigma)
        z += a * np.exp(-((X - cx) ** 2 + (Y - cy) ** 2) / (2 * s * s))
    return z


def max_slope(z: np.ndarray) -> float:
    """Steepest sample gradient of a height array [rad]."""
    gy, gx = np.gradient(z, RES)
    return float(np.arctan(np.hypot(gx, gy).max()))


def gentle_relief(seed: int, hills: int = 7, bumps: int = 40) -> np.ndarray:
    """Smooth hills plus small bumps, scaled so no slope exceeds 11 deg [m]."""
    rng = np.random.default_rng(seed)
    z = gaussians(rng, hills, (0.3, 0.8), (2.5, 4.5)) + gaussians(rng, bumps, (0.03, 0.08),
                                                                   (0.35, 0.7))
    z -= z.min()
    s = math.tan(max_slope(z))
    return z * min(1.0, math.tan(GENTLE_SLOPE) / s)


def blob(cx: float, cy: float, radius: float, rng: np.random.Generator,
         aspect: float = 1.0, wobble: float = 0.15) -> np.ndarray:
    """Irregular closed region around (cx, cy): a star-shaped wobbly ellipse, bool (N, N)."""
    X, Y = grid_xy()
    dx, dy = (X - cx) / aspect, Y - cy
    phi = np.arctan2(dy, dx)
    r = np.full_like(phi, radius)
    for k in (2, 3, 5):
        r += radius * wobble / k * np.cos(k * phi + rng.uniform(0, 2 * math.pi))
    return np.hypot(dx, dy) <= r


def pose(x: float, y: float, theta: float) -> dict:
    return {'x': float(x), 'y': float(y), 'theta': round(float(theta), 6)}


#: planner overrides of the built-ins that take longer than the default 10 s budget here
#: (11–23 s, BENCHMARKS.md), so that ``rover-kinoplan plan NAME`` succeeds without flags
LONG_TASK = {'time_limit': 60.0}


def fig5_slippery():
    """Paper Fig. 5: an uneven mu = 0 region between start and goal, detour around it."""
    rng = np.random.default_rng(5)
    z = gentle_relief(105)
    labels = blob(10.0, 10.0, 3.2, rng, aspect=0.8).astype(np.uint8)
    # the slippery patch itself is uneven: a few extra bumps on it
    bumps = gaussians(rng, 8, (0.08, 0.15), (0.6, 0.9), box=(8.0, 12.0, 7.5, 12.5))
    z = _rescale(z + bumps)
    return dict(description='uneven frictionless (mu = 0) patch between start and goal, as in '
                            "the paper's Fig. 5; drive around it",
                elevation=z, labels=labels, classes={1: SLIPPERY},
                start=pose(3.0, 10.0, 0.0), goal=pose(17.0, 10.0, 0.0))


def fig6_large_slippery():
    """Paper Fig. 6: a larger mu = 0 area and tighter slip-velocity bounds."""
    rng = np.random.default_rng(6)
    z = gentle_relief(106)
    labels = (blob(10.0, 12.5, 5.2, rng, aspect=0.75) | blob(8.5, 16.0, 3.0, rng)).astype(np.uint8)
    bumps = gaussians(rng, 12, (0.08, 0.15), (0.6, 0.9), box=(7.0, 13.0, 8.0, 17.0))
    z = _rescale(z + bumps)
    return dict(description='larger frictionless area leaving a southern detour, with '
                            'tighter slip-velocity bounds (Fig. 6)',
                elevation=z, labels=labels, classes={1: SLIPPERY},
                physics={'slip_long_max': 0.08, 'slip_lat_max': 0.08},
                planner=LONG_TASK,
                start=pose(3.0, 12.0, 0.0), goal=pose(17.0, 12.0, 0.0))


def fig7_obstacles():
    """Paper Fig. 7: slippery areas plus static obstacles on a diagonal task."""
    rng = np.random.default_rng(7)
    z = gentle_relief(107)
    labels = (blob(7.0, 9.0, 1.9, rng) | blob(13.0, 11.5, 2.1, rng)
              | blob(10.5, 16.5, 1.5, rng)).astype(np.uint8)
    obstacles = [
        {'shape': 'cylinder', 'center': [10.0, 10.0], 'radius': 0.6, 'height': 1.0},
        {'shape': 'box', 'center': [5.5, 13.5], 'size': [1.6, 1.0], 'yaw': 0.4, 'height': 0.8},
        {'shape': 'polygon', 'points': [[14.5, 4.0], [16.5, 4.5], [16.0, 6.5], [15.0, 5.3],
                                        [14.0, 5.8]], 'height': 0.6},
        {'shape': 'cylinder', 'center': [15.0, 15.0], 'radius': 0.5, 'height': 1.2},
    ]
    return dict(description='three slippery patches and four static obstacles (cylinders, box, '
                            'polygon) on a diagonal task (Fig. 7)',
                elevation=z, labels=labels, classes={1: SLIPPERY}, obstacles=obstacles,
                start=pose(2.5, 2.5, math.pi / 4), goal=pose(17.5, 17.5, math.pi / 4))


def sand_crossing():
    """A deformable (visco-elastic) sand patch lying across the direct route."""
    rng = np.random.default_rng(8)
    z = gentle_relief(108)
    X, Y = grid_xy()
    # the sand fills a shallow basin, 15 cm deep at the middle
    z = _rescale(z - 0.15 * np.exp(-((X - 10.0) ** 2 / 8.0 + (Y - 10.0) ** 2 / 30.0)))
    labels = (blob(10.0, 10.0, 2.4, rng, aspect=1.0, wobble=0.1)
              | (np.abs(X - 10.0) < 2.0) & (np.abs(Y - 10.0) < 6.5)).astype(np.uint8) * 2
    return dict(description='deformable sand (k_s = 3e6 N/m^3, c_s = 8e4 N*s/m^3) across the '
                            'direct route; crossing it is feasible',
                elevation=z, labels=labels, classes={2: SAND}, planner=LONG_TASK,
                start=pose(3.0, 10.0, 0.0), goal=pose(17.0, 10.0, 0.0))


def side_slope():
    """A 35 deg hillside crossed sideways by the straight route; a gentle detour below it."""
    z = 0.35 * gentle_relief(109, hills=5, bumps=30)
    X, Y = grid_xy()
    height, yc = 1.5, 9.5
    w = height / (2.0 * math.tan(math.radians(35.0)))   # tanh flank: max slope H / (2 w)
    across = 0.5 * height * (1.0 + np.tanh((Y - yc) / w))
    # along x the hill starts and ends with cosine tapers (4 m long) outside x in [7, 13]
    t = np.clip(np.minimum((X - 3.0) / 4.0, (17.0 - X) / 4.0), 0.0, 1.0)
    along = 0.5 - 0.5 * np.cos(math.pi * t)
    z = z + across * along
    return dict(description='35 deg hillside across the straight route (roll > 0.5 rad); the '
                            'detour below the hill is gentle',
                elevation=z, labels=np.zeros((N, N), np.uint8), classes={},
                start=pose(2.5, 9.5, 0.0), goal=pose(17.5, 9.5, 0.0))


def narrow_passage():
    """Start deep in a 1.8 m wide dead-end corridor facing its closed end: back out first."""
    z = 0.5 * gentle_relief(110)
    width, wall, x0, x1, yc = 1.8, 0.4, 7.5, 16.0, 10.0
    off = 0.5 * (width + wall)
    obstacles = [
        {'shape': 'box', 'center': [0.5 * (x0 + x1), yc - off], 'size': [x1 - x0, wall],
         'yaw': 0.0, 'height': 1.0},
        {'shape': 'box', 'center': [0.5 * (x0 + x1), yc + off], 'size': [x1 - x0, wall],
         'yaw': 0.0, 'height': 1.0},
        {'shape': 'box', 'center': [x1 + 0.5 * wall, yc], 'size': [wall, width + 2 * wall],
         'yaw': 0.0, 'height': 1.0},
    ]
    return dict(description='start deep inside a 1.8 m wide dead-end corridor facing its closed '
                            'end; the goal lies behind: back out, then turn',
                elevation=z, labels=np.zeros((N, N), np.uint8), classes={},
                obstacles=obstacles, planner=LONG_TASK,
                start=pose(13.8, yc, 0.0), goal=pose(4.0, yc, math.pi))


def _rescale(z: np.ndarray) -> np.ndarray:
    """Shift to min 0 and flatten (only if needed) to the gentle slope bound."""
    z = z - z.min()
    s = math.tan(max_slope(z))
    return z * min(1.0, math.tan(GENTLE_SLOPE) / s)


SCENARIOS = {f.__name__: f for f in (fig5_slippery, fig6_large_slippery, fig7_obstacles,
                                     sand_crossing, side_slope, narrow_passage)}


def _doc(name: str, s: dict) -> dict:
    regions = {'labels': f'{name}_regions.npy', 'default': dict(DEFAULT),
               'classes': {int(k): v for k, v in s['classes'].items()}}
    doc = {'version': 1, 'name': name, 'description': s['description'],
           'terrain': {'elevation': f'{name}_elevation.npy', 'resolution': RES,
                       'origin': [0.0, 0.0], 'regions': regions}}
    if s.get('obstacles'):
        doc['obstacles'] = s['obstacles']
    if s.get('physics'):
        doc['physics'] = s['physics']
    if s.get('planner'):
        doc['planner'] = s['planner']
    doc['start'], doc['goal'] = s['start'], s['goal']
    return doc


def write(name: str, out: pathlib.Path = DATA_DIR) -> pathlib.Path:
    """Generate one scenario into ``out``.

    :param name: a key of :data:`SCENARIOS`
    :param out: target directory
    :return: path of the YAML file
    """
    s = SCENARIOS[name]()
    out.mkdir(parents=True, exist_ok=True)
    np.save(out / f'{name}_elevation.npy', s['elevation'].astype(np.float32))
    np.save(out / f'{name}_regions.npy', s['labels'].astype(np.uint8))
    text = yaml.safe_dump(_doc(name, s), sort_keys=False, default_flow_style=None, width=100)
    path = out / f'{name}.yaml'
    path.write_text('# Generated by `python -m rover_kinoplan.scenarios.generate`; edit the '
                    'generator, not this file.\n' + text)
    return path


def main(argv=None) -> int:
    """Command line: write every built-in scenario."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--out', type=pathlib.Path, default=DATA_DIR, help='output directory')
    ap.add_argument('names', nargs='*', default=list(SCENARIOS), help='scenarios to write')
    args = ap.parse_args(argv)
    for name in args.names:
        print(write(name, args.out))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
