"""Slip bound on the control-tick mean (physics.constraints), alone and inside a rollout."""

import math

import numpy as np

from rover_kinoplan.physics.layout import N_VIOLATIONS, V_SLIP_LAT, V_SLIP_LONG
from rover_kinoplan.physics.constraints import slip_tick_excess, tick_slip_check


def _sums(long_steps, lat_steps):
    """(3, n_w) tick sums from per-step slips (NaN = wheel not in contact that step)."""
    lo, la = np.asarray(long_steps, float), np.asarray(lat_steps, float)
    c = ~np.isnan(lo)
    return np.array([np.where(c, lo, 0).sum(0), np.where(c, la, 0).sum(0), c.sum(0)], float)


def test_oscillating_per_step_slip_passes_on_its_mean():
    # wheel 0 oscillates ±0.1 m/s per step (over a 0.08 m/s bound) around a zero mean
    acc = _sums([[0.1, 0.0], [-0.1, 0.0], [0.1, 0.0], [-0.1, 0.0]], [[0.0, 0.0]] * 4)
    out = np.zeros(2)
    assert slip_tick_excess(acc, 0.08, 0.08, out) == -1
    assert out[0] == 0.0 and np.all(acc == 0.0)          # sums are reset for the next tick


def test_lasting_slip_and_steps_without_contact():
    # wheel 1 slips sideways 0.09 m/s on the 2 steps it touches; its lost-contact steps
    # do not dilute the mean
    acc = _sums([[0.0, 0.01], [0.0, np.nan], [0.0, 0.01], [0.0, np.nan]],
                [[0.0, 0.09], [0.0, 0.0], [0.0, 0.09], [0.0, 0.0]])
    out = np.zeros(2)
    assert slip_tick_excess(acc, 0.08, 0.08, out) == V_SLIP_LAT
    assert math.isclose(out[1], 0.09) and math.isclose(out[0], 0.01)
    acc = _sums([[-0.085, 0.0]] * 3, [[0.1, 0.0]] * 3)
    assert slip_tick_excess(acc, 0.08, 0.08, out) == V_SLIP_LONG   # long reported first


def test_tick_check_records_first_violations_and_peaks():
    viol = np.zeros((N_VIOLATIONS, 3))
    viol[:, 0] = -1.0
    peak, mean = np.zeros(4), np.zeros(2)
    acc = _sums([[0.05, 0.0]] * 2, [[0.0, 0.02]] * 2)
    assert tick_slip_check(acc, 0.08, 0.08, 0.01, mean, viol, peak) == -1
    assert (viol[:, 0] < 0).all() and math.isclose(peak[0], 0.05)
    acc = _sums([[0.1, 0.0]] * 2, [[0.0, 0.09]] * 2)
    assert tick_slip_check(acc, 0.08, 0.08, 0.02, mean, viol, peak) == V_SLIP_LONG
    assert viol[V_SLIP_LONG].tolist() == [0.02, 0.1, 0.08]
    assert viol[V_SLIP_LAT].tolist() == [0.02, 0.09, 0.08]      # both recorded
    acc = _sums([[0.2, 0.0]] * 2, [[0.0, 0.0]] * 2)
    tick_slip_check(acc, 0.08, 0.08, 0.03, mean, viol, peak)
    assert viol[V_SLIP_LONG, 0] == 0.02 and math.isclose(peak[0], 0.2)   # first one kept
