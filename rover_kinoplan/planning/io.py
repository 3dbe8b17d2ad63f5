"""Result files of DESIGN §6: ``result.json`` and ``trajectory.csv``, and open-loop replay.

Shared by the ``plan`` / ``replay`` commands, the benchmark and the tests, so every front end
writes and reads exactly the same formats.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import pathlib

import numpy as np

from rover_kinoplan import physics
from rover_kinoplan.errors import KinoplanError
from rover_kinoplan.types import TRAJECTORY_COLUMNS, PlanResult, Pose2D, wrap_angle

#: keys of ``result.json``, in file order (DESIGN §6)
RESULT_KEYS = ('status', 'error_code', 'error_msg', 'planning_time_s', 'trajectory_duration_s',
               'path_length_m', 'goal_reached', 'final_pose', 'stats')


def goal_reached(pose: Pose2D | None, goal: Pose2D, tol_xy: float, tol_theta: float) -> bool:
    """Whether a final pose lies in V(q_goal).

    :param pose: final pose, or None for an empty trajectory
    :param goal: goal pose
    :param tol_xy: goal radius [m]
    :param tol_theta: goal yaw half-width [rad]
    :return: True inside the neighbourhood
    """
    return pose is not None and pose.distance(goal) <= tol_xy and pose.yaw_error(goal) <= tol_theta


def result_dict(result: PlanResult, tol_xy: float, tol_theta: float) -> dict:
    """The ``result.json`` object of a plan result (exactly :data:`RESULT_KEYS`)."""
    fp = result.final_pose
    reached = result.success and result.goal is not None and goal_reached(
        fp, result.goal, tol_xy, tol_theta)
    return {
        'status': result.status.value,
        'error_code': int(result.error_code),
        'error_msg': result.message,
        'planning_time_s': float(result.stats.planning_time_s),
        'trajectory_duration_s': float(result.duration_s),
        'path_length_m': float(result.path_length_m),
        'goal_reached': bool(reached),
        'final_pose': fp.as_dict() if fp is not None else None,
        'stats': result.stats.as_dict(),
    }


def write_result_json(path, result: PlanResult, tol_xy: float, tol_theta: float) -> dict:
    """Write ``result.json``; return the written object."""
    obj = result_dict(result, tol_xy, tol_theta)
    pathlib.Path(path).write_text(json.dumps(obj, indent=2) + '\n')
    return obj


def write_trajectory_csv(path, traj: np.ndarray) -> None:
    """Write ``trajectory.csv``: the DESIGN header, then one row per control tick (SI units).

    :param path: output file
    :param traj: array (n, 15) in :data:`~rover_kinoplan.types.TRAJECTORY_COLUMNS` order
    """
    with open(path, 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(TRAJECTORY_COLUMNS)
        for row in np.asarray(traj, dtype=float):
            w.writerow([repr(float(v)) for v in row])


def read_trajectory_csv(path) -> np.ndarray:
    """Read a ``trajectory.csv`` written by :func:`write_trajectory_csv`.

    :param path: the file
    :return: array (n, 15)
    :raises KinoplanError: on a missing file, a wrong header or non-numeric rows
    """
    p = pathlib.Path(path)
    if not p.is_file():
        raise KinoplanError(f'trajectory file {str(p)!r} does not exist')
    with open(p, newline='') as f:
        rows = list(csv.reader(f))
    if not rows or tuple(c.strip() for c in rows[0]) != TRAJECTORY_COLUMNS:
        raise KinoplanError(f'{p.name}: header must be {",".join(TRAJECTORY_COLUMNS)}')
    try:
        data = np.array([[float(v) for v in r] for r in rows[1:] if r], dtype=float)
    except ValueError as exc:
        raise KinoplanError(f'{p.name}: non-numeric value ({exc})') from None
    if data.ndim != 2 or data.shape[0] < 1 or data.shape[1] != len(TRAJECTORY_COLUMNS):
        raise KinoplanError(f'{p.name}: expected rows of {len(TRAJECTORY_COLUMNS)} values')
    if not np.all(np.isfinite(data)):
        raise KinoplanError(f'{p.name}: contains NaN or infinite values')
    return data


def replay_model(scenario, dt_scale: float = 1.0):
    """The scenario's rover model with the physics step ``physics.dt × dt_scale``.

    :param scenario: the scenario the trajectory was planned in
    :param dt_scale: physics step multiplier K, > 0, such that the tick is a whole number of
        steps
    :return: the ``RoverModel``
    :raises KinoplanError: on a bad ``dt_scale``
    """
    if not (math.isfinite(dt_scale) and dt_scale > 0.0):
        raise KinoplanError(f'--dt-scale must be positive, got {dt_scale!r}')
    cfg = scenario.config
    ph = dataclasses.replace(cfg.physics, dt=cfg.physics.dt * dt_scale)
    try:
        ph.validate()
    except KinoplanError as exc:
        raise KinoplanError(f'--dt-scale {dt_scale:g}: {exc.message}') from None
    return physics.build_model(cfg.rover, ph)


def settled_start(scenario, dt_scale: float = 1.0) -> tuple:
    """Model, packed terrain and settled start state for a replay at ``physics.dt × dt_scale``.

    :param scenario: the scenario the trajectory was planned in
    :param dt_scale: physics step multiplier K (see :func:`replay_model`)
    :return: (``RoverModel``, ``TerrainArrays``, ``RoverState``)
    :raises KinoplanError: on a bad ``dt_scale``
    """
    model = replay_model(scenario, dt_scale)
    tarr = physics.pack_terrain(scenario.terrain, model.rover.wheel_radius)
    return model, tarr, physics.init(model, tarr, scenario.start)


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
        (:mod:`rover_kinoplan.planning.tracking`, an extension of DESIGN §6)
    :param window_s: replay at ``physics.dt`` and re-simulate every window of this many
        seconds at the scaled step from the state the ``dt`` replay has at its start
        (:mod:`rover_kinoplan.planning.windowed`, an extension of DESIGN §6); None: one
        replay of the whole trajectory
    :return: ``{'mode' ('open_loop', 'closed_loop' or 'windowed'), 'goal_reached',
        'final_pose_error': {'xy', 'theta'}, 'violations', 'final_pose', 'final_speed',
        'ticks', 'dt', 'slip_peaks', 'peak_over_limit'}`` (:func:`peak_ratios`), in
        windowed mode also ``'windows'`` (summary) and
        ``'reference_violations'`` (those of the ``dt`` replay); slip violations are judged
        on the control-tick mean (:mod:`rover_kinoplan.physics.tick_slip`), every other
        constraint per physics step
    :raises KinoplanError: on a bad ``dt_scale`` or ``window_s``, or both ``closed_loop`` and
        ``window_s``
    """
    cfg = scenario.config
    extra = {}
    if closed_loop and window_s is not None:
        raise KinoplanError('--closed-loop and --window cannot be combined')
    if window_s is not None:
        from rover_kinoplan.planning.windowed import replay_windows
        win = replay_windows(scenario, traj, dt_scale=dt_scale, window_s=window_s)
        state, found, slip_peaks = win['state'], win['violations'], win['slip_peaks']
        omega = win['omega']
        ticks = len(traj) - 1
        extra = {'windows': win['windows'],
                 'reference_violations': sorted((v.as_dict() for v in
                                                 win['reference_violations'].values()),
                                                key=lambda v: v['t'])}
    elif closed_loop:
        from rover_kinoplan.planning.tracking import track
        state, log, found, slip_peaks = track(scenario, traj, dt_scale=dt_scale)
        omega = log[:, 8]
        ticks = len(traj) - 1
    else:
        model, tarr, state = settled_start(scenario, dt_scale)
        torques = np.ascontiguousarray(traj[:-1, 9:9 + model.n_wheels])
        ro = physics.rollout(model, tarr, state, torques, check=True, stop=False)
        found, slip_peaks, ticks = ro.violations, ro.slip_peaks, ro.ticks
        omega = ro.log[:, 8]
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
