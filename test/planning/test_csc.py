"""CSC path lengths against OMPL's Dubins distance and hand-computed cases."""

import math

import numpy as np
import pytest

from rover_kinoplan.planning.csc import LSL, LSR, RSL, RSR, csc_shortest, csc_words
from rover_kinoplan.planning.ompl_adapter import (CurveSpace, curve_space, dubins_length,
                                                  reeds_shepp_length, reeds_shepp_path)
from rover_kinoplan.errors import KinoplanError

RHO = 1.3


def test_straight_ahead_is_the_distance():
    length, kind = csc_shortest(0.0, 0.0, 0.0, 5.0, 0.0, 0.0, RHO, 1)
    assert length == pytest.approx(5.0, abs=1e-9)
    assert kind in (LSL, RSR)      # zero-angle arcs: both words degenerate to the segment


def test_half_turn_left_hand_computed():
    # (0,0,0) -> (0, 2ρ, π): a left half circle, length πρ, word LSL with empty segment
    length, kind = csc_shortest(0.0, 0.0, 0.0, 0.0, 2 * RHO, math.pi, RHO, 1)
    assert length == pytest.approx(math.pi * RHO, abs=1e-9)
    assert kind == LSL


def test_quarter_turn_right_then_straight():
    # right quarter circle to (ρ, −ρ, −π/2) then 2 m straight down: RSR, πρ/2 + 2
    length, kind = csc_shortest(0.0, 0.0, 0.0, RHO, -RHO - 2.0, -math.pi / 2, RHO, 1)
    assert length == pytest.approx(math.pi * RHO / 2 + 2.0, abs=1e-9)
    assert kind == RSR


def test_s_bend_lsr_hand_computed():
    # (0,0,0) -> (10, 2ρ, 0): left circle centre (0, ρ), right circle centre (10, ρ).  The
    # inner tangent crosses the centre line at its midpoint with heading a, sin a = 2ρ/10;
    # both arcs turn by a and the segment is sqrt(10² − 4ρ²) long.
    words = csc_words(0.0, 0.0, 0.0, 10.0, 2 * RHO, 0.0, RHO)
    a = math.asin(2 * RHO / 10.0)
    assert words[LSR] == pytest.approx(2 * RHO * a + math.sqrt(100.0 - 4 * RHO ** 2), abs=1e-9)
    assert min(words) == words[LSR]
    assert csc_shortest(0.0, 0.0, 0.0, 10.0, -2 * RHO, 0.0, RHO, 1)[1] == RSL


def test_never_shorter_than_dubins_and_equal_when_csc_optimal():
    space = curve_space(RHO, 'dubins')
    rng = np.random.default_rng(7)
    equal = 0
    for _ in range(500):
        q0, q1 = rng.uniform(-6, 6, 3), rng.uniform(-6, 6, 3)
        csc, _ = csc_shortest(*q0, *q1, RHO, 1)
        dub = space.length(q0, q1)
        assert csc >= dub - 1e-7
        equal += abs(csc - dub) < 1e-6
    assert equal >= 400          # far-apart poses: the Dubins optimum is CSC ~ 90 % of cases


def test_backward_is_the_heading_mirror_and_matches_dubins_backward():
    space = curve_space(RHO, 'dubins')
    rng = np.random.default_rng(3)
    for _ in range(100):
        q0, q1 = rng.uniform(-6, 6, 3), rng.uniform(-6, 6, 3)
        back, _ = csc_shortest(*q0, *q1, RHO, -1)
        mirrored = space.length((q0[0], q0[1], q0[2] + math.pi), (q1[0], q1[1], q1[2] + math.pi))
        assert back >= mirrored - 1e-7
    # 3 m straight backwards: length 3, forwards needs a turn-around (longer)
    assert csc_shortest(0.0, 0.0, 0.0, -3.0, 0.0, 0.0, RHO, -1)[0] == pytest.approx(3.0)
    assert csc_shortest(0.0, 0.0, 0.0, -3.0, 0.0, 0.0, RHO, 1)[0] > 3.0 + 2 * RHO


def test_ompl_adapter_lengths_and_samples():
    q0, q1 = (0.0, 0.0, 0.0), (4.0, 0.0, 0.0)
    assert reeds_shepp_length(q0, q1, RHO) == pytest.approx(4.0)
    assert dubins_length(q0, (-4.0, 0.0, 0.0), RHO) > 4.0 + 2 * RHO   # must turn around
    assert reeds_shepp_length(q0, (-4.0, 0.0, 0.0), RHO) == pytest.approx(4.0)  # reverses
    pts = reeds_shepp_path(q0, (3.0, 2.0, 1.0), RHO, 0.1)
    assert np.allclose(pts[0], q0) and np.allclose(pts[-1], (3.0, 2.0, 1.0), atol=1e-9)
    steps = np.hypot(*np.diff(pts[:, :2], axis=0).T)
    total = reeds_shepp_length(q0, (3.0, 2.0, 1.0), RHO)
    assert steps.max() <= 0.1 + 1e-9 and steps.sum() == pytest.approx(total, rel=0.02)
    with pytest.raises(KinoplanError):
        CurveSpace(0.0)
    with pytest.raises(KinoplanError):
        CurveSpace(1.0, 'bezier')
