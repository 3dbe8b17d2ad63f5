"""Slip bound on the control-tick mean (planning.slip)."""

import math

import numpy as np

from rover_kinoplan import physics
from rover_kinoplan.config import KinoplanConfig
from rover_kinoplan.physics.layout import P_SLIP_LAT_MAX, P_SLIP_LONG_MAX, V_SLIP_LAT, V_SLIP_LONG
from rover_kinoplan.planning.slip import slip_tick_excess, tick_mean_slip_model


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


def test_tick_mean_model_only_drops_the_per_step_slip_test():
    cfg = KinoplanConfig()
    m = physics.build_model(cfg.rover, cfg.physics)
    t = tick_mean_slip_model(m)
    assert t.P[P_SLIP_LONG_MAX] == math.inf and t.P[P_SLIP_LAT_MAX] == math.inf
    keep = np.ones(len(m.P), bool)
    keep[[P_SLIP_LONG_MAX, P_SLIP_LAT_MAX]] = False
    assert np.array_equal(t.P[keep], m.P[keep]) and m.P[P_SLIP_LONG_MAX] == cfg.physics.slip_long_max
