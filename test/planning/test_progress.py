"""Progress reports, cancel and deadline of one plan (:mod:`rover_kinoplan.planning.progress`),
on a fake clock."""

from types import SimpleNamespace

import numpy as np
import pytest

from rover_kinoplan.planning.progress import REPORT_PERIOD_S, PlanProgress

KEYS = {'elapsed_s', 'subgoals_processed', 'subgoals_not_reached', 'best_cost_to_go_m'}


class Clock:
    def __init__(self, t=100.0):
        self.t = t

    def __call__(self):
        return self.t


def node(pose=None):
    """A processed high-level node: reached at ``pose``, or not reached (None)."""
    return SimpleNamespace(result=None if pose is None else SimpleNamespace(
        pose=np.asarray(pose, float)))


def make(clock, **kw):
    # cost-to-go of a pose: its |x| (a stand-in for the Reeds–Shepp length to the goal)
    return PlanProgress(clock.t, 2.0, lambda pose: abs(float(pose[0])), 9.0, clock=clock, **kw)


def test_timeout_from_t0_plus_the_time_limit():
    clock = Clock()
    watch = make(clock)
    assert watch.should_stop() is None
    clock.t = 101.999
    assert watch.should_stop() is None
    clock.t = 102.0
    assert watch.should_stop() == 'timeout'
    clock.t = 500.0
    assert watch.should_stop() == 'timeout'


def test_cancel_is_polled_every_time_and_wins_over_the_deadline():
    clock, asked = Clock(), []
    watch = make(clock, cancel=lambda: asked.append(clock.t) or len(asked) >= 3)
    assert watch.should_stop() is None and watch.should_stop() is None
    assert watch.should_stop() == 'canceled'
    clock.t = 150.0
    assert watch.should_stop() == 'canceled' and len(asked) == 4


def test_polling_reports_once_a_period_has_passed():
    clock, seen = Clock(), []
    watch = make(clock, progress=seen.append)
    assert REPORT_PERIOD_S <= 0.5            # the facade promises >= 2 Hz
    for t in (100.1, 100.3, 100.4999):
        clock.t = t
        watch.should_stop()
    assert seen == []
    clock.t = 100.5
    watch.should_stop()
    assert len(seen) == 1 and set(seen[0]) == KEYS
    assert seen[0]['elapsed_s'] == pytest.approx(0.5)
    clock.t = 100.9
    watch.should_stop()
    assert len(seen) == 1                    # the period restarts at each report
    clock.t = 101.0
    watch.should_stop()
    assert len(seen) == 2
    # an explicit report (the facade's last one) also restarts it
    clock.t = 101.2
    watch.report()
    clock.t = 101.6
    watch.should_stop()
    assert [s['elapsed_s'] for s in seen] == pytest.approx([0.5, 1.0, 1.2])
    # reports are made while polling even past the deadline
    clock.t = 103.0
    assert watch.should_stop() == 'timeout' and len(seen) == 4


def test_counters_of_processed_nodes_and_best_cost_to_go():
    clock, seen = Clock(), []
    watch = make(clock, progress=seen.append)
    for n in (node((5.0, 0.0, 0.0)), node(), node((12.0, 1.0, 0.0)), node((-3.0, 0.0, 1.0))):
        watch.on_processed(n)
    assert (watch.processed, watch.unreached, watch.best_cost_to_go) == (4, 1, 3.0)
    watch.report(100.25)
    assert seen == [{'elapsed_s': 0.25, 'subgoals_processed': 4, 'subgoals_not_reached': 1,
                     'best_cost_to_go_m': 3.0}]
    # the start's estimate stays the best until a reached node beats it
    fresh = make(clock)
    fresh.on_processed(node((11.0, 0.0, 0.0)))
    assert fresh.best_cost_to_go == 9.0


def test_without_callbacks_nothing_is_called():
    clock = Clock()
    watch = make(clock)
    clock.t = 101.0
    assert watch.should_stop() is None
    watch.report()
    assert watch.info(101.0)['elapsed_s'] == pytest.approx(1.0)
