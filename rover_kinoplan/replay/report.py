"""``rover-kinoplan replay``: re-simulate a plan and report what happened (docs/DESIGN.md §6).

One front door for the three replay modes: open-loop torques (:mod:`.open_loop`, the strict
same-step determinism check), closed-loop driving (:mod:`.closed_loop`) and windowed
re-simulation at another step (:mod:`.windowed`).
"""

from __future__ import annotations

import numpy as np

from rover_kinoplan.errors import KinoplanError
from rover_kinoplan.replay.closed_loop import track
from rover_kinoplan.replay.metrics import peak_ratios
from rover_kinoplan.replay.open_loop import open_loop
from rover_kinoplan.replay.windowed import replay_windows
from rover_kinoplan.results import goal_reached
from rover_kinoplan.types import Pose2D, wrap_angle


def replay(scenario, traj: np.ndarray, *, dt_scale: float = 1.0,
           closed_loop: bool = False, window_s: float | None = None) -> dict:
    """Re-simulate a trajectory from the settled start: its torques open-loop, or driven.

    The physics step is ``physics.dt × dt_scale``; the control tick stays the same, so each
    row's torques are held for one control tick exactly as planned.

    :param scenario: the scenario the trajectory was planned in
    :param traj: trajectory rows (n, 15); the torques of rows 0..n−2 are applied
    :param dt_scale: physics step multiplier K, > 0, such that the tick is a whole number of
        steps
    :param closed_loop: instead of applying the planned torques, drive the trajectory with the
        planner's control law tracking its poses and velocities
        (:mod:`.closed_loop`, an extension of docs/DESIGN.md §6)
    :param window_s: replay at ``physics.dt`` and re-simulate every window of this many
        seconds at the scaled step from the state the ``dt`` replay has at its start
        (:mod:`.windowed`, an extension of docs/DESIGN.md §6); None: one
        replay of the whole trajectory
    :return: ``{'mode' ('open_loop', 'closed_loop' or 'windowed'), 'goal_reached',
        'final_pose_error': {'xy', 'theta'}, 'violations', 'final_pose', 'final_speed',
        'ticks', 'dt', 'slip_peaks', 'peak_over_limit'}`` (:func:`peak_ratios`), in
        windowed mode also ``'windows'`` (summary) and
        ``'reference_violations'`` (those of the ``dt`` replay); slip violations are judged
        on the control-tick mean (:mod:`rover_kinoplan.physics.constraints`), every other
        constraint per physics step
    :raises KinoplanError: on a bad ``dt_scale`` or ``window_s``, or both ``closed_loop`` and
        ``window_s``
    """
    cfg = scenario.config
    extra = {}
    if closed_loop and window_s is not None:
        raise KinoplanError('--closed-loop and --window cannot be combined')
    if window_s is not None:
        win = replay_windows(scenario, traj, dt_scale=dt_scale, window_s=window_s)
        state, found, slip_peaks = win['state'], win['violations'], win['slip_peaks']
        omega = win['omega']
        ticks = len(traj) - 1
        extra = {'windows': win['windows'],
                 'reference_violations': sorted((v.as_dict() for v in
                                                 win['reference_violations'].values()),
                                                key=lambda v: v['t'])}
    elif closed_loop:
        state, log, found, slip_peaks = track(scenario, traj, dt_scale=dt_scale)
        omega = log[:, 8]
        ticks = len(traj) - 1
    else:
        state, found, slip_peaks, ticks, omega = open_loop(scenario, traj, dt_scale=dt_scale)
    violations = [v.as_dict() for v in found.values()]
    x, y, _, yaw, _, _ = state.pose()
    final = Pose2D(x, y, yaw)
    goal = scenario.goal
    pc = cfg.planner
    mode = 'windowed' if window_s is not None else (
        'closed_loop' if closed_loop else 'open_loop')
    return {'mode': mode,
            'goal_reached': goal_reached(final, goal, pc.goal_tolerance_xy,
                                         pc.goal_tolerance_theta),
            'final_pose_error': {'xy': final.distance(goal),
                                 'theta': abs(wrap_angle(final.theta - goal.theta))},
            'violations': sorted(violations, key=lambda v: v['t']),
            'final_pose': final.as_dict(), 'final_speed': {'v': state.v, 'omega': state.omega},
            'ticks': ticks, 'dt': cfg.physics.dt * dt_scale, 'slip_peaks': slip_peaks,
            'peak_over_limit': peak_ratios(cfg, slip_peaks, omega), **extra}
