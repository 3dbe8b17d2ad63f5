"""Compile every numba kernel of the planner before the first real request.

numba compiles a ``cache=True`` kernel on its first call and stores it under
``NUMBA_CACHE_DIR``, keyed by the source file.  A fresh install therefore pays the compile
(tens of seconds) on its first plan; without this warm-up that cost would eat the first
request's time limit and make it time out.  :func:`warm_up` plans a short straight hop on a
small flat terrain, which runs the physics step, the constraint checks and the local planner's
compiled loop once; with a filled cache it takes well under a second.
"""

from __future__ import annotations

import time

import numpy as np

from rover_kinoplan.config import KinoplanConfig
from rover_kinoplan.planning.budget import Budget
from rover_kinoplan.planning.planner import Planner
from rover_kinoplan.terrain import build_terrain
from rover_kinoplan.types import PlanResult, Pose2D

#: side of the flat warm-up terrain [m] and its resolution [m]
_SIDE, _RES = 6.0, 0.1


def warm_up(config: KinoplanConfig | None = None, *, time_limit: float = 600.0) -> tuple[float, PlanResult]:
    """Run one short plan so that all planner kernels are compiled (or loaded from cache).

    :param config: parameters whose rover/physics/planner sections are used (default: defaults)
    :param time_limit: budget of the warm-up plan [s]; generous, since compiling cannot be
        interrupted and the plan itself is short
    :return: (wall time [s], the warm-up plan's result)
    """
    cfg = config or KinoplanConfig()
    t0 = time.perf_counter()
    n = int(round(_SIDE / _RES)) + 1
    terrain = build_terrain(np.zeros((n, n)), _RES, (0.0, 0.0), config=cfg.terrain)
    start = Pose2D(2.0, _SIDE / 2, 0.0)
    goal = Pose2D(3.5, _SIDE / 2, 0.0)
    budget = Budget(float(time_limit), cfg.planner.max_iterations)
    result = Planner(terrain, cfg).plan(start, goal, budget)
    return time.perf_counter() - t0, result
