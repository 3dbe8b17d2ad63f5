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
from rover_kinoplan.types import TRAJECTORY_COLUMNS, WHEEL_NAMES, PlanResult, Pose2D

#: the smoothness measure splits torque variation at this frequency [Hz]: slower variation
#: follows the terrain and the manoeuvre, faster variation is chatter a drive cannot follow
SMOOTHNESS_SPLIT_HZ = 1.0

#: a back-and-forth swing of an axle's left/right torque difference counts as chatter when
#: both of its legs move the difference by at least this much [N·m] (a hysteresis: smaller
#: wiggles are not counted)
SWING_MIN_TORQUE = 1.0

#: keys of ``result.json``, in file order (docs/DESIGN.md §6)
RESULT_KEYS = ('status', 'error_code', 'error_msg', 'planning_time_s', 'trajectory_duration_s',
               'path_length_m', 'goal_reached', 'final_pose', 'stats', 'tracking_law',
               'torque_smoothness')
#: keys that follow :data:`RESULT_KEYS` when the writer knows them (readers accept their absence)
OPTIONAL_RESULT_KEYS = ('robustness', 'compile_time_s')


def goal_reached(pose: Pose2D | None, goal: Pose2D, tol_xy: float, tol_theta: float) -> bool:
    """Whether a final pose lies in V(q_goal).

    :param pose: final pose, or None for an empty trajectory
    :param goal: goal pose
    :param tol_xy: goal radius [m]
    :param tol_theta: goal yaw half-width [rad]
    :return: True inside the neighbourhood
    """
    return pose is not None and pose.distance(goal) <= tol_xy and pose.yaw_error(goal) <= tol_theta


def _moving_mean(x: np.ndarray, n: int) -> np.ndarray:
    """Centred moving mean of n samples along axis 0, shortened windows at the ends.

    :param x: array (k, m)
    :param n: window length [samples], ≥ 1
    :return: array (k, m)
    """
    c = np.concatenate([np.zeros((1, x.shape[1])), np.cumsum(x, axis=0)])
    k = x.shape[0]
    lo = np.clip(np.arange(k) - n // 2, 0, k)
    hi = np.clip(np.arange(k) - n // 2 + n, 0, k)
    return (c[hi] - c[lo]) / (hi - lo)[:, None]


def _turning_points(d: np.ndarray, hyst: float) -> list[int]:
    """Indices of the alternating maxima and minima of ``d`` that stand out by ``hyst``.

    An extremum is confirmed once the series has moved back from it by at least ``hyst``;
    consecutive points alternate between maxima and minima.

    :param d: series, array (n,)
    :param hyst: hysteresis, > 0 (same unit as d)
    :return: indices into d, increasing
    """
    points = []
    hi = lo = 0
    trend = 0          # +1 rising (tracking a maximum), −1 falling, 0 not yet known
    for i in range(1, len(d)):
        if d[i] > d[hi]:
            hi = i
        if d[i] < d[lo]:
            lo = i
        if trend >= 0 and d[i] <= d[hi] - hyst:
            points.append(hi)
            trend, lo = -1, i
        elif trend <= 0 and d[i] >= d[lo] + hyst:
            points.append(lo)
            trend, hi = 1, i
    return points


def swing_rate(d: np.ndarray, dt: float, window: float, hyst: float = SWING_MIN_TORQUE) -> float:
    """Back-and-forth swings of a series per minute: an oscillation count.

    A swing is a pair of opposite legs (turning points k, k+1, k+2) each of at least
    ``hyst`` that together last at most ``window``.  A skid-steered turn in and out again
    is two legs seconds apart and does not count; a yaw loop ringing at a few hertz counts
    about 2·f swings per second.

    :param d: series (an axle's left/right torque half-difference [N·m]), array (n,)
    :param dt: sample interval [s]
    :param window: longest swing counted [s]
    :param hyst: smallest leg counted (same unit as d)
    :return: swings per minute of the series' duration [1/min]; 0 for fewer than 2 samples
    """
    span = dt * (len(d) - 1)
    if span <= 0.0:
        return 0.0
    p = _turning_points(np.asarray(d, dtype=float), hyst)
    n = sum(1 for k in range(len(p) - 2) if (p[k + 2] - p[k]) * dt <= window + 1e-12)
    return 60.0 * n / span


def torque_smoothness(traj: np.ndarray) -> dict:
    """How smooth the planned wheel torques are: what a real drive would have to follow.

    The torque series is ``traj[:-1, 9:15]`` (row k holds the torque applied during tick k;
    the last row closes the trajectory with zeros and is left out).  Per wheel j:

    * total variation rate TV_j = Σ_k |u_j[k+1] − u_j[k]| / (t[n−1] − t[0])  [N·m/s];
    * the high-frequency share: TV of u_j − ū_j over TV_j, where ū_j is the centred moving
      mean over 1 / :data:`SMOOTHNESS_SPLIT_HZ` s (a boxcar whose first zero lies at that
      frequency): the part of the variation faster than 1 s [-] (it may exceed 1 a little:
      subtracting the slow part can add variation);
    * per axle, the correlation of the high-passed left and right torques
      Σ h_l h_r / √(Σ h_l² Σ h_r²) [-]: −1 when the two sides chatter in antiphase (a yaw
      oscillation the body does not follow), +1 in phase, 0 uncorrelated.  A skid-steered turn
      is itself a left/right difference, so a quick turn in or out also pulls this towards −1;
    * per axle, the antiphase *oscillation* count (:func:`swing_rate`): back-and-forth swings
      of the left/right half-difference (u_r − u_l)/2 of at least :data:`SWING_MIN_TORQUE`
      that last at most 1 / :data:`SMOOTHNESS_SPLIT_HZ` s, per minute [1/min].

    :param traj: trajectory, array (n, 15) in :data:`TRAJECTORY_COLUMNS` order, uniform ticks
    :return: ``{'torque_tv_max' [N·m/s], 'torque_tv' [N·m/s] (n_w,), 'hf_share_max' [-],
        'hf_share' [-] (n_w,), 'lr_hf_corr_min' [-], 'lr_hf_corr' [-] (n_axles,),
        'lr_swing_rate_max' [1/min], 'lr_swing_rate' [1/min] (n_axles,)}``; lists
        per wheel in :data:`WHEEL_NAMES` order, per axle front to rear; zeros for a
        trajectory of fewer than three rows
    """
    traj = np.asarray(traj, dtype=float)
    nw = len(WHEEL_NAMES)
    u = traj[:-1, 9:9 + nw] if len(traj) >= 3 else np.zeros((0, nw))
    span = float(traj[len(u) - 1, 0] - traj[0, 0]) if len(u) >= 2 else 0.0
    if span <= 0.0:
        return {'torque_tv_max': 0.0, 'torque_tv': [0.0] * nw, 'hf_share_max': 0.0,
                'hf_share': [0.0] * nw, 'lr_hf_corr_min': 0.0, 'lr_hf_corr': [0.0] * (nw // 2),
                'lr_swing_rate_max': 0.0, 'lr_swing_rate': [0.0] * (nw // 2)}
    dt = span / (len(u) - 1)
    tv = np.abs(np.diff(u, axis=0)).sum(axis=0) / span
    hp = u - _moving_mean(u, max(1, int(round(1.0 / (SMOOTHNESS_SPLIT_HZ * dt)))))
    tv_hp = np.abs(np.diff(hp, axis=0)).sum(axis=0) / span
    share = np.where(tv > 0.0, tv_hp / np.maximum(tv, 1e-300), 0.0)
    corr, swings = [], []
    for a in range(nw // 2):
        left, right = hp[:, 2 * a], hp[:, 2 * a + 1]
        den = float(np.sqrt(np.dot(left, left) * np.dot(right, right)))
        corr.append(float(np.dot(left, right)) / den if den > 0.0 else 0.0)
        swings.append(swing_rate(0.5 * (u[:, 2 * a + 1] - u[:, 2 * a]), dt,
                                 1.0 / SMOOTHNESS_SPLIT_HZ))
    return {'torque_tv_max': float(tv.max()),
            'torque_tv': [float(v) for v in tv],
            'hf_share_max': float(share.max()),
            'hf_share': [float(v) for v in share],
            'lr_hf_corr_min': float(min(corr)),
            'lr_hf_corr': corr,
            'lr_swing_rate_max': float(max(swings)),
            'lr_swing_rate': swings}


def result_dict(result: PlanResult, tol_xy: float, tol_theta: float,
                tracking_law: dict | None = None) -> dict:
    """The ``result.json`` object of a plan result.

    :param tracking_law: the law the plan ships with
        (:func:`rover_kinoplan.config.tracking.tracking_law`); with it the object has exactly
        :data:`RESULT_KEYS`, without it every key but ``tracking_law``; ``robustness`` (the
        planner's own perturbed-world check, :func:`rover_kinoplan.planning.robustness.check`)
        follows when the check ran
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
        'torque_smoothness': torque_smoothness(result.trajectory),
        **({'robustness': result.robustness} if result.robustness is not None else {}),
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


def plan_margins(config, trajectory: np.ndarray) -> dict:
    """How close the planned trajectory itself comes to its bounds: largest value / bound.

    These are the plan's own margins (what the planner accepted), not a closed-loop result:
    ``rover-kinoplan verify`` measures those under model error.

    :param config: the :class:`~rover_kinoplan.config.KinoplanConfig` the plan was made with
    :param trajectory: array (n_ticks, 15), columns
        :data:`~rover_kinoplan.types.TRAJECTORY_COLUMNS`
    :return: ``{'roll', 'pitch', 'yaw_rate', 'torque'}`` ratios in [0, 1] for a feasible plan
        (0 for an empty trajectory)
    """
    rv, ph = config.rover, config.physics
    if not len(trajectory):
        return {'roll': 0.0, 'pitch': 0.0, 'yaw_rate': 0.0, 'torque': 0.0}
    col = {name: i for i, name in enumerate(TRAJECTORY_COLUMNS)}
    yaw_limit = rv.yaw_rate_max * (1.0 + ph.speed_tolerance / rv.v_max)
    torques = trajectory[:, col['u_fl']:col['u_rr'] + 1]
    return {'roll': float(np.max(np.abs(trajectory[:, col['roll']]))) / rv.roll_max,
            'pitch': float(np.max(np.abs(trajectory[:, col['pitch']]))) / rv.pitch_max,
            'yaw_rate': float(np.max(np.abs(trajectory[:, col['omega']]))) / yaw_limit,
            'torque': float(np.max(np.abs(torques))) / rv.u_max if rv.u_max > 0 else 0.0}
