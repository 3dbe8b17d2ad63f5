"""Error codes (Nav2 numbering, docs/DESIGN.md §6) and the exception types that carry them.

The core raises :class:`KinoplanError` subclasses; the CLI maps them onto exit codes and the
ROS node onto ``error_code`` values, so both front ends report the same code for the same
problem.
"""

from __future__ import annotations

import enum


class ErrorCode(enum.IntEnum):
    """Planner error codes; numbering follows Nav2's ComputePathToPose."""

    NONE = 0
    UNKNOWN = 200
    TF_ERROR = 202          # frame_id does not match the global frame
    START_OUTSIDE_MAP = 203
    GOAL_OUTSIDE_MAP = 204
    START_OCCUPIED = 205
    GOAL_OCCUPIED = 206
    TIMEOUT = 207
    NO_VALID_PATH = 208
    INVALID_REQUEST = 250
    NO_TERRAIN = 251
    BUSY = 252
    CANCELED = 253


class KinoplanError(Exception):
    """Base class of all errors raised on purpose by rover_kinoplan.

    :param message: one readable line saying what is wrong
    :param code: the :class:`ErrorCode` a front end reports for it
    """

    code: ErrorCode = ErrorCode.UNKNOWN

    def __init__(self, message: str, code: ErrorCode | None = None):
        super().__init__(message)
        if code is not None:
            self.code = ErrorCode(code)

    @property
    def message(self) -> str:
        """The human-readable message."""
        return str(self.args[0]) if self.args else ''


class ConfigError(KinoplanError):
    """A configuration value is unknown, of the wrong type or out of range."""

    code = ErrorCode.INVALID_REQUEST


class ScenarioError(KinoplanError):
    """A scenario file or one of its arrays is malformed."""

    code = ErrorCode.INVALID_REQUEST


class TerrainError(KinoplanError):
    """Terrain data (grid, regions, obstacles, point cloud) is malformed."""

    code = ErrorCode.INVALID_REQUEST
