"""The wheel-torque smoothness measure of result.json (results.torque_smoothness)."""

import math

import numpy as np
import pytest

from rover_kinoplan.results import torque_smoothness

DT = 0.01


def traj_of(u):
    """Trajectory rows (n + 1, 15) carrying torques u (n, 6); the closing row has zeros."""
    n = u.shape[0]
    traj = np.zeros((n + 1, 15))
    traj[:, 0] = np.arange(n + 1) * DT
    traj[:n, 9:15] = u
    return traj


def test_ramp_total_variation_rate_is_its_slope_and_has_no_fast_part():
    t = np.arange(1001) * DT                       # 10 s
    u = np.repeat((2.0 * t)[:, None], 6, axis=1)   # 2 N·m/s on every wheel
    sm = torque_smoothness(traj_of(u))
    assert sm['torque_tv_max'] == pytest.approx(2.0)
    assert sm['torque_tv'] == pytest.approx([2.0] * 6)
    # a ramp is its own moving mean away from the ends: almost nothing faster than 1 s
    assert sm['hf_share_max'] < 0.15


def test_antiphase_chatter_is_fast_and_anticorrelated():
    t = np.arange(2001) * DT                       # 20 s
    c = 5.0 * np.sin(2 * math.pi * 2.0 * t)        # ±5 N·m at 2 Hz
    u = np.stack([-c, c] * 3, axis=1) + 3.0
    sm = torque_smoothness(traj_of(u))
    # TV of A sin(2πft) per second: 4 A f
    assert sm['torque_tv_max'] == pytest.approx(4 * 5.0 * 2.0, rel=0.01)
    assert sm['hf_share_max'] == pytest.approx(1.0, abs=0.05)
    assert sm['lr_hf_corr'] == pytest.approx([-1.0] * 3, abs=1e-6)
    assert sm['lr_hf_corr_min'] == pytest.approx(-1.0, abs=1e-6)


def test_empty_and_single_row_trajectories_measure_zero():
    for n in (0, 1, 2):
        sm = torque_smoothness(np.zeros((n, 15)))
        assert sm['torque_tv_max'] == 0.0 and sm['torque_tv'] == [0.0] * 6


def test_antiphase_ringing_counts_two_swings_per_period():
    t = np.arange(2001) * DT                       # 20 s
    c = 5.0 * np.sin(2 * math.pi * 2.0 * t)        # ±5 N·m at 2 Hz, left against right
    sm = torque_smoothness(traj_of(np.stack([-c, c] * 3, axis=1)))
    # turning points: the start (left behind by the first rise) and the 80 extrema 0.25 s
    # apart (the last confirmed by the rise to 0 at 20 s): 79 swings over the 20 s the
    # torques span, about 2 f per second
    assert sm['lr_swing_rate'] == pytest.approx([79 / 20 * 60] * 3, rel=1e-9)
    assert sm['lr_swing_rate_max'] == pytest.approx(237.0)


def test_turns_in_phase_motion_and_small_wiggles_are_not_swings():
    t = np.arange(3001) * DT                       # 30 s
    # a skid-steered turn: the difference ramps to 10 N·m in 0.3 s, held 7 s, back again
    d = 10.0 * np.clip((t - 5.0) / 0.3, 0, 1) * np.clip((12.3 - t) / 0.3, 0, 1)
    slow = 5.0 * np.sin(2 * math.pi * 0.2 * t)     # a slalom: swings of 2.5 s per leg
    wiggle = 0.4 * np.sin(2 * math.pi * 3.0 * t)   # legs of 0.8 N·m < SWING_MIN_TORQUE
    common = 4.0 * np.sin(2 * math.pi * 2.0 * t)   # both sides together (speed loop)
    for diff in (d, slow, wiggle, np.zeros_like(t)):
        u = np.stack([common - diff, common + diff] * 3, axis=1)
        sm = torque_smoothness(traj_of(u))
        assert sm['lr_swing_rate'] == [0.0, 0.0, 0.0]


def test_swing_rate_counts_only_swings_within_the_window():
    from rover_kinoplan.results import swing_rate
    # a triangle wave with legs of 0.6 s: each swing (two legs) lasts 1.2 s
    t = np.arange(0, 12.0 + 1e-9, DT)
    tri = 3.0 * (2 * np.abs((t / 1.2) % 1.0 - 0.5) * 2 - 1)
    assert swing_rate(tri, DT, window=1.0) == 0.0
    # turning points every 0.6 s from the start (a maximum) to 11.4 s (the one at 12.0 s,
    # where the series ends, is not confirmed): 20 points, 18 swings over 12 s
    assert swing_rate(tri, DT, window=1.3) == pytest.approx(18 / 12 * 60)
    assert swing_rate(tri[:1], DT, window=1.0) == 0.0
