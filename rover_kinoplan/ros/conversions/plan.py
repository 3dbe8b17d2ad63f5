"""Plan -> ``nav_msgs/Path`` and ``trajectory_msgs/JointTrajectory``, and their decoders.

The trajectory is the planner's (n, 15) array in :data:`rover_kinoplan.types.TRAJECTORY_COLUMNS`
order, one row per control tick.  Wheel joint rates follow from the body's forward speed v and
yaw rate omega by rolling without slip on each side:
``rate_left = (v - omega*d/2) / R``, ``rate_right = (v + omega*d/2) / R`` (d = track, R = wheel
radius): the no-slip rate, not the simulated wheel spin, which the plan does not carry.  The
motion message (positions + velocities, no effort) is what a stock joint_trajectory_controller
accepts; the planned torques go on a separate effort-only message.
"""

from __future__ import annotations

import array
import math
from typing import Callable

import numpy as np
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from rover_kinoplan.config import RoverConfig
from rover_kinoplan.config.node import DEFAULT_WHEEL_JOINTS
from rover_kinoplan.types import TRAJECTORY_COLUMNS, WHEEL_NAMES

COL = {name: k for k, name in enumerate(TRAJECTORY_COLUMNS)}
#: default joint names of the six wheels, in WHEEL_NAMES (torque) order
JOINT_NAMES = DEFAULT_WHEEL_JOINTS
assert JOINT_NAMES == tuple(f'wheel_{w}_joint' for w in WHEEL_NAMES)
#: JointTrajectoryController tolerance for "zero" end velocity (float epsilon)
JTC_ZERO = float(np.finfo(np.float32).eps)


def time_plus(base: Time, seconds: float) -> Time:
    """``base + seconds`` as a Time message (nanosecond rounding)."""
    total = base.sec * 1_000_000_000 + base.nanosec + int(round(seconds * 1e9))
    return Time(sec=total // 1_000_000_000, nanosec=total % 1_000_000_000)


def time_seconds(t: Time) -> float:
    """A Time or Duration message in seconds."""
    return t.sec + t.nanosec * 1e-9


def yaw_quaternion(yaw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(z, w)`` components of the rotation by ``yaw`` about +z [rad]."""
    return np.sin(0.5 * yaw), np.cos(0.5 * yaw)


def quaternion_yaw(x: float, y: float, z: float, w: float) -> float:
    """Yaw [rad] of a (not necessarily planar) unit quaternion (ZYX convention)."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def trajectory_to_path(traj: np.ndarray, *, frame: str, start: Time,
                       height: Callable | None = None) -> Path:
    """Encode a planned trajectory as a Path.

    :param traj: (n, 15) trajectory, columns TRAJECTORY_COLUMNS
    :param frame: frame_id of the path and its poses
    :param start: stamp of t = 0 (the header stamp); pose k is stamped ``start + t_k``
    :param height: ``height(x, y)`` of the terrain [m] (vectorised); None keeps the plan's z
    :return: the Path (one pose per row)
    """
    traj = np.asarray(traj, dtype=np.float64)
    path = Path()
    path.header.frame_id = frame
    path.header.stamp = start
    if not len(traj):
        return path
    x, y = traj[:, COL['x']], traj[:, COL['y']]
    z = traj[:, COL['z']].copy()
    if height is not None:
        hz = np.asarray(height(x, y), dtype=np.float64)
        z = np.where(np.isfinite(hz), hz, z)
    qz, qw = yaw_quaternion(traj[:, COL['yaw']])
    t0 = traj[0, COL['t']]
    poses = []
    for k in range(len(traj)):
        p = PoseStamped()
        p.header.frame_id = frame
        p.header.stamp = time_plus(start, traj[k, COL['t']] - t0)
        p.pose.position.x, p.pose.position.y, p.pose.position.z = \
            float(x[k]), float(y[k]), float(z[k])
        p.pose.orientation.z, p.pose.orientation.w = float(qz[k]), float(qw[k])
        poses.append(p)
    path.poses = poses
    return path


def path_to_arrays(path: Path) -> np.ndarray:
    """Decode a Path to an (n, 5) array of ``t, x, y, z, yaw`` (t relative to the header)."""
    t0 = time_seconds(path.header.stamp)
    rows = [(time_seconds(p.header.stamp) - t0, p.pose.position.x, p.pose.position.y,
             p.pose.position.z, quaternion_yaw(p.pose.orientation.x, p.pose.orientation.y,
                                               p.pose.orientation.z, p.pose.orientation.w))
            for p in path.poses]
    return np.array(rows, dtype=np.float64).reshape(-1, 5)


def wheel_rates(traj: np.ndarray, rover: RoverConfig, n_wheels: int = len(WHEEL_NAMES)
                ) -> np.ndarray:
    """Wheel spin rates from the body's v and omega, rolling without slip.

    This is the no-slip (kinematic) rate, not the simulated wheel spin: the planned trajectory
    (``TRAJECTORY_COLUMNS``) does not carry the simulated spin rates, only the body motion.
    On slippery ground the simulated wheels spin faster than this.

    :param traj: (n, 15) trajectory
    :param rover: geometry (track d, wheel radius R)
    :param n_wheels: number of wheels, front to rear, left then right (even index = left)
    :return: (n, n_wheels) rates [rad/s]
    """
    v, om = traj[:, COL['v']], traj[:, COL['omega']]
    half = 0.5 * rover.track * om
    left, right = (v - half) / rover.wheel_radius, (v + half) / rover.wheel_radius
    is_left = (np.arange(n_wheels) % 2 == 0)[None, :]
    return np.where(is_left, left[:, None], right[:, None])


def _strict_rows(traj: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Which rows advance in time by at least 1 ns over every earlier row, and their times.

    :return: (keep mask (n,) bool, times of the kept rows [ns] from the first row)
    """
    ns = np.rint((traj[:, COL['t']] - traj[0, COL['t']]) * 1e9).astype(np.int64)
    keep = np.ones(len(ns), dtype=bool)
    keep[1:] = ns[1:] > np.maximum.accumulate(ns)[:-1]
    return keep, ns[keep]


def _strict_times(traj: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows whose time advances by at least 1 ns over every earlier row, and their times [ns]."""
    keep, ns = _strict_rows(traj)
    return traj[keep], ns


def _points(ns: np.ndarray, n: int, **fields: np.ndarray) -> list:
    # array('d') slices skip rclpy's per-element checks of Python lists (about 2x faster)
    arrays = {k: _doubles(a) for k, a in fields.items()}
    secs, nsecs = (ns // 1_000_000_000).tolist(), (ns % 1_000_000_000).tolist()
    points = []
    for k in range(len(ns)):
        s = slice(n * k, n * k + n)
        points.append(JointTrajectoryPoint(
            time_from_start=Duration(sec=secs[k], nanosec=nsecs[k]),
            **{name: a[s] for name, a in arrays.items()}))
    return points


def trajectory_to_joint_trajectory(traj: np.ndarray, rover: RoverConfig, *,
                                   joint_names=JOINT_NAMES, start_positions=None,
                                   stamp: Time | None = None,
                                   effort: bool = False,
                                   simulated=None) -> JointTrajectory:
    """Encode the wheel motion as a JointTrajectory a stock JointTrajectoryController accepts.

    With ``simulated`` (the node passes it) positions [rad] are ``start_positions`` (the
    wheels' current angles; 0 where not given) plus the simulated wheel angles, and velocities
    [rad/s] are the simulated spin rates: what the wheels did in the model, slip included.
    Without it, positions integrate the no-slip rates of :func:`wheel_rates` (trapezoid rule)
    and velocities are those rates.  Rows whose time does not advance by at least 1 ns are dropped so
    ``time_from_start`` is strictly increasing; the last point's velocities are set to
    exactly 0 (the planner ends at rest, within its goal tolerance), as JTC requires.

    :param traj: (n, 15) trajectory
    :param rover: geometry for :func:`wheel_rates`
    :param joint_names: one joint per wheel, front to rear, left then right
    :param start_positions: the joints' angles at the start [rad], in ``joint_names`` order;
        None = all 0
    :param stamp: header stamp (when to start; None = 0, which JTC takes as "now")
    :param effort: also fill ``effort`` with the planned torques [N*m] (stock JTC rejects
        it; the node never does this, see :func:`trajectory_to_effort_trajectory`)
    :param simulated: None, or (angles (n, n_joints) [rad] relative to the start, rates
        (n, n_joints) [rad/s]) per trajectory row, from
        :func:`rover_kinoplan.planning.wheel_motion.wheel_motion`
    :return: the message
    """
    traj = np.asarray(traj, dtype=np.float64)
    names = list(joint_names)
    n = len(names)
    msg = JointTrajectory()
    msg.joint_names = names
    if stamp is not None:
        msg.header.stamp = stamp
    if not len(traj):
        return msg
    q0 = np.zeros(n) if start_positions is None else \
        np.asarray(start_positions, dtype=np.float64).reshape(n)
    keep, ns = _strict_rows(traj)
    traj = traj[keep]
    if simulated is not None:
        sim_angles, sim_rates = (np.asarray(a, dtype=np.float64) for a in simulated)
        if sim_angles.shape != (len(keep), n) or sim_rates.shape != (len(keep), n):
            raise ValueError(f'simulated wheel motion of shape {sim_angles.shape} / '
                             f'{sim_rates.shape} for {len(keep)} rows and {n} joints')
        angles = q0[None, :] + sim_angles[keep]
        rates = sim_rates[keep].copy()
    else:
        rates = wheel_rates(traj, rover, n)
        dt = np.diff(ns) * 1e-9
        angles = q0[None, :] + np.vstack([
            np.zeros((1, n)), np.cumsum(0.5 * (rates[1:] + rates[:-1]) * dt[:, None], axis=0)])
    rates[-1] = 0.0
    fields = {'positions': angles, 'velocities': rates}
    if effort:
        fields['effort'] = _torques(traj, n)
    msg.points = _points(ns, n, **fields)
    return msg


def _torques(traj: np.ndarray, n: int) -> np.ndarray:
    torques = traj[:, COL['u_fl']:COL['u_rr'] + 1]
    if torques.shape[1] != n:
        raise ValueError(f'the trajectory has {torques.shape[1]} torque columns, not one per '
                         f'joint ({n})')
    return torques


def trajectory_to_effort_trajectory(traj: np.ndarray, *, joint_names=JOINT_NAMES,
                                    stamp: Time | None = None) -> JointTrajectory:
    """Encode the planned wheel torques as an effort-only JointTrajectory.

    For torque-level controllers (``~/wheel_effort_trajectory``): per point only ``effort``
    [N*m], the torque held from this point to the next (0 in the last point), at the same
    ``time_from_start`` as :func:`trajectory_to_joint_trajectory`.

    :param traj: (n, 15) trajectory
    :param joint_names: one joint per torque column (fl, fr, ml, mr, rl, rr)
    :param stamp: header stamp (None = 0)
    :return: the message
    :raises ValueError: when the number of names is not the number of torque columns
    """
    traj = np.asarray(traj, dtype=np.float64)
    names = list(joint_names)
    msg = JointTrajectory()
    msg.joint_names = names
    if stamp is not None:
        msg.header.stamp = stamp
    if not len(traj):
        _torques(traj, len(names))
        return msg
    traj, ns = _strict_times(traj)
    msg.points = _points(ns, len(names), effort=_torques(traj, len(names)))
    return msg


def start_angles(joint_names, known: dict) -> tuple[np.ndarray, list]:
    """Current angles of ``joint_names`` from the latest joint states.

    :param joint_names: the wheel joints
    :param known: ``{joint name: position [rad]}`` seen on joint_states
    :return: (angles [rad], 0 for joints never seen; names of the joints never seen)
    """
    angles = np.array([float(known.get(n, 0.0)) for n in joint_names])
    missing = [n for n in joint_names if n not in known]
    return angles, missing


def _doubles(a: np.ndarray) -> array.array:
    out = array.array('d')
    out.frombytes(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return out


def joint_trajectory_to_arrays(msg: JointTrajectory) -> dict[str, np.ndarray]:
    """Decode to ``{'t': (n,), 'positions', 'velocities', 'effort': (n, joints)}``."""
    n, j = len(msg.points), len(msg.joint_names)

    def grab(attr):
        rows = [list(getattr(p, attr)) for p in msg.points]
        return np.array(rows, dtype=np.float64).reshape(n, -1) if n else np.zeros((0, j))
    return {'t': np.array([time_seconds(p.time_from_start) for p in msg.points]),
            'positions': grab('positions'), 'velocities': grab('velocities'),
            'effort': grab('effort')}


def check_joint_trajectory(msg: JointTrajectory, joints=JOINT_NAMES, *,
                           allow_effort: bool = True) -> list[str]:
    """Apply the checks of ros2_controllers' JointTrajectoryController.

    Mirrors ``validate_trajectory_msg`` of joint_trajectory_controller (Jazzy).

    Stock JTC (Jazzy) rejects any non-empty ``effort`` field; ``allow_effort=False`` applies
    that rule too (the node's ``~/wheel_trajectory`` passes it: it never carries effort).

    :param msg: the trajectory
    :param joints: the controller's joints
    :param allow_effort: accept an effort field of the right size
    :return: the problems found (empty = accepted)
    """
    problems = []
    names = list(msg.joint_names)
    if not names:
        problems.append('empty joint names')
    if len(set(names)) != len(names):
        problems.append('duplicate joint names')
    if sorted(names) != sorted(joints):
        problems.append(f'joints {names} do not match the controller joints {list(joints)}')
    if not msg.points:
        problems.append('empty trajectory')
        return problems
    if any(abs(v) > JTC_ZERO for v in msg.points[-1].velocities):
        problems.append('velocity of the last point is not zero')
    prev = None
    for k, p in enumerate(msg.points):
        t = p.time_from_start.sec * 1_000_000_000 + p.time_from_start.nanosec
        if prev is not None and t <= prev:
            problems.append(f'time_from_start not strictly increasing at point {k}')
        prev = t
        if len(p.positions) != len(names):
            problems.append(f'positions size {len(p.positions)} != {len(names)} at point {k}')
        for attr in ('velocities', 'accelerations') + (('effort',) if allow_effort else ()):
            v = getattr(p, attr)
            if len(v) and len(v) != len(names):
                problems.append(f'{attr} size {len(v)} != {len(names)} at point {k}')
        if not allow_effort and len(p.effort):
            problems.append(f'effort field present at point {k} (not supported by JTC)')
        vals = list(p.positions) + list(p.velocities) + list(p.accelerations) + list(p.effort)
        if not all(math.isfinite(v) for v in vals):
            problems.append(f'non-finite value at point {k}')
    return problems


def messages_to_trajectory(path: Path, joints: JointTrajectory | None,
                           rover: RoverConfig,
                           effort: JointTrajectory | None = None) -> np.ndarray:
    """Rebuild an (n, 15) trajectory from the published Path and JointTrajectory.

    The inverse of :func:`trajectory_to_path` + :func:`trajectory_to_joint_trajectory` for
    t, x, y, z (terrain height), yaw, v, omega and the torques; roll and pitch are not
    published and come back as 0.  v and omega follow from the front wheel rates:
    ``v = R (w_l + w_r) / 2``, ``omega = R (w_r - w_l) / d``.

    :param path: the ~/plan message
    :param joints: the ~/wheel_trajectory message (None: v, omega, torques stay 0); joints
        in the default names are matched by name, others taken in order (fl, fr, ml, ...)
    :param rover: geometry (wheel radius R, track d)
    :param effort: the ~/wheel_effort_trajectory message (None: torques from ``joints``'
        effort if it has any, else 0)
    :return: (n, 15) array in TRAJECTORY_COLUMNS order
    """
    p = path_to_arrays(path)
    out = np.zeros((len(p), len(TRAJECTORY_COLUMNS)))
    out[:, [COL['t'], COL['x'], COL['y'], COL['z'], COL['yaw']]] = p
    if joints is None or not len(joints.points) or not len(p):
        return out
    a = joint_trajectory_to_arrays(joints)
    names = list(joints.joint_names)
    order = [names.index(n) for n in JOINT_NAMES] if set(JOINT_NAMES) <= set(names) \
        else list(range(min(len(names), len(JOINT_NAMES))))
    vel = a['velocities'][:, order]
    if effort is not None and len(effort.points):
        e = joint_trajectory_to_arrays(effort)
        eff = e['effort'][np.clip(np.searchsorted(e['t'], a['t'] - 1e-9), 0,
                                  len(e['t']) - 1)]
    else:
        eff = a['effort']
    # JointTrajectory drops rows whose time does not advance: match rows by time
    k = np.clip(np.searchsorted(a['t'], p[:, 0] - 1e-9), 0, len(a['t']) - 1)
    wl, wr = vel[k, 0], vel[k, 1]
    out[:, COL['v']] = rover.wheel_radius * (wl + wr) / 2.0
    out[:, COL['omega']] = rover.wheel_radius * (wr - wl) / rover.track
    if eff.size and len(order) == 6:
        out[:, COL['u_fl']:COL['u_rr'] + 1] = eff[k][:, order]
    return out
