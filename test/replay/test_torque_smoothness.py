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
