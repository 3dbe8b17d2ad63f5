"""The local searches of the high-level A*: one at a time, or ahead on worker threads.

The A* (:class:`~rover_kinoplan.planning.high_level.HighLevelSearch`) asks for the local
search of each node it pops, in order.  :class:`LocalSearches` runs it on the calling thread.
:class:`LookAhead` runs it on a pool of worker threads, one local planner each, and keeps
the other workers busy with the next best nodes on the open list meanwhile.  A local search
depends only on its parent's state and its sub-goal, so a result computed ahead is the one
the node gets when it is popped: the plan is the same for any number of workers, only the
wall time changes.  (Results computed ahead for nodes never popped are dropped.)

Stopping: the search's ``should_stop`` is polled on the main thread only (so progress is
reported from one thread); :class:`StopLatch` keeps the first reason it gives, and the
workers only read that.
"""

from __future__ import annotations

import heapq
import queue
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor
from concurrent.futures import wait as futures_wait
from typing import Callable

import numpy as np

#: how long the main thread waits for a worker before it polls ``should_stop`` again [s]
POLL_S = 0.02


def connect_counted(planner, node, should_stop: Callable[[], bool]) -> tuple:
    """``planner.connect`` for a node, with the work it took.

    :param planner: a local planner; its optional ``work() -> (cells, steps)`` gives running
        totals (zeros without it)
    :param node: the high-level node to reach (its parent holds the reached state)
    :param should_stop: returns True when the local search must stop
    :return: (the local result or None, work array (2,) int64: cells expanded, physics steps)
    """
    work = getattr(planner, 'work', None)
    before = np.asarray(work(), dtype=np.int64) if work else np.zeros(2, dtype=np.int64)
    result = planner.connect(node.parent.result.state, node.subgoal, should_stop)
    after = np.asarray(work(), dtype=np.int64) if work else np.zeros(2, dtype=np.int64)
    return result, after - before


class StopLatch:
    """The first stop reason the search's ``should_stop`` gave during its local searches.

    :param should_stop: returns 'timeout'/'canceled' when the search must end, else None
        (polled from the main thread only)
    """

    def __init__(self, should_stop: Callable[[], str | None]):
        self._should_stop = should_stop
        #: None, or the first reason ``should_stop`` gave through :meth:`poll`
        self.reason: str | None = None

    def poll(self) -> bool:
        """Poll ``should_stop`` until it gives a reason, then keep that one (main thread).

        :return: True when the local searches must stop
        """
        if self.reason is None:
            self.reason = self._should_stop()
        return self.reason is not None

    def is_set(self) -> bool:
        """True once a reason was latched (any thread; never polls)."""
        return self.reason is not None


class LocalSearches:
    """One local search at a time, on the calling thread.

    :param planner: the local planner
    :param stop: the search's stop latch (polled by the local planner)
    """

    def __init__(self, planner, stop: StopLatch):
        self._planner, self._stop = planner, stop

    def connect(self, key: int, node) -> tuple:
        """The local search of a popped node.

        :param key: the node's open-list key (unique push counter)
        :param node: the node
        :return: (local result or None, work (2,)), see :func:`connect_counted`
        """
        return connect_counted(self._planner, node, self._stop.poll)

    def close(self) -> None:
        """Nothing runs in the background here."""

    def __enter__(self) -> 'LocalSearches':
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class LookAhead(LocalSearches):
    """Local searches on one worker thread per planner, searching the open list ahead.

    :param planners: independent local planners (≥ 2), one per worker; any of them may
        take any node
    :param open_list: the A* open list, a heap of ``(f, key, node)`` entries, read (never
        changed) to find the next best nodes
    :param stop: the search's stop latch: polled while the main thread waits; once set, no
        new search starts and the running ones are asked to stop
    """

    def __init__(self, planners: list, open_list: list, stop: StopLatch):
        self._n = len(planners)
        self._open = open_list
        self._stop = stop
        self._pool = ThreadPoolExecutor(self._n, 'kinoplan-local')
        self._idle: queue.SimpleQueue = queue.SimpleQueue()
        for p in planners:
            self._idle.put(p)
        self._pending: dict[int, Future] = {}     # open-list key → its search ahead
        self._abandon = False

    def connect(self, key: int, node) -> tuple:
        """The local search of a popped node: the one done ahead, or a new one.

        Waits for it on the main thread, handing idle workers the next best nodes and
        polling the stop latch meanwhile.

        :param key: the node's open-list key
        :param node: the node (already popped off the open list)
        :return: (local result or None, work (2,)), see :func:`connect_counted`
        """
        future = self._pending.pop(key, None) or self._pool.submit(self._run, node)
        return self._wait(future)

    def close(self) -> None:
        """Stop the searches still running (their results are not needed) and the pool."""
        self._abandon = True
        self._pool.shutdown(wait=True, cancel_futures=True)

    # -- workers ------------------------------------------------------------------------------
    def _run(self, node) -> tuple:
        planner = self._idle.get()
        try:
            return connect_counted(planner, node, self._worker_stop)
        finally:
            self._idle.put(planner)

    def _worker_stop(self) -> bool:
        # workers never poll should_stop themselves: progress is reported from one thread
        return self._abandon or self._stop.is_set()

    def _running(self) -> int:
        return sum(not f.done() for f in self._pending.values())

    def _search_ahead(self) -> None:
        """Give every idle worker the best node on the open list without a search yet (one
        worker is kept for the popped node the main thread waits for)."""
        free = self._n - 1 - self._running()
        if free <= 0:
            return
        for _, key, node in heapq.nsmallest(len(self._pending) + free, self._open):
            if free == 0:
                break
            if key not in self._pending:
                self._pending[key] = self._pool.submit(self._run, node)
                free -= 1

    def _wait(self, future: Future) -> tuple:
        # a search ahead that ends before the popped one hands its worker the next best node
        # at once (otherwise it would idle until the popped node's search is done)
        while True:
            if not self._stop.is_set():
                self._search_ahead()
            busy = [future] + [f for f in self._pending.values() if not f.done()]
            done, _ = futures_wait(busy, timeout=POLL_S, return_when=FIRST_COMPLETED)
            if future in done:
                return future.result()
            self._stop.poll()


def local_searches(local, speculative: list | None, open_list: list,
                   stop: StopLatch) -> LocalSearches:
    """The local searches of one A* run.

    :param local: the main local planner
    :param speculative: extra independent local planners for searching ahead (None or
        empty: one search at a time on the calling thread)
    :param open_list: the A* open list (see :class:`LookAhead`)
    :param stop: the search's stop latch
    :return: a context manager; leaving it stops what still runs
    """
    planners = [local] + list(speculative or [])
    if len(planners) == 1:
        return LocalSearches(local, stop)
    return LookAhead(planners, open_list, stop)
