"""The budget of one plan: how long and how many sub-goals its search may take.

A budget belongs to a request, not to a planner.  The configuration keeps its defaults
(``planner.time_limit`` and ``planner.max_iterations``: ROS parameters and CLI defaults) and
every caller hands :meth:`~rover_kinoplan.planning.Planner.plan` an explicit
:class:`Budget`; the planner never reads the two fields of its own configuration.  So one
:class:`~rover_kinoplan.planning.Planner` (its models, packed terrain and free space, which
take a while to build) serves requests with any budget, and :func:`planner_key` says what it
does depend on.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from rover_kinoplan.config import KinoplanConfig
from rover_kinoplan.config.planner import PlannerConfig

#: the ``planner`` fields that hold budget defaults (read only by :meth:`Budget.from_config`)
BUDGET_FIELDS = ('time_limit', 'max_iterations')


@dataclass(frozen=True)
class Budget:
    """Limits of one search.

    :param time_limit_s: wall-clock budget [s]; :meth:`Planner.plan` answers
        INVALID_REQUEST unless it is finite and > 0
    :param max_iterations: bound on the sub-goals processed by the local planner [-]
    """

    time_limit_s: float
    max_iterations: int

    @classmethod
    def from_config(cls, planner: PlannerConfig) -> 'Budget':
        """The default budget of a configuration.

        :param planner: the ``planner`` section (``time_limit``, ``max_iterations``)
        :return: the budget those defaults give
        """
        return cls(float(planner.time_limit), int(planner.max_iterations))


def planner_key(config: KinoplanConfig) -> tuple:
    """What a planner built from ``config`` depends on, for caching planners.

    Two configurations with equal keys build planners that plan alike on the same terrain:
    the rover, physics and terrain sections and the planner section with its budget fields
    reset to their schema defaults (the ``node`` section only concerns the ROS front end).

    :param config: a full configuration
    :return: a tuple of frozen sections (compare with ``==``; hashable)
    """
    neutral = PlannerConfig()
    planner = dataclasses.replace(config.planner,
                                  **{f: getattr(neutral, f) for f in BUDGET_FIELDS})
    return config.rover, config.physics, config.terrain, planner
