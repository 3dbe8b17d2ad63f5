"""Concurrency with a slow planner double (timing only): BUSY answers, cancel, progress rate,
terrain ingest while a plan blocks its thread, diagnostics."""

import time

import numpy as np
from std_srvs.srv import Trigger
import pytest

from test.ros.harness import Harness, SlowPlanner, pose, request
from rover_kinoplan.ros import conversions as cv

pytestmark = pytest.mark.timeout(120)


@pytest.fixture(scope='module')
def h(domain_id):
    with Harness(domain_id, overrides={'node.default_scenario': '', 'node.progress_rate': 4.0},
                 planner_factory=SlowPlanner) as harness:
        assert harness.send_terrain(cv.grid_to_cloud(np.zeros((31, 31)), 0.2))
        yield harness


def _start_slow(h):
    req = request(pose(1.5, 3.0), pose(3.5, 3.0))
    fut = h.call_async(req)
    h.wait_for(lambda: h.node.diagnostics_values()['busy'], 10.0, 'plan running')
    return req, fut


def test_concurrent_requests_answered_busy_at_once_then_cancel(h):
    req, fut = _start_slow(h)
    busy_before = h.node.diagnostics_values()['busy_count']
    others = [request(pose(1.5, 3.0), pose(3.5, 3.0 + 0.1 * k)) for k in range(5)]
    t0 = time.monotonic()
    futs = [h.call_async(r) for r in others]
    h.wait_for(lambda: all(f.done() for f in futs), 10.0, 'BUSY answers')
    assert time.monotonic() - t0 < 5.0               # answered, not queued behind the plan
    for r, f in zip(others, futs):
        res = h.result_for(r)
        assert res['error_code'] == 252 and 'busy' in res['message']
        assert not f.result().plan.poses
    assert not fut.done()                            # the first plan still runs
    assert h.node.diagnostics_values()['busy_count'] == busy_before + 5
    ans = h.cancel()
    assert ans.success and 'cancelling request' in ans.message
    h.wait_for(fut.done, 10.0, 'cancelled answer')
    res = h.result_for(req)
    assert res['error_code'] == 253 and not fut.result().plan.poses
    again = h.cancel()
    assert not again.success and again.message == 'no plan is running'


def test_progress_at_least_1hz_while_planning(h):
    h.clear('progress')
    req, fut = _start_slow(h)
    time.sleep(2.5)
    h.cancel()
    h.wait_for(fut.done, 10.0, 'answer')
    msgs = [cv.status_values(m) for m in h.messages('progress')]
    rid = h.result_for(req)['request_id']
    mine = [m for m in msgs if m['request_id'] == rid]
    assert len(mine) >= 2.5 * 1.0                    # >= 1 Hz (configured 4 Hz)
    el = [m['elapsed_s'] for m in mine]
    assert el == sorted(el) and el[-1] >= 1.5
    assert mine[-1]['subgoals_processed'] >= 5
    assert all(m.name == 'rover_kinoplan: progress' for m in h.messages('progress'))


def test_terrain_accepted_while_a_plan_blocks(h):
    req, fut = _start_slow(h)
    t0 = time.monotonic()
    assert h.send_terrain(cv.grid_to_cloud(np.full((31, 31), 0.2), 0.2, stamp=(50, 0)),
                          timeout=15.0)
    assert time.monotonic() - t0 < 15.0 and not fut.done()
    assert h.node.terrain.current().stamp == '50.000000000'
    h.cancel()
    h.wait_for(fut.done, 10.0, 'answer')
    # the cancelled plan reports the terrain it started with
    assert h.result_for(req)['terrain_stamp'] != '50.000000000'


def test_diagnostics_published_about_1hz(h):
    h.clear('diagnostics')
    time.sleep(3.2)
    msgs = h.messages('diagnostics')
    assert 2 <= len(msgs) <= 5
    v = cv.status_values(msgs[-1].status[0])
    for key in ('terrain_age_s', 'last_error_code', 'busy_count', 'rejected_maps',
                'terrain_source'):
        assert key in v
    assert v['terrain_source'] == 'cloud' and v['terrain_age_s'] >= 0


def test_burst_of_60_requests_all_answered(h):
    # more than the default service queue depth (10) arrive at once: none may be dropped
    req, fut = _start_slow(h)
    burst = [request(pose(1.5, 3.0), pose(3.5, 2.0 + 0.01 * k)) for k in range(60)]
    futs = [h.call_async(r) for r in burst]
    h.wait_for(lambda: all(f.done() for f in futs), 30.0, 'all 60 answers')
    assert all(h.result_for(r)['error_code'] == 252 for r in burst)
    h.cancel()
    h.wait_for(fut.done, 10.0, 'answer')


class SlowSetupPlanner(SlowPlanner):
    """SlowPlanner whose construction (the planner set-up on a new terrain) takes 1 s."""

    def __init__(self, terrain, config):
        time.sleep(1.0)
        super().__init__(terrain, config)


@pytest.mark.parametrize('setup', ['instant', 'slow set-up'])
def test_cancel_sent_right_after_the_request_cancels_it(h, setup):
    # issue 15 item 12: no sleep between the request and the cancel; the request counts as
    # running from its callback on (before the terrain snapshot and the planner set-up)
    if setup == 'slow set-up':
        h.node._factory = SlowSetupPlanner
    try:
        for k in range(5):
            if setup == 'slow set-up':     # a new terrain: the planner is set up again
                assert h.send_terrain(cv.grid_to_cloud(np.zeros((31, 31)), 0.2,
                                                       stamp=(60 + k, 0)))
            req = request(pose(1.5, 3.0), pose(3.5, 3.0))
            fut = h.call_async(req)
            # the two services' requests are not ordered with each other (each has its own
            # reader): a cancel sent at once can be served before the plan's callback and is
            # then rightly "no plan is running" (seen once in CI, the 5th of 5). So the cancel
            # goes out the moment the callback has begun, without a sleep
            h.wait_for(lambda: h.node.diagnostics_values()['busy'], 20.0, 'plan callback',
                       poll=0.001)
            cancel = h.cancel_cli.call_async(Trigger.Request())
            h.wait_for(cancel.done, 20.0, 'cancel answer')
            h.wait_for(fut.done, 20.0, 'plan answer')
            res = h.result_for(req)
            assert cancel.result().success, (k, cancel.result().message)
            assert f"cancelling request {res['request_id']}" == cancel.result().message
            assert res['error_code'] == 253, (k, res)
            assert not fut.result().plan.poses
    finally:
        h.node._factory = SlowPlanner


def test_bad_request_answered_while_a_large_cloud_is_ingested(h, monkeypatch):
    # issue 15 item 13: the terrain build of a large cloud (seconds) must not hold up a
    # request that needs no terrain. Its long step, the sphere-envelope check (a numba loop),
    # is wrapped to mark its start and end: the request is sent once it runs
    import threading

    from rover_kinoplan.terrain import spheres
    started, ended = threading.Event(), threading.Event()
    times = {}
    real_gap = spheres.envelope_gap

    def gap(*a, **kw):
        times['start'] = time.monotonic()
        started.set()
        try:
            return real_gap(*a, **kw)
        finally:
            times['end'] = time.monotonic()
            ended.set()
    monkeypatch.setattr(spheres, 'envelope_gap', gap)
    n = 600
    z = 0.05 * np.sin(0.1 * np.arange(n))[:, None] * np.cos(0.07 * np.arange(n))[None, :]
    c = h.node.terrain.counters
    before = c.accepted + c.rejected
    try:
        h.terrain_pub.publish(cv.grid_to_cloud(z, 0.1, stamp=(70, 0)))
        h.wait_for(started.is_set, 60.0, 'the terrain build')
        # five bad requests one after the other: a GIL held by the build would let at most
        # one through when it ends, the test thread and the node both being frozen until then
        lat, results = [], []
        for k in range(5):
            bad = request(pose(1.5, 3.0, frame='odom'), pose(3.5, 3.0))
            t0 = time.monotonic()
            fut = h.call_async(bad)
            h.wait_for(fut.done, 120.0, 'answer to the bad request')
            lat.append(time.monotonic() - t0)
            results.append((bad, fut))
        answered_during_build = not ended.is_set()
        res = [h.result_for(b) for b, _ in results]
    finally:      # whatever happened: let the ingest finish before the next test
        h.wait_for(lambda: c.accepted + c.rejected > before, 120.0, 'terrain ingest end')
    print(f'\nbad requests answered in {", ".join(f"{1e3 * v:.1f}" for v in lat)} ms during '
          f'the envelope check of a 600 x 600 cloud ({times["end"] - times["start"]:.2f} s; '
          f'ingest {c.last_ingest_s:.2f} s)')
    for r, (_, fut) in zip(res, results):
        assert r['error_code'] == 202 and "'odom' differs" in r['message']
        assert not fut.result().plan.poses
    assert answered_during_build, 'the bad requests waited for the terrain build'
    assert h.node.terrain.current().stamp == '70.000000000'
