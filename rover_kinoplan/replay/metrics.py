"""Measures of a replayed run: how close it came to the slip and yaw-rate bounds."""

from __future__ import annotations

import numpy as np


def peak_ratios(config, slip_peaks: dict, omega: np.ndarray) -> dict:
    """How close a run came to the slip and yaw-rate bounds: largest value / bound.

    A violation records the first value past a bound; this is the largest one.

    :param config: the :class:`~rover_kinoplan.config.KinoplanConfig` the run used
    :param slip_peaks: ``Rollout.slip_peaks`` (tick-mean slips are what the bounds judge)
    :param omega: yaw rates of the run [rad/s], one per control tick (a sample: the bound is
        checked per physics step)
    :return: ``{'slip_long', 'slip_lat', 'yaw_rate'}`` ratios (> 1: the bound was exceeded)
    """
    rv, ph = config.rover, config.physics
    # the yaw-rate bound as the constraint check applies it (kinematic bound plus tolerance)
    yaw_limit = rv.yaw_rate_max * (1.0 + ph.speed_tolerance / rv.v_max)
    yaw = float(np.max(np.abs(omega))) if len(omega) else 0.0
    return {'slip_long': slip_peaks.get('tick_mean_long', 0.0) / ph.slip_long_max,
            'slip_lat': slip_peaks.get('tick_mean_lat', 0.0) / ph.slip_lat_max,
            'yaw_rate': yaw / yaw_limit}
