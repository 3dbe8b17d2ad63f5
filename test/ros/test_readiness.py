"""The node is ready when it says so (issue 15 item 9).

The installed ``planner_node`` is started with an EMPTY numba cache (a fresh temporary
``NUMBA_CACHE_DIR``), so it really compiles its kernels (30–60 s, more on a loaded machine):

- with ``node.precompile`` (default): ``/diagnostics`` says ``compiling kernels`` at level WARN
  while it compiles; a client's ``wait_for_service`` returns only after the node logged
  "planner kernels ready" (timestamps of the node's log line and of the return compared, no
  durations); the first request then succeeds and waited for no compile;
- with ``node.precompile:=false``: the service is there at once and the first request compiles
  the kernels before its planning clock starts, so a 10 s budget is not eaten by the compile
  (it used to answer 207 TIMEOUT): success, with the compile time in ``compile_time_s``.
"""

from __future__ import annotations

import re
import signal
import subprocess
import threading
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.srv import GetPlan

from rover_kinoplan.ros.conversions import status_values
from test.ros.harness import SpunNode, pose, request
from test.ros.test_blackbox import _env

pytestmark = pytest.mark.timeout(900)
NODE_STATUS = 'rover_kinoplan: node'
KERNELS_READY = re.compile(r'\[(\d+\.\d+)\] \[rover_kinoplan\]: planner kernels ready')


class Watcher(SpunNode):
    """Client in its own context: records /diagnostics and plan results with receipt times."""

    def __init__(self, domain_id):
        super().__init__(domain_id, 'readiness_client')
        self.lock = threading.Lock()
        self.diag: list[tuple[float, DiagnosticStatus]] = []
        self.results: list[DiagnosticStatus] = []
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 50)
        self.node.create_subscription(DiagnosticStatus, '/rover_kinoplan/plan_result',
                                      self._on_result, 50)
        self.cli = self.node.create_client(GetPlan, '/rover_kinoplan/get_plan')
        self.start()

    def _on_diag(self, msg):
        try:
            now = time.time()
            with self.lock:
                self.diag.extend((now, s) for s in msg.status if s.name == NODE_STATUS)
        except Exception:
            pass

    def _on_result(self, msg):
        try:
            with self.lock:
                self.results.append(msg)
        except Exception:
            pass

    def statuses(self):
        with self.lock:
            return list(self.diag)

    def wait(self, pred, timeout, what, proc):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            v = pred()
            if v:
                return v
            if proc.poll() is not None:
                raise AssertionError(f'node exited ({proc.returncode}) waiting for {what}')
            time.sleep(0.05)
        raise AssertionError(f'timed out after {timeout} s waiting for {what}')

    def plan(self, req, proc, timeout=300.0) -> dict:
        """Call get_plan; return the plan_result values of this request (plus ``poses``)."""
        fut = self.cli.call_async(req)
        self.wait(fut.done, timeout, 'get_plan answer', proc)
        key = f'{req.goal.header.stamp.sec}.{req.goal.header.stamp.nanosec:09d}'

        def find():
            with self.lock:
                for m in self.results:
                    v = status_values(m)
                    if v.get('goal_stamp') == key:
                        v['message'] = m.message
                        return v
            return None
        v = self.wait(find, 30.0, f'plan_result {key}', proc)
        v['poses'] = len(fut.result().plan.poses)
        return v

def _start(installed_prefix, domain_id, tmp_path, scenario, *extra):
    env = _env(installed_prefix, domain_id)
    cache = tmp_path / 'numba_cache'
    cache.mkdir()
    env['NUMBA_CACHE_DIR'] = str(cache)            # empty: a real cold compile
    log = open(tmp_path / 'node.log', 'w')
    proc = subprocess.Popen(
        [str(installed_prefix['planner_node']), '--ros-args',
         '-p', f'node.default_scenario:={scenario}', '-p', 'planner.time_limit:=10.0',
         '-p', 'node.diagnostics_period:=0.5', *extra],
        env=env, stdout=log, stderr=subprocess.STDOUT, text=True)
    return proc, log


def _stop(proc, log):
    try:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(timeout=60.0)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=30.0)
    finally:
        log.close()


def _straight(tiny_scenario):
    return request(pose(2.0, 3.0), pose(5.0, 3.0))


def test_get_plan_is_advertised_only_after_the_cold_compile(installed_prefix, domain_id,
                                                            tmp_path, tiny_scenario):
    proc, log = _start(installed_prefix, domain_id, tmp_path, str(tiny_scenario))
    w = None
    try:
        w = Watcher(domain_id)
        # (a) while compiling, /diagnostics says so (WARN) and no get_plan is advertised
        first = w.wait(lambda: w.statuses(), 300.0, 'first /diagnostics', proc)[0][1]
        assert first.level == DiagnosticStatus.WARN, first
        assert 'compiling' in first.message, first.message
        v = status_values(first)
        assert v['kernels'] == 'compiling' and v['get_plan_advertised'] is False, v
        # (b) the idiomatic client wait returns only once the kernels are ready
        assert w.cli.wait_for_service(timeout_sec=600.0), 'get_plan never advertised'
        returned = time.time()
        assert proc.poll() is None
        text = (tmp_path / 'node.log').read_text()
        m = KERNELS_READY.search(text)
        assert m, f'no "planner kernels ready" before get_plan appeared:\n{text}'
        assert float(m.group(1)) <= returned, (m.group(0), returned)
        compiling = [s for t, s in w.statuses() if t <= returned and 'compiling' in s.message]
        assert compiling, 'no "compiling" diagnostics before get_plan appeared'
        assert all(s.level == DiagnosticStatus.WARN for s in compiling)
        # after it: diagnostics say the kernels are ready (and how long they took)
        n = len(w.statuses())
        after = w.wait(lambda: [s for _, s in w.statuses()[n:]], 60.0, 'later diagnostics',
                       proc)[-1]
        v = status_values(after)
        assert v['kernels'] == 'ready' and v['get_plan_advertised'] is True, v
        assert v['compile_time_s'] > 0.0 and 'compiling' not in after.message
        # (c) the first request is served within its budget and waited for no compile
        res = w.plan(_straight(tiny_scenario), proc)
        assert res['error_code'] == 0, res
        assert res['poses'] > 0 and res['compile_time_s'] == 0.0, res
    finally:
        try:
            if w is not None:
                w.close()
        finally:
            _stop(proc, log)


def test_without_precompile_the_first_request_compiles_before_its_clock(
        installed_prefix, domain_id, tmp_path, tiny_scenario):
    proc, log = _start(installed_prefix, domain_id, tmp_path, str(tiny_scenario),
                       '-p', 'node.precompile:=false')
    w = None
    try:
        w = Watcher(domain_id)
        assert w.cli.wait_for_service(timeout_sec=300.0), 'get_plan never advertised'
        w.wait(lambda: w.statuses(), 60.0, '/diagnostics', proc)
        before = status_values(w.statuses()[-1][1])
        res = w.plan(_straight(tiny_scenario), proc, timeout=600.0)
        # the cold compile (longer than the 10 s budget) did not count as planning time
        assert res['error_code'] == 0, res
        assert res['compile_time_s'] > 0.0, res
        assert before['kernels'] == 'on first request', before
        res2 = w.plan(_straight(tiny_scenario), proc)
        assert res2['error_code'] == 0 and res2['compile_time_s'] == 0.0, res2
    finally:
        try:
            if w is not None:
                w.close()
        finally:
            _stop(proc, log)
