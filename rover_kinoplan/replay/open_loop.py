"""Open-loop replay: a plan's torques re-simulated from the settled start, every constraint
checked and none stopping the run.

At the planning step this reproduces the plan exactly (the strict determinism check of a
plan); at another step it shows how sensitive the open-loop dynamics are.
"""

from __future__ import annotations

import numpy as np

from rover_kinoplan import physics
from rover_kinoplan.replay.start import settled_start


def open_loop(scenario, traj: np.ndarray, *, dt_scale: float = 1.0) -> tuple:
    """Apply the torques of ``traj`` row by row, one control tick each.

    :param scenario: the scenario the trajectory was planned in
    :param traj: trajectory rows (n, 15); the torques of rows 0..n−2 are applied
    :param dt_scale: physics step multiplier (the control tick is unchanged)
    :return: (final ``RoverState``, violations by name, slip peaks dict, ticks simulated,
        yaw rate per logged row (n,) [rad/s])
    """
    model, packed, state = settled_start(scenario, dt_scale)
    torques = np.ascontiguousarray(traj[:-1, 9:9 + model.n_wheels])
    ro = physics.rollout(model, packed, state, torques, check=True, stop=False)
    return state, ro.violations, ro.slip_peaks, ro.ticks, ro.log[:, 8]
