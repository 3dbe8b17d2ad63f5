"""Result files of docs/DESIGN.md §6: ``result.json`` and ``trajectory.csv``.

Shared by the ``plan`` / ``replay`` / ``verify`` front ends, the benchmarks and the tests, so
every program writes and reads exactly the same formats.
"""

from __future__ import annotations

import csv
import json
import pathlib

import numpy as np

from rover_kinoplan.errors import KinoplanError
from rover_kinoplan.types import TRAJECTORY_COLUMNS, PlanResult, Pose2D

#: keys of ``result.json``, in file order (docs/DESIGN.md §6)
RESULT_KEYS = ('status', 'error_code', 'error_msg', 'planning_time_s', 'trajectory_duration_s',
               'path_length_m', 'goal_reached', 'final_pose', 'stats', 'tracking_law')
#: keys that follow :data:`RESULT_KEYS` when the writer knows them (readers accept their absence)
OPTIONAL_RESULT_KEYS = ('compile_time_s',)


def goal_reached(pose: Pose2D | None, goal: Pose2D, tol_xy: float, tol_theta: float) -> bool:
    """Whether a final pose lies in V(q_goal).

    :param pose: final pose, or None for an empty trajectory
    :param goal: goal pose
    :param tol_xy: goal radius [m]
    :param tol_theta: goal yaw half-width [rad]
    :return: True inside the neighbourhood
    """
    return pose is not None and pose.distance(goal) <= tol_xy and pose.yaw_error(goal) <= tol_theta


def result_dict(result: PlanResult, tol_xy: float, tol_theta: float,
                tracking_law: dict | None = None) -> dict:
    """The ``result.json`` object of a plan result.

    :param tracking_law: the law the plan ships with
        (:func:`rover_kinoplan.config.tracking.tracking_law`); with it the object has exactly
        :data:`RESULT_KEYS`, without it every key but the last
    """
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
        **({'tracking_law': tracking_law} if tracking_law is not None else {}),
    }


def write_result_json(path, result: PlanResult, tol_xy: float, tol_theta: float,
                      tracking_law: dict | None = None, *,
                      compile_time_s: float | None = None) -> dict:
    """Write ``result.json`` (see :func:`result_dict`); return the written object.

    :param compile_time_s: wall time of compiling or loading the kernels before the planning
        clock started [s]; written as the last key ``compile_time_s`` when given
    """
    obj = result_dict(result, tol_xy, tol_theta, tracking_law)
    if compile_time_s is not None:
        obj['compile_time_s'] = float(compile_time_s)
    pathlib.Path(path).write_text(json.dumps(obj, indent=2) + '\n')
    return obj


def write_trajectory_csv(path, traj: np.ndarray) -> None:
    """Write ``trajectory.csv`` (docs/DESIGN.md §6.3): the header, then one row per control tick.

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
