"""The GetPlan client of the demo and the benchmarks (:mod:`rover_kinoplan.ros.client`).

A stand-in node (real rclpy service, publishers and timer) checks two things. The client does
not call before the node's ``/diagnostics`` reach it. And an answer that never arrives is
replaced by the request's ``~/plan_result`` after the grace time, not waited for forever.
"""

import threading
import time

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.srv import GetPlan
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import MultiThreadedExecutor

from rover_kinoplan.errors import ErrorCode
from rover_kinoplan.ros import client
from rover_kinoplan.ros.conversions import node_diagnostics, plan_result_status
from rover_kinoplan.ros.spinning import Spinner
from rover_kinoplan.types import Pose2D

pytestmark = pytest.mark.timeout(120)


class Silent:
    """A node that publishes ``~/plan_result`` for each request and then never answers it."""

    def __init__(self, domain_id, diagnostics_after: float):
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain_id)
        self.node = rclpy.create_node('rover_kinoplan', context=self.ctx)
        self.release = threading.Event()
        self.requests = []
        self.t_first_diag = None
        group = ReentrantCallbackGroup()
        self.result_pub = self.node.create_publisher(DiagnosticStatus,
                                                     '/rover_kinoplan/plan_result', 50)
        self.diag_pub = self.node.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.node.create_service(GetPlan, '/rover_kinoplan/get_plan', self._serve,
                                 callback_group=group)
        self.t0 = time.monotonic()
        self.node.create_timer(0.2, self._diag, callback_group=group)
        self.diagnostics_after = diagnostics_after
        self.ex = MultiThreadedExecutor(num_threads=3, context=self.ctx)
        self.ex.add_node(self.node)
        self.spinner = Spinner(self.ex).start()

    def _diag(self):
        if time.monotonic() - self.t0 >= self.diagnostics_after:
            if self.t_first_diag is None:
                self.t_first_diag = time.monotonic()
            self.diag_pub.publish(node_diagnostics({'busy': False},
                                                   self.node.get_clock().now().to_msg()))

    def _serve(self, request, response):
        self.requests.append(time.monotonic())
        stamp = request.goal.header.stamp
        self.result_pub.publish(plan_result_status(
            int(ErrorCode.TIMEOUT), 'time limit reached', planning_time_s=0.5,
            goal_stamp=f'{stamp.sec}.{stamp.nanosec:09d}', status='TIMEOUT'))
        self.release.wait(60.0)           # the answer "is lost": it comes far too late
        return response

    def close(self):
        self.release.set()
        time.sleep(0.3)                   # the late answer is sent before the node goes
        self.spinner.stop()               # before the node is destroyed
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


def test_lost_answer_is_replaced_by_plan_result_after_grace(other_domain_id):
    server = Silent(other_domain_id, diagnostics_after=1.5)
    try:
        t0 = time.monotonic()
        res = client.request_plan(other_domain_id, Pose2D(0.0, 0.0, 0.0), Pose2D(1.0, 0.0, 0.0),
                                  60.0)
        took = time.monotonic() - t0
    finally:
        server.close()
    assert res['response'] is None
    assert res['result']['error_code'] == int(ErrorCode.TIMEOUT)
    assert res['result']['message'] == 'time limit reached'
    assert res['path'] is None and res['trajectory'] is None
    # the call waited for the first /diagnostics, then for the grace time (not for its 60 s
    # timeout, which would have raised NodeTimeout); no upper bound: a loaded machine may
    # take any time to deliver the plan_result
    assert len(server.requests) == 1 and server.requests[0] >= server.t_first_diag
    assert res['elapsed_s'] >= client.LOST_ANSWER_GRACE_S
    print(f'\nlost answer replaced after {res["elapsed_s"]:.1f} s ({took:.1f} s in all)')


def test_node_that_never_publishes_diagnostics_times_out(other_domain_id):
    server = Silent(other_domain_id, diagnostics_after=1e9)
    try:
        with pytest.raises(client.NodeTimeout, match='/diagnostics'):
            client.request_plan(other_domain_id, Pose2D(0.0, 0.0, 0.0), Pose2D(1.0, 0.0, 0.0),
                                3.0)
    finally:
        server.close()
    assert server.requests == []
