"""Validation of ``nav_msgs/srv/GetPlan`` requests (docs/DESIGN.md §6 error codes).

Pure functions on the request message: no node, no terrain.  The node calls
:func:`parse_request` before taking the planning lock, so malformed requests are answered at
once even while a plan runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from geometry_msgs.msg import PoseStamped

from rover_kinoplan.errors import ErrorCode, KinoplanError
from rover_kinoplan.ros.conversions import quaternion_yaw
from rover_kinoplan.types import Pose2D


class RequestError(KinoplanError):
    """A GetPlan request that cannot be planned as sent."""

    code = ErrorCode.INVALID_REQUEST


@dataclass(frozen=True)
class PlanRequest:
    """A validated request.

    :param start: start pose (x, y, yaw) [m, m, rad]
    :param goal: goal pose [m, m, rad]
    :param tolerance: requested goal x/y tolerance [m], 0 = the planner's default
    :param goal_stamp: ``sec.nanosec`` text of the goal header stamp (echoed in plan_result)
    """

    start: Pose2D
    goal: Pose2D
    tolerance: float
    goal_stamp: str


def stamp_text(stamp) -> str:
    """``sec.nanosec`` (9 digits) of a Time message."""
    return f'{int(stamp.sec)}.{int(stamp.nanosec):09d}'


def _pose(ps: PoseStamped, what: str, frame: str, qtol: float) -> Pose2D:
    fid = ps.header.frame_id
    if not fid:
        raise RequestError(f'{what}: header.frame_id is empty (expected {frame!r})',
                           ErrorCode.TF_ERROR)
    if fid != frame:
        raise RequestError(f'{what}: frame_id {fid!r} differs from the global frame {frame!r}',
                           ErrorCode.TF_ERROR)
    if ps.header.stamp.nanosec >= 1_000_000_000:
        raise RequestError(f'{what}: header.stamp.nanosec {ps.header.stamp.nanosec} must be '
                           '< 1e9')
    p, q = ps.pose.position, ps.pose.orientation
    for name, v in (('position.x', p.x), ('position.y', p.y), ('position.z', p.z),
                    ('orientation.x', q.x), ('orientation.y', q.y), ('orientation.z', q.z),
                    ('orientation.w', q.w)):
        if not math.isfinite(v):
            raise RequestError(f'{what}: {name} is {v!r} (must be finite)')
    norm = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
    if norm == 0.0:
        raise RequestError(f'{what}: orientation is the zero quaternion')
    if abs(norm - 1.0) > qtol:
        raise RequestError(f'{what}: orientation quaternion has norm {norm:.6g}, not 1 '
                           f'(tolerance {qtol:g})')
    return Pose2D(float(p.x), float(p.y), quaternion_yaw(q.x, q.y, q.z, q.w))


def parse_request(req, frame: str, quaternion_tolerance: float = 1e-3) -> PlanRequest:
    """Validate a GetPlan request.

    :param req: ``GetPlan.Request``
    :param frame: the global frame every pose must use
    :param quaternion_tolerance: accepted deviation of |q| from 1 [-]
    :return: the validated request
    :raises RequestError: code 202 for frame problems, 250 for everything else
    """
    start = _pose(req.start, 'start', frame, quaternion_tolerance)
    goal = _pose(req.goal, 'goal', frame, quaternion_tolerance)
    tol = float(req.tolerance)
    if not math.isfinite(tol) or tol < 0.0:
        raise RequestError(f'tolerance {tol!r} must be a finite number >= 0 [m]')
    return PlanRequest(start, goal, tol, stamp_text(req.goal.header.stamp))
