"""Terrain building blocks of the suite generators: grids, spectral relief, routes.

Everything is a pure function of its arguments and a :class:`numpy.random.Generator`, so a
task made from a fixed seed is the same array bit for bit on every run.
"""

from __future__ import annotations

import math

import numpy as np

from rover_kinoplan.config.rover import RoverConfig
from rover_kinoplan.planning.freespace import footprint_radius

#: radius of the disc covering one axle of the default rover [m] (≈ 0.50 m)
FOOTPRINT_R = footprint_radius(RoverConfig())
#: half width of the corridor the feasible generators keep clear: footprint disc + 0.5 m [m]
CORRIDOR_HW = FOOTPRINT_R + 0.5


def grid(size: tuple[float, float], res: float) -> tuple[np.ndarray, np.ndarray]:
    """World coordinates of every sample of a map ``size`` = (sx, sy) [m] at ``res`` [m].

    :return: (X, Y), arrays (ny, nx) [m] (row = y, column = x, sample [0, 0] at the origin)
    """
    nx, ny = int(round(size[0] / res)) + 1, int(round(size[1] / res)) + 1
    return np.meshgrid(np.arange(nx) * res, np.arange(ny) * res)


def slope_deg(z: np.ndarray, res: float) -> np.ndarray:
    """Slope angle of every sample (central differences), array like ``z`` [deg]."""
    gy, gx = np.gradient(z, res)
    return np.degrees(np.arctan(np.hypot(gx, gy)))


def scale_to_slope(z: np.ndarray, res: float, max_deg: float) -> np.ndarray:
    """``z`` shifted to min 0 and scaled so that its steepest sample slope is ``max_deg``.

    :param z: heights (ny, nx) [m]
    :param res: grid spacing [m]
    :param max_deg: slope of the steepest sample after scaling [deg]
    :return: scaled heights (ny, nx) [m]
    """
    z = z - z.min()
    gy, gx = np.gradient(z, res)
    g = float(np.hypot(gx, gy).max())
    return z * (math.tan(math.radians(max_deg)) / g) if g > 0 else z


def spectral(rng: np.random.Generator, shape: tuple[int, int], res: float,
             beta: float, cutoff: float = 0.0) -> np.ndarray:
    """Fractal relief by spectral synthesis: white noise filtered to a power spectrum
    P(k) ∝ |k|^(−β) (numpy FFT), zero mean, unit RMS.

    :param rng: random generator
    :param shape: (ny, nx)
    :param res: grid spacing [m] (sets the wavenumbers, so β means the same at any grid)
    :param beta: spectral exponent (2 + 2H for a Hurst exponent H; 3–4 is natural terrain)
    :param cutoff: wavelengths shorter than this are removed [m] (0 = keep all)
    :return: heights (ny, nx) [-]
    """
    ny, nx = shape
    noise = np.fft.rfft2(rng.standard_normal((ny, nx)))
    ky = np.fft.fftfreq(ny, res)[:, None]
    kx = np.fft.rfftfreq(nx, res)[None, :]
    k = np.hypot(kx, ky)
    k[0, 0] = np.inf                     # no mean height
    amp = k ** (-0.5 * beta)
    if cutoff > 0.0:
        amp[k > 1.0 / cutoff] = 0.0
    z = np.fft.irfft2(noise * amp, s=(ny, nx))
    return (z - z.mean()) / (z.std() or 1.0)


def route_distance(X: np.ndarray, Y: np.ndarray, route: np.ndarray) -> np.ndarray:
    """Distance of every sample to a polyline.

    :param X: sample x (ny, nx) [m]
    :param Y: sample y (ny, nx) [m]
    :param route: polyline (k, 2) [m], k ≥ 2
    :return: distances (ny, nx) [m]
    """
    d = np.full(X.shape, np.inf)
    for (ax, ay), (bx, by) in zip(route[:-1], route[1:]):
        ux, uy = bx - ax, by - ay
        t = np.clip(((X - ax) * ux + (Y - ay) * uy) / max(ux * ux + uy * uy, 1e-12), 0.0, 1.0)
        d = np.minimum(d, np.hypot(X - ax - t * ux, Y - ay - t * uy))
    return d


def point_route_distance(p, route: np.ndarray) -> float:
    """Distance of one point (x, y) [m] to a polyline (k, 2) [m]."""
    X, Y = np.array([[float(p[0])]]), np.array([[float(p[1])]])
    return float(route_distance(X, Y, route)[0, 0])


def pareto(rng: np.random.Generator, n: int, lo: float, hi: float, alpha: float) -> np.ndarray:
    """``n`` sizes from a truncated power law p(s) ∝ s^(−α) on [lo, hi] (inverse CDF).

    :return: sizes (n,) in the unit of lo/hi
    """
    u = rng.uniform(size=n)
    a = 1.0 - alpha
    return (lo ** a + u * (hi ** a - lo ** a)) ** (1.0 / a)


def inside(x: float, y: float, radius: float, size: tuple[float, float],
           margin: float = 0.02) -> bool:
    """Whether a disc (x, y, radius) [m] lies on a map of ``size`` (sx, sy) [m] with a margin
    (obstacle footprints must not reach off the map)."""
    return (radius + margin <= x <= size[0] - radius - margin
            and radius + margin <= y <= size[1] - radius - margin)


def smoothstep(t: np.ndarray) -> np.ndarray:
    """3t² − 2t³ on t clipped to [0, 1]: a C¹ blend from 0 to 1."""
    t = np.clip(t, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def heading(a, b) -> float:
    """Direction from point a to point b [rad]."""
    return math.atan2(b[1] - a[1], b[0] - a[0])
