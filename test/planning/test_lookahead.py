"""Local searches of the A*, inline or ahead on worker threads
(:mod:`rover_kinoplan.planning.lookahead`), with local-planner doubles."""

import heapq
import time
from types import SimpleNamespace

import numpy as np
import pytest

from rover_kinoplan.planning.lookahead import (LocalSearches, LookAhead, StopLatch,
                                               connect_counted, local_searches)

pytestmark = pytest.mark.timeout(60)


def node(name, parent_state='parent'):
    """A popped high-level node: sub-goal ``name``, its parent's reached state."""
    return SimpleNamespace(subgoal=name,
                           parent=SimpleNamespace(result=SimpleNamespace(state=parent_state)))


class Double:
    """Reaches every sub-goal; counts its work; records what it was asked, by which thread.

    :param hold: sub-goals whose search waits until ``should_stop()`` says so (10 s at most)
    """

    def __init__(self, calls, hold=()):
        self.calls, self.hold = calls, set(hold)
        self.cells = 0
        self.stopped = []

    def work(self):
        return self.cells, 10 * self.cells

    def connect(self, state, sg, should_stop):
        self.calls.append(sg)
        self.cells += 1
        if sg in self.hold:
            t0 = time.monotonic()
            while not should_stop() and time.monotonic() - t0 < 10.0:
                time.sleep(0.005)
            self.stopped.append(sg)
            return None
        if should_stop():
            return None
        return (state, sg)


def never():
    return None


def open_list(*names):
    """A heap of (f, key, node) entries, f and key in the order given."""
    heap = []
    for k, name in enumerate(names, start=1):
        heapq.heappush(heap, (float(k), k, node(name)))
    return heap


def test_connect_counted_returns_the_work_of_that_search_only():
    calls = []
    d = Double(calls)
    d.cells = 7                              # earlier searches of this planner
    result, work = connect_counted(d, node('a', 's0'), lambda: False)
    assert result == ('s0', 'a') and work.tolist() == [1, 10] and work.dtype == np.int64
    bare = SimpleNamespace(connect=lambda state, sg, stop: 'r')     # no work(): zeros
    result, work = connect_counted(bare, node('b'), lambda: False)
    assert result == 'r' and work.tolist() == [0, 0]


def test_stop_latch_keeps_the_first_reason_and_stops_polling():
    answers = iter([None, None, 'timeout', 'canceled'])
    polled = []

    def should_stop():
        polled.append(1)
        return next(answers)

    stop = StopLatch(should_stop)
    assert not stop.is_set() and not stop.poll() and not stop.poll()
    assert stop.poll() and stop.reason == 'timeout'
    assert stop.poll() and stop.is_set() and stop.reason == 'timeout' and len(polled) == 3


def test_inline_searches_run_on_the_calling_thread_and_poll_the_latch():
    calls = []
    stop = StopLatch(never)
    with local_searches(Double(calls), None, [], stop) as searches:
        assert type(searches) is LocalSearches
        result, work = searches.connect(1, node('a'))
    assert result == ('parent', 'a') and work.tolist() == [1, 10] and calls == ['a']
    stop = StopLatch(lambda: 'canceled')
    result, _ = LocalSearches(Double(calls), stop).connect(2, node('b'))
    assert result is None and stop.reason == 'canceled'


def test_a_node_searched_ahead_is_not_searched_again():
    calls = []
    planners = [Double(calls), Double(calls)]
    heap = open_list('b', 'c', 'd')
    with local_searches(planners[0], planners[1:], heap, StopLatch(never)) as searches:
        assert isinstance(searches, LookAhead)
        # 'a' was popped: while it is searched, the idle worker takes the best open node
        result, work = searches.connect(99, node('a'))
        assert result == ('parent', 'a') and work.tolist() == [1, 10]
        _, key, b = heapq.heappop(heap)
        result, work = searches.connect(key, b)
    assert result == ('parent', 'b') and work.tolist() == [1, 10]
    # 'c' and 'd' may have been searched ahead meanwhile, but nothing twice
    assert sorted(calls[:2]) == ['a', 'b'] and len(calls) == len(set(calls))


def test_once_stopped_no_search_starts_ahead_and_running_ones_are_asked_to_stop():
    calls = []
    stop = StopLatch(lambda: 'timeout')
    assert stop.poll()
    with LookAhead([Double(calls), Double(calls)], open_list('b', 'c'), stop) as searches:
        result, _ = searches.connect(1, node('a'))
    assert result is None and calls == ['a']


def test_close_abandons_the_searches_still_running_ahead():
    calls = []
    slow = [Double(calls, hold={'b'}), Double(calls, hold={'b'})]
    heap = open_list('b')
    searches = LookAhead(slow, heap, StopLatch(never))
    result, _ = searches.connect(1, node('a'))
    assert result == ('parent', 'a')
    t0 = time.monotonic()
    while 'b' not in calls and time.monotonic() - t0 < 10.0:
        time.sleep(0.005)
    assert 'b' in calls                      # 'b' is being searched ahead, nobody waits for it
    t0 = time.monotonic()
    searches.close()
    assert time.monotonic() - t0 < 5.0
    assert [sg for p in slow for sg in p.stopped] == ['b']
