"""The only module that imports OMPL: Reeds–Shepp and Dubins lengths and sampled paths.

The high-level planner uses the Reeds–Shepp length with the rover's minimum turning radius
ρ_min as its A* heuristic (paper §4.1, docs/DESIGN.md §5); the kinematic baseline drives a
sampled Reeds–Shepp path.  OMPL's ``ReedsSheppStateSpace`` / ``DubinsStateSpace`` do the
geometry; this adapter only hides the state allocation of the Python binding.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from ompl import base as ob

from rover_kinoplan.errors import KinoplanError

KINDS = ('reeds_shepp', 'dubins')


class CurveSpace:
    """Planar curvature-bounded path geometry of one kind and one turning radius.

    :param rho: minimum turning radius ρ_min [m], > 0
    :param kind: ``'reeds_shepp'`` (forward and backward) or ``'dubins'`` (forward only)
    :raises KinoplanError: on a non-positive radius or an unknown kind
    """

    def __init__(self, rho: float, kind: str = 'reeds_shepp'):
        if not (math.isfinite(rho) and rho > 0.0):
            raise KinoplanError(f'turning radius must be positive and finite, got {rho!r}')
        if kind not in KINDS:
            raise KinoplanError(f'unknown path kind {kind!r} (known: {", ".join(KINDS)})')
        self.rho = float(rho)
        self.kind = kind
        self._space = (ob.ReedsSheppStateSpace(self.rho) if kind == 'reeds_shepp'
                       else ob.DubinsStateSpace(self.rho))
        # Three reusable states: OMPL allocates per call otherwise, which dominates the cost.
        self._a = self._space.allocState()
        self._b = self._space.allocState()
        self._c = self._space.allocState()

    def _set(self, st, q) -> None:
        st.setX(float(q[0]))
        st.setY(float(q[1]))
        st.setYaw(float(q[2]))

    def length(self, q0, q1) -> float:
        """Length of the shortest path from q0 to q1 [m].

        :param q0: start (x [m], y [m], θ [rad])
        :param q1: end (x, y, θ)
        :return: path length [m] (ρ_min times OMPL's normalised length)
        """
        self._set(self._a, q0)
        self._set(self._b, q1)
        return float(self._space.distance(self._a, self._b))

    def sample(self, q0, q1, step: float) -> np.ndarray:
        """Sample the shortest path from q0 to q1 at (about) equal arc-length spacing.

        :param q0: start (x [m], y [m], θ [rad])
        :param q1: end (x, y, θ)
        :param step: spacing of the samples along the path [m], > 0
        :return: array (n, 3) of (x, y, θ), first row q0, last row q1, n ≥ 2
        """
        if not step > 0.0:
            raise KinoplanError(f'sampling step must be positive, got {step!r}')
        total = self.length(q0, q1)
        n = max(2, int(math.ceil(total / step)) + 1)
        self._set(self._a, q0)
        self._set(self._b, q1)
        out = np.empty((n, 3))
        for k in range(n):
            self._space.interpolate(self._a, self._b, k / (n - 1), self._c)
            out[k] = (self._c.getX(), self._c.getY(), self._c.getYaw())
        return out


@lru_cache(maxsize=16)
def curve_space(rho: float, kind: str = 'reeds_shepp') -> CurveSpace:
    """A shared :class:`CurveSpace` per (ρ_min, kind) (not thread-safe: one planner per thread).

    :param rho: minimum turning radius [m]
    :param kind: ``'reeds_shepp'`` or ``'dubins'``
    :return: the cached space
    """
    return CurveSpace(rho, kind)


def reeds_shepp_length(q0, q1, rho: float) -> float:
    """Shortest Reeds–Shepp path length between two poses [m] (see :meth:`CurveSpace.length`)."""
    return CurveSpace(rho, 'reeds_shepp').length(q0, q1)


def dubins_length(q0, q1, rho: float) -> float:
    """Shortest Dubins (forward-only) path length between two poses [m]."""
    return CurveSpace(rho, 'dubins').length(q0, q1)


def reeds_shepp_path(q0, q1, rho: float, step: float) -> np.ndarray:
    """Sampled shortest Reeds–Shepp path, array (n, 3) of (x [m], y [m], θ [rad])."""
    return CurveSpace(rho, 'reeds_shepp').sample(q0, q1, step)


def dubins_path(q0, q1, rho: float, step: float) -> np.ndarray:
    """Sampled shortest Dubins path, array (n, 3) of (x [m], y [m], θ [rad])."""
    return CurveSpace(rho, 'dubins').sample(q0, q1, step)
