"""Issue 15 item 11: no ~/get_plan answer is lost in bursts of parallel requests from freshly
started clients that also subscribe to ~/plan_result and /diagnostics.

The cause is a Fast DDS discovery race (``rover_kinoplan/ros/answers.py``): an answer sent
while the client's response reader is still matching is dropped silently.  The node repeats
answers while a response reader is new; these tests check that no answer is lost and that the
repeats happen only then.  Before the fix, ``python -m test.ros.bursts`` lost 4 of 200 answers
in one of three runs with two CPU burners beside it (none without load), so the burst test
alone cannot show the bug on every run; the repeater tests below pin the mechanism.
"""

import threading
import time

import numpy as np
import pytest

from test.ros.bursts import run_bursts, start_slow_node
from test.ros.harness import Harness, SlowPlanner, pose, request
from rover_kinoplan.ros import answers
from rover_kinoplan.ros import conversions as cv

pytestmark = pytest.mark.timeout(900)


def _stop(proc, grace=20.0):
    """SIGINT-free stop of the slow node: SIGTERM (its clean path), kill after ``grace``."""
    import subprocess
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=grace)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=30.0)


def test_ten_bursts_of_20_parallel_requests_from_4_fresh_clients_lose_no_answer(
        domain_id, tmp_path):
    log = tmp_path / 'node.log'
    proc = start_slow_node(domain_id, log)
    try:
        r = run_bursts(domain_id, bursts=10, clients=4, per_client=5,
                       alive=lambda: proc.poll() is None)
    finally:
        _stop(proc)
    print(f'\n{len(r["lost"])} of {r["sent"]} answers lost, {r["repeated"]} repeated')
    assert r['sent'] == 200
    assert r['lost'] == [], (r, log.read_text()[-3000:])
    # every burst had fresh clients: the node repeated answers to them
    assert r['repeated'] > 0, r


class FakeService:
    """Records ``send_response`` calls like an rclpy service would make them."""

    def __init__(self):
        self.sent = []
        self.lock = threading.Lock()

    def send_response(self, response, header):
        with self.lock:
            self.sent.append((response, header))


class Clock:
    def __init__(self):
        self.t = 1000.0

    def __call__(self):
        return self.t


def _wait(pred, timeout=10.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(0.01)
    return False


def test_repeater_repeats_answers_while_a_reader_is_new(monkeypatch):
    monkeypatch.setattr(answers, 'REPEAT_DELAYS_S', (0.0, 0.0))
    srv, clock, readers, writers = FakeService(), Clock(), [b'a'], [b'A']
    rep = answers.AnswerRepeater(srv, lambda: (list(readers), list(writers)),
                                 lambda t: None, clock=clock)
    try:
        srv.send_response('r1', 'h1')                 # the executor's call, now wrapped
        assert _wait(lambda: len(srv.sent) == 3), srv.sent
        assert srv.sent == [('r1', 'h1')] * 3 and rep.repeated == 2
        # the same reader, older than the window: answered once
        clock.t += answers.NEW_CLIENT_WINDOW_S + 1.0
        srv.send_response('r2', 'h2')
        time.sleep(0.2)
        assert srv.sent[3:] == [('r2', 'h2')], srv.sent
        # a new client appears: repeats again
        readers.append(b'b')
        writers.append(b'B')
        srv.send_response('r3', 'h3')
        assert _wait(lambda: len(srv.sent) == 7), srv.sent
        assert srv.sent[4:] == [('r3', 'h3')] * 3
        # all old again, but a request writer without a known response reader: a client
        # whose reader is not discovered yet
        clock.t += answers.NEW_CLIENT_WINDOW_S + 1.0
        srv.send_response('r4', 'h4')
        time.sleep(0.2)
        assert srv.sent[7:] == [('r4', 'h4')], srv.sent
        writers.append(b'C')
        clock.t += answers.NEW_CLIENT_WINDOW_S + 1.0    # C counts as new only by the count
        rep._first_seen[b'C'] = clock.t - 2 * answers.NEW_CLIENT_WINDOW_S
        srv.send_response('r5', 'h5')
        assert _wait(lambda: len(srv.sent) == 11), srv.sent
        assert srv.sent[8:] == [('r5', 'h5')] * 3
    finally:
        rep.close()


def test_repeater_close_drops_pending_repeats_and_a_failed_graph_query_repeats(monkeypatch):
    monkeypatch.setattr(answers, 'REPEAT_DELAYS_S', (30.0,))
    srv, errors = FakeService(), []

    def broken():
        raise RuntimeError('graph gone')
    rep = answers.AnswerRepeater(srv, broken, errors.append)
    srv.send_response('r', 'h')
    assert srv.sent == [('r', 'h')] and errors and 'graph gone' in errors[0]
    rep.close()
    assert not rep._thread.is_alive()
    assert srv.sent == [('r', 'h')] and rep.repeated == 0


def test_node_repeats_only_for_new_clients(domain_id, monkeypatch):
    # the harness's client exists from the start; once it is older than the window, its
    # answers are sent once
    monkeypatch.setattr(answers, 'NEW_CLIENT_WINDOW_S', 1.0)
    monkeypatch.setattr(answers, 'REPEAT_DELAYS_S', (0.2,))
    with Harness(domain_id, overrides={'node.default_scenario': ''},
                 planner_factory=SlowPlanner) as h:
        assert h.send_terrain(cv.grid_to_cloud(np.zeros((31, 31)), 0.2))
        rep = h.node._answers
        bad = request(pose(1.5, 3.0, frame='odom'), pose(3.5, 3.0))
        resp, res = h.plan(bad, timeout=60.0)
        assert res['error_code'] == 202 and not resp.plan.poses
        h.wait_for(lambda: rep.repeated >= 1, 30.0, 'the repeat to a new client')
        time.sleep(answers.NEW_CLIENT_WINDOW_S + 0.5)   # the stimulus: the client ages
        sent, scheduled = rep.sent, rep.scheduled
        resp, res = h.plan(request(pose(1.5, 3.0, frame='odom'), pose(3.5, 3.0)),
                           timeout=60.0)
        assert res['error_code'] == 202
        h.wait_for(lambda: rep.sent > sent, 30.0, 'the answer counted')
        assert rep.scheduled == scheduled, 'an answer to an old client was repeated'
