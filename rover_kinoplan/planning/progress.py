"""Progress reports, cancel and deadline of one plan.

:meth:`Planner.plan <rover_kinoplan.planning.Planner.plan>` hands the search
:meth:`PlanProgress.should_stop` (polled between sub-goals and between the simulated motions
of every cell expansion, always from one thread) and :meth:`PlanProgress.on_processed`
(called once per processed sub-goal).  Polling is also what drives the progress callback:
the search polls far more often than every ``period``, so the caller hears from it at that
rate without a thread of its own.
"""

from __future__ import annotations

import time
from typing import Callable

#: longest time between two progress reports while the search polls [s] (≥ 2 Hz)
REPORT_PERIOD_S = 0.5


class PlanProgress:
    """Counters, progress callback, cancel and deadline of one search.

    :param t0: clock reading when the plan started [s]; elapsed time and the deadline count
        from it
    :param time_limit_s: the budget [s]; :meth:`should_stop` answers 'timeout' from
        ``t0 + time_limit_s`` on
    :param cost_to_go: ``cost_to_go(pose) -> float``: the cost-to-go estimate [m] of a
        reached pose (x [m], y [m], θ [rad]), array (3,)
    :param best_cost_to_go: the estimate at the start [m]
    :param cancel: returns True when the caller wants the search to stop, or None
    :param progress: ``progress(info)`` with ``elapsed_s`` [s], ``subgoals_processed``,
        ``subgoals_not_reached``, ``best_cost_to_go_m`` [m], or None
    :param period: longest time between two reports while the search polls [s]
    :param clock: the clock ``t0`` was read from [s] (a fake one in tests)
    """

    def __init__(self, t0: float, time_limit_s: float, cost_to_go: Callable,
                 best_cost_to_go: float, *, cancel: Callable[[], bool] | None = None,
                 progress: Callable[[dict], None] | None = None,
                 period: float = REPORT_PERIOD_S, clock: Callable[[], float] = time.perf_counter):
        self.t0 = t0
        self.deadline = t0 + time_limit_s
        self._cost_to_go = cost_to_go
        self._cancel, self._progress = cancel, progress
        self._period, self._clock = period, clock
        self._last_report = t0
        #: sub-goals processed by the local planner so far, and how many of them not reached
        self.processed = 0
        self.unreached = 0
        #: the smallest cost-to-go estimate of a reached sub-goal (or of the start) [m]
        self.best_cost_to_go = best_cost_to_go

    def info(self, now: float) -> dict:
        """The progress numbers at clock reading ``now`` [s] (the callback's argument)."""
        return {'elapsed_s': now - self.t0, 'subgoals_processed': self.processed,
                'subgoals_not_reached': self.unreached,
                'best_cost_to_go_m': self.best_cost_to_go}

    def report(self, now: float | None = None) -> None:
        """Call the progress callback now (and restart the period).

        :param now: clock reading [s] (default: read the clock)
        """
        now = self._clock() if now is None else now
        self._last_report = now
        if self._progress is not None:
            self._progress(self.info(now))

    def should_stop(self) -> str | None:
        """Report if a period has passed; then say whether the search must end.

        :return: 'canceled' when ``cancel()`` is True, else 'timeout' once the deadline has
            passed, else None
        """
        now = self._clock()
        if now - self._last_report >= self._period:
            self.report(now)
        if self._cancel is not None and self._cancel():
            return 'canceled'
        if now >= self.deadline:
            return 'timeout'
        return None

    def on_processed(self, node) -> None:
        """Count a processed high-level node.

        :param node: the node; ``node.result`` is None when its sub-goal was not reached,
            else holds the reached ``pose``
        """
        self.processed += 1
        if node.result is None:
            self.unreached += 1
        else:
            self.best_cost_to_go = min(self.best_cost_to_go, self._cost_to_go(node.result.pose))
