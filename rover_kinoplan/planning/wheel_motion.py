"""The simulated wheel spin of a plan: what the wheels did in the model, not a no-slip guess.

The planned trajectory (``TRAJECTORY_COLUMNS``) holds the body motion and the torques but not
the wheel spin. The physics is deterministic, so re-running the plan's torques from the same
settled start with the same model reproduces the planned run exactly, and its wheel angles
and rates are read off on the way (one control tick at a time).
"""

from __future__ import annotations

import numpy as np

from rover_kinoplan import physics
from rover_kinoplan.types import Pose2D, TRAJECTORY_COLUMNS

_U0 = TRAJECTORY_COLUMNS.index('u_fl')


def wheel_motion(model, packed, start: Pose2D, traj: np.ndarray) -> tuple:
    """Wheel angles and spin rates at every row of a planned trajectory.

    :param model: the planner's :class:`~rover_kinoplan.physics.RoverModel` (same step)
    :param packed: the planner's :class:`~rover_kinoplan.physics.PackedTerrain`
    :param start: the start pose the plan was made from (the planner settles it with
        :func:`~rover_kinoplan.physics.init`, and so does this)
    :param traj: planned trajectory (n, 15); the torques of rows 0..n−2 are applied, one
        control tick each
    :return: (angles (n, 2·n_a) [rad], relative to the start; rates (n, 2·n_a) [rad/s];
        body (x, y) (n, 2) [m] of the re-run, which equals the plan's when the model is the
        planner's)
    """
    n, nw = len(traj), model.n_wheels
    angles, rates, xy = np.zeros((n, nw)), np.zeros((n, nw)), np.zeros((n, 2))
    if not n:
        return angles, rates, xy
    state = physics.init(model, packed, start)
    a0 = state.wheel_angle
    torques = np.ascontiguousarray(traj[:, _U0:_U0 + nw])
    for k in range(n):
        angles[k], rates[k] = state.wheel_angle - a0, state.wheel_rate
        xy[k] = state.position[:2]
        if k + 1 < n:
            physics.rollout(model, packed, state, torques[k:k + 1], check=False,
                            record=False, stop=False)
    return angles, rates, xy
