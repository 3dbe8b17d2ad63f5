"""Shortest CSC paths (Dubins words LSL, RSR, LSR, RSL) between planar poses.

The local planner (paper §4.2) measures the closeness of a reached sub-state to its sub-goal
by the length of the shortest path made of a circular arc of radius ρ_min, a straight segment
and a second arc (C S C), and chooses its nominal accelerations from the type of that path.
These functions are ``@njit`` so the compiled simulation loop of the local planner can call
them every control tick.  Backward driving is the mirror case: a path driven in reverse with
headings θ(s) is a forward path with headings θ(s) + π.

Closed forms: with d = D/ρ the normalised distance between the poses, φ the direction of the
chord, α = θ0 − φ and β = θ1 − φ, each word has a segment length p and arc angles t, q; the
path length is ρ (t + p + q).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

LSL, RSR, LSR, RSL = 0, 1, 2, 3
#: names of the path types, indexed by the integer type
CSC_NAMES = ('LSL', 'RSR', 'LSR', 'RSL')
#: turn direction of the first and of the last arc per type (+1 left, −1 right)
FIRST_TURN = np.array([1, -1, 1, -1], dtype=np.int64)
LAST_TURN = np.array([1, -1, -1, 1], dtype=np.int64)

_TWO_PI = 2.0 * math.pi


@njit(cache=True)
def _mod2pi(a):
    r = a - _TWO_PI * math.floor(a / _TWO_PI)
    return 0.0 if r >= _TWO_PI else r


@njit(cache=True)
def _normalised(x0, y0, th0, x1, y1, th1, rho):
    """(d, α, β) of the closed forms: chord length / ρ, start and end heading vs the chord."""
    dx = x1 - x0
    dy = y1 - y0
    d = math.hypot(dx, dy) / rho
    phi = math.atan2(dy, dx) if d > 0.0 else 0.0
    return d, _mod2pi(th0 - phi), _mod2pi(th1 - phi)


@njit(cache=True)
def _word(kind, d, a, b):
    """Arc angle t, segment length p (in units of ρ) and arc angle q of one CSC word.

    :return: (t, p, q); (inf, inf, inf) where the word does not exist (no tangent line)
    """
    sa, ca, sb, cb = math.sin(a), math.cos(a), math.sin(b), math.cos(b)
    cab = math.cos(a - b)
    if kind == LSL:
        p2 = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sa - sb)
        if p2 < 0.0:
            return np.inf, np.inf, np.inf
        tmp = math.atan2(cb - ca, d + sa - sb)
        return _mod2pi(tmp - a), math.sqrt(p2), _mod2pi(b - tmp)
    if kind == RSR:
        p2 = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sb - sa)
        if p2 < 0.0:
            return np.inf, np.inf, np.inf
        tmp = math.atan2(ca - cb, d - sa + sb)
        return _mod2pi(a - tmp), math.sqrt(p2), _mod2pi(tmp - b)
    if kind == LSR:
        p2 = -2.0 + d * d + 2.0 * cab + 2.0 * d * (sa + sb)
        if p2 < 0.0:
            return np.inf, np.inf, np.inf
        p = math.sqrt(p2)
        tmp = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
        return _mod2pi(tmp - a), p, _mod2pi(tmp - b)
    p2 = -2.0 + d * d + 2.0 * cab - 2.0 * d * (sa + sb)
    if p2 < 0.0:
        return np.inf, np.inf, np.inf
    p = math.sqrt(p2)
    tmp = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
    return _mod2pi(a - tmp), p, _mod2pi(b - tmp)


@njit(cache=True)
def csc_words(x0, y0, th0, x1, y1, th1, rho):
    """Lengths of the four CSC words from (x0, y0, θ0) to (x1, y1, θ1), forward.

    :param x0: start x [m]
    :param y0: start y [m]
    :param th0: start heading [rad]
    :param x1: end x [m]
    :param y1: end y [m]
    :param th1: end heading [rad]
    :param rho: arc radius ρ_min [m]
    :return: array (4,) of lengths [m] in type order LSL, RSR, LSR, RSL; inf where a word
        does not exist (its tangent line is undefined)
    """
    d, a, b = _normalised(x0, y0, th0, x1, y1, th1, rho)
    out = np.empty(4)
    for k in range(4):
        t, p, q = _word(k, d, a, b)
        out[k] = rho * (t + p + q)
    return out


@njit(cache=True)
def csc_first_arc(x0, y0, th0, x1, y1, th1, rho, kind):
    """Length of the first arc of one CSC word [m] (forward driving).

    :param kind: the word (LSL, RSR, LSR, RSL)
    :return: ρ·t, the arc length turned before the straight segment; inf if the word does
        not exist
    """
    d, a, b = _normalised(x0, y0, th0, x1, y1, th1, rho)
    return rho * _word(kind, d, a, b)[0]


@njit(cache=True)
def csc_shortest(x0, y0, th0, x1, y1, th1, rho, direction):
    """Shortest CSC path between two poses, driven forward or backward.

    :param x0: start x [m]
    :param y0: start y [m]
    :param th0: start heading [rad]
    :param x1: end x [m]
    :param y1: end y [m]
    :param th1: end heading [rad]
    :param rho: arc radius ρ_min [m]
    :param direction: +1 drive forward, −1 drive backward (the heading-mirrored problem)
    :return: (length [m], type in {LSL, RSR, LSR, RSL}); for backward driving the type names
        the turn of the mirrored forward path (L = heading increases)
    """
    if direction < 0:
        w = csc_words(x0, y0, th0 + math.pi, x1, y1, th1 + math.pi, rho)
    else:
        w = csc_words(x0, y0, th0, x1, y1, th1, rho)
    best = 0
    for k in range(1, 4):
        if w[k] < w[best]:
            best = k
    return w[best], best


@njit(cache=True)
def csc_length(x0, y0, th0, x1, y1, th1, rho, direction):
    """Length of the shortest CSC path [m] (see :func:`csc_shortest`)."""
    return csc_shortest(x0, y0, th0, x1, y1, th1, rho, direction)[0]


def csc_type_name(t: int) -> str:
    """Name ('LSL', ...) of an integer CSC type."""
    return CSC_NAMES[int(t)]
