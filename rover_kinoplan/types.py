"""Core value types shared by every layer: poses, planner status, plan statistics and result.

Nothing here imports terrain, physics or planning code, so any layer may use these types.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np

from rover_kinoplan.errors import ErrorCode

#: Column order of ``trajectory.csv`` and of :attr:`PlanResult.trajectory` (docs/DESIGN.md §6).
TRAJECTORY_COLUMNS = ('t', 'x', 'y', 'z', 'yaw', 'roll', 'pitch', 'v', 'omega',
                      'u_fl', 'u_fr', 'u_ml', 'u_mr', 'u_rl', 'u_rr')

#: Wheel order of torque vectors (front-left, front-right, middle-left, ...).
WHEEL_NAMES = ('fl', 'fr', 'ml', 'mr', 'rl', 'rr')


def wrap_angle(a: float) -> float:
    """Wrap an angle to [-pi, pi) [rad]."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class Pose2D:
    """Planar sub-configuration q = (x, y, theta) in the world frame.

    :param x: position along world x [m]
    :param y: position along world y [m]
    :param theta: yaw about world z, counter-clockwise from +x [rad]
    """

    x: float
    y: float
    theta: float

    def is_finite(self) -> bool:
        """True when all three components are finite numbers."""
        return all(math.isfinite(v) for v in (self.x, self.y, self.theta))

    def distance(self, other: 'Pose2D') -> float:
        """Euclidean distance in the plane [m]."""
        return math.hypot(self.x - other.x, self.y - other.y)

    def yaw_error(self, other: 'Pose2D') -> float:
        """Absolute wrapped yaw difference [rad]."""
        return abs(wrap_angle(self.theta - other.theta))

    def as_dict(self) -> dict[str, float]:
        """``{'x', 'y', 'theta'}`` for JSON output."""
        return {'x': float(self.x), 'y': float(self.y), 'theta': float(self.theta)}


class PlannerStatus(enum.Enum):
    """Outcome of a planning request (named after OMPL's PlannerStatus)."""

    SUCCESS = 'SUCCESS'
    TIMEOUT = 'TIMEOUT'
    NO_VALID_PATH = 'NO_VALID_PATH'
    INVALID_START = 'INVALID_START'
    INVALID_GOAL = 'INVALID_GOAL'
    START_OUTSIDE_MAP = 'START_OUTSIDE_MAP'
    GOAL_OUTSIDE_MAP = 'GOAL_OUTSIDE_MAP'
    CANCELED = 'CANCELED'
    INVALID_REQUEST = 'INVALID_REQUEST'
    UNKNOWN = 'UNKNOWN'

    @property
    def error_code(self) -> ErrorCode:
        """The docs/DESIGN.md §6 error code of this status."""
        return _STATUS_CODES[self]


_STATUS_CODES = {
    PlannerStatus.SUCCESS: ErrorCode.NONE,
    PlannerStatus.TIMEOUT: ErrorCode.TIMEOUT,
    PlannerStatus.NO_VALID_PATH: ErrorCode.NO_VALID_PATH,
    PlannerStatus.INVALID_START: ErrorCode.START_OCCUPIED,
    PlannerStatus.INVALID_GOAL: ErrorCode.GOAL_OCCUPIED,
    PlannerStatus.START_OUTSIDE_MAP: ErrorCode.START_OUTSIDE_MAP,
    PlannerStatus.GOAL_OUTSIDE_MAP: ErrorCode.GOAL_OUTSIDE_MAP,
    PlannerStatus.CANCELED: ErrorCode.CANCELED,
    PlannerStatus.INVALID_REQUEST: ErrorCode.INVALID_REQUEST,
    PlannerStatus.UNKNOWN: ErrorCode.UNKNOWN,
}


@dataclass
class PlanStats:
    """Search statistics: the paper's Table 1 columns plus work counters."""

    subgoals_processed: int = 0      # sub-goals processed by the local planner
    subgoals_on_path: int = 0        # sub-goals lying on the returned trajectory
    subgoals_not_reached: int = 0    # sub-goals the local planner failed to reach
    cells_expanded: int = 0          # local 5D cells expanded (CellExpansion calls)
    sim_steps: int = 0               # physics steps simulated (search and shortcut pass)
    planning_time_s: float = 0.0     # wall-clock run time [s]
    shortcuts_tried: int = 0         # local searches of the shortcut pass on candidates
    shortcuts_taken: int = 0         # shortcuts taken into the plan

    def as_dict(self) -> dict[str, int]:
        """The ``stats`` object of ``result.json`` (planning time is reported beside it)."""
        return {'subgoals_processed': self.subgoals_processed,
                'subgoals_on_path': self.subgoals_on_path,
                'subgoals_not_reached': self.subgoals_not_reached,
                'cells_expanded': self.cells_expanded,
                'sim_steps': self.sim_steps,
                'shortcuts_tried': self.shortcuts_tried,
                'shortcuts_taken': self.shortcuts_taken}


@dataclass
class PlanResult:
    """What the planner facade returns.

    :param status: outcome; only ``SUCCESS`` carries a feasible trajectory to the goal
    :param message: human-readable explanation (empty on success)
    :param trajectory: array (n_ticks, 15) with columns :data:`TRAJECTORY_COLUMNS`, one row per
        control tick, SI units; on TIMEOUT/CANCELED it may hold the best partial trajectory
    :param stats: search statistics
    :param goal: the goal the plan was made for
    :param tree: search-tree snapshot for pictures/markers: ``{'subgoals': (k, 3),
        'reached': (m, 3), 'unreached': (j, 3)}`` arrays of (x, y, theta)
    :param robustness: the planner's own perturbed-world check of a successful plan
        (:func:`rover_kinoplan.planning.robustness.check`), or None when it did not run
    """

    status: PlannerStatus
    message: str = ''
    trajectory: np.ndarray = field(default_factory=lambda: np.zeros((0, len(TRAJECTORY_COLUMNS))))
    stats: PlanStats = field(default_factory=PlanStats)
    goal: Pose2D | None = None
    tree: dict = field(default_factory=dict)
    robustness: dict | None = None

    @property
    def success(self) -> bool:
        """True only for a complete feasible trajectory."""
        return self.status is PlannerStatus.SUCCESS

    @property
    def error_code(self) -> ErrorCode:
        """docs/DESIGN.md §6 error code."""
        return self.status.error_code

    @property
    def duration_s(self) -> float:
        """Trajectory duration t_f [s] (0 for an empty trajectory)."""
        return float(self.trajectory[-1, 0]) if len(self.trajectory) else 0.0

    @property
    def path_length_m(self) -> float:
        """Planar length of the trajectory [m]."""
        if len(self.trajectory) < 2:
            return 0.0
        d = np.diff(self.trajectory[:, 1:3], axis=0)
        return float(np.hypot(d[:, 0], d[:, 1]).sum())

    @property
    def final_pose(self) -> Pose2D | None:
        """Last (x, y, yaw) of the trajectory, or None if empty."""
        if not len(self.trajectory):
            return None
        r = self.trajectory[-1]
        return Pose2D(float(r[1]), float(r[2]), float(r[4]))
