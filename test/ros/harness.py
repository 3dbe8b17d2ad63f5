"""Test harness: the node and a client in one private rclpy context, each spun in a thread."""

from __future__ import annotations

import itertools
import math
import os
import threading
import time

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import OccupancyGrid, Path
from nav_msgs.srv import GetPlan
from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from rover_kinoplan.ros.conversions import status_values
from rover_kinoplan.ros.node import PlannerNode
from rover_kinoplan.ros.spinning import Spinner

NS = '/rover_kinoplan'
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
VOLATILE = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
_stamps = itertools.count(1000)


def pose(x, y, theta=0.0, frame='map', quat=None, stamp=None) -> PoseStamped:
    """A PoseStamped in ``frame`` with a yaw quaternion (or ``quat`` = (x, y, z, w) as given)."""
    p = PoseStamped()
    p.header.frame_id = frame
    if stamp is not None:
        p.header.stamp.sec, p.header.stamp.nanosec = stamp
    p.pose.position.x, p.pose.position.y = float(x), float(y)
    q = quat if quat is not None else (0.0, 0.0, math.sin(theta / 2), math.cos(theta / 2))
    o = p.pose.orientation
    o.x, o.y, o.z, o.w = (float(v) for v in q)
    return p


def request(start, goal, tolerance=0.0) -> GetPlan.Request:
    """A GetPlan request; the goal gets a unique stamp (unless set) for correlation."""
    r = GetPlan.Request()
    r.start, r.goal, r.tolerance = start, goal, float(tolerance)
    if r.goal.header.stamp.sec == 0 and r.goal.header.stamp.nanosec == 0:
        r.goal.header.stamp.sec = next(_stamps)
    return r


def flat_cloud_arrays(n=61, r=0.1, z=0.0):
    """(elevation, resolution) of a flat n x n terrain."""
    return np.full((n, n), z, dtype=np.float64), r


class SpunNode:
    """A node in its own context, spun by a single-threaded executor in a daemon thread, as
    if it ran in another process (publishers and clients of the tests).

    :param domain_id: ROS domain
    :param name: node name
    """

    def __init__(self, domain_id: int, name: str):
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain_id)
        self.node = rclpy.create_node(name, context=self.ctx)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.spinner = Spinner(self.ex)

    def start(self) -> None:
        """Start spinning (after the subclass created its entities)."""
        self.spinner.start()

    def close(self):
        self.spinner.stop()        # before the node is destroyed
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


class Harness:
    """A running node plus a client; call :meth:`close` (or use as a context manager)."""

    def __init__(self, domain_id: int, overrides: dict | None = None, planner_factory=None,
                 threads: int = 6):
        self.node = self.client = self.executor = self.cexec = None
        self._spinners = []
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain_id)
        try:
            self._start(overrides, planner_factory, threads)
        except BaseException:
            # a failed start (a wait that timed out under load, ...) must not leave a node
            # spinning on the domain, where it would answer the next tests
            self.close()
            raise

    def _start(self, overrides, planner_factory, threads):
        ov = [Parameter(k, value=v) for k, v in (overrides or {}).items()]
        self.node = PlannerNode(context=self.ctx, parameter_overrides=ov,
                                planner_factory=planner_factory)
        self.executor = MultiThreadedExecutor(num_threads=threads, context=self.ctx)
        self.executor.add_node(self.node)
        self.client = rclpy.create_node('test_client', context=self.ctx)
        self.cexec = SingleThreadedExecutor(context=self.ctx)
        self.cexec.add_node(self.client)
        self._spinners = [Spinner(self.executor, 'node spin'), Spinner(self.cexec, 'client spin')]
        self._lock = threading.Lock()
        self.got = {k: [] for k in ('plan_result', 'progress', 'diagnostics', 'plan',
                                    'wheel_trajectory', 'wheel_effort_trajectory',
                                    'search_tree')}
        c = self.client
        c.create_subscription(DiagnosticStatus, f'{NS}/plan_result', self._keep('plan_result'),
                              VOLATILE)
        c.create_subscription(DiagnosticStatus, f'{NS}/progress', self._keep('progress'),
                              VOLATILE)
        c.create_subscription(DiagnosticArray, '/diagnostics', self._keep('diagnostics'),
                              VOLATILE)
        c.create_subscription(Path, f'{NS}/plan', self._keep('plan'), LATCHED)
        # the trajectory topics are volatile (a late subscriber never gets an old one)
        for k in ('wheel_trajectory', 'wheel_effort_trajectory'):
            c.create_subscription(JointTrajectory, f'{NS}/{k}', self._keep(k), VOLATILE)
        c.create_subscription(MarkerArray, f'{NS}/search_tree', self._keep('search_tree'),
                              LATCHED)
        self.terrain_pub = c.create_publisher(PointCloud2, f'{NS}/terrain', LATCHED)
        self.trav_pub = c.create_publisher(OccupancyGrid, f'{NS}/traversability', LATCHED)
        self.plan_cli = c.create_client(GetPlan, f'{NS}/get_plan')
        self.cancel_cli = c.create_client(Trigger, f'{NS}/cancel')
        self.execute_cli = c.create_client(Trigger, f'{NS}/execute')
        for s in self._spinners:
            s.start()
        assert self.plan_cli.wait_for_service(timeout_sec=20.0), 'get_plan never appeared'
        assert self.cancel_cli.wait_for_service(timeout_sec=20.0), 'cancel never appeared'
        assert self.execute_cli.wait_for_service(timeout_sec=20.0), 'execute never appeared'
        # volatile outputs published before discovery completes would be lost
        pubs = self.node._pubs
        self.wait_for(lambda: all(p.get_subscription_count() > 0 for p in pubs.values()) and
                      self.terrain_pub.get_subscription_count() > 0 and
                      self.trav_pub.get_subscription_count() > 0, 20.0, 'topic discovery')

    def _keep(self, key):
        def cb(msg):
            with self._lock:
                self.got[key].append(msg)
        return cb

    def messages(self, key):
        """Copy of the messages received on one output."""
        with self._lock:
            return list(self.got[key])

    def clear(self, key):
        with self._lock:
            self.got[key].clear()

    def wait_for(self, pred, timeout=30.0, what='condition', poll=0.02):
        """Poll ``pred()`` every ``poll`` s until truthy; return its value."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            v = pred()
            if v:
                return v
            time.sleep(poll)
        raise AssertionError(f'timed out after {timeout} s waiting for {what}')

    def call_async(self, req):
        return self.plan_cli.call_async(req)

    def result_for(self, req, timeout=60.0) -> dict:
        """The ~/plan_result values published for ``req`` (matched by its goal stamp)."""
        key = f'{req.goal.header.stamp.sec}.{req.goal.header.stamp.nanosec:09d}'

        def find():
            for m in self.messages('plan_result'):
                v = status_values(m)
                if v.get('goal_stamp') == key:
                    v['message'], v['level'] = m.message, m.level
                    return v
            return None
        return self.wait_for(find, timeout, f'plan_result of {key}')

    def plan(self, req, timeout=120.0):
        """Call ~/get_plan and wait; return (response, plan_result values)."""
        fut = self.call_async(req)
        self.wait_for(fut.done, timeout, 'get_plan response')
        return fut.result(), self.result_for(req, timeout=10.0)

    def cancel(self, timeout=10.0):
        fut = self.cancel_cli.call_async(Trigger.Request())
        self.wait_for(fut.done, timeout, 'cancel response')
        return fut.result()

    def execute(self, timeout=10.0):
        """Call ~/execute and wait; return the Trigger response."""
        fut = self.execute_cli.call_async(Trigger.Request())
        self.wait_for(fut.done, timeout, 'execute response')
        return fut.result()

    def send_terrain(self, msg, timeout=60.0) -> bool:
        """Publish a terrain cloud and wait until the node accepted or rejected it."""
        c = self.node.terrain.counters
        before = c.accepted + c.rejected
        acc = c.accepted
        self.terrain_pub.publish(msg)
        self.wait_for(lambda: c.accepted + c.rejected > before, timeout, 'terrain ingest')
        return c.accepted > acc

    def send_traversability(self, msg, timeout=30.0) -> bool:
        c = self.node.terrain.counters
        before, acc = c.accepted + c.rejected, c.accepted
        self.trav_pub.publish(msg)
        self.wait_for(lambda: c.accepted + c.rejected > before, timeout, 'traversability')
        return c.accepted > acc

    def close(self):
        """Stop everything that was started; each step runs even when an earlier one failed
        (the first error is raised at the end), so the node never outlives the test."""
        steps = []
        if self.node is not None:
            steps.append(lambda: self.node.stop_planning(timeout=10.0))
        # the spin threads leave before the nodes are destroyed
        steps += [s.stop for s in self._spinners]
        if not self._spinners and self.executor is not None:    # a start failed early
            steps.append(lambda: self.executor.shutdown(timeout_sec=5.0))
        for n in (self.client, self.node):
            if n is not None:
                steps.append(n.destroy_node)
        steps.append(lambda: rclpy.try_shutdown(context=self.ctx))
        error = None
        for step in steps:
            try:
                step()
            except Exception as exc:
                error = error or exc
        if error is not None:
            raise error

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def rss_mb() -> float:
    """Current resident set size of this process [MB] (Linux /proc)."""
    with open(f'/proc/{os.getpid()}/statm') as f:
        return int(f.read().split()[1]) * os.sysconf('SC_PAGE_SIZE') / 1e6


class SlowPlanner:
    """Test double for timing only (BUSY, cancel, SIGINT): 'plans' until cancelled.

    It reports progress every 0.1 s like the real facade and returns CANCELED when the cancel
    callable fires, else TIMEOUT after ``hold`` seconds.
    """

    def __init__(self, terrain, config, hold=20.0):
        self.hold = hold

    def plan(self, start, goal, *, cancel=None, progress=None, **kw):
        from rover_kinoplan.types import PlannerStatus, PlanResult
        t0 = time.monotonic()
        n = 0
        while time.monotonic() - t0 < self.hold:
            if cancel is not None and cancel():
                return PlanResult(PlannerStatus.CANCELED, 'cancelled on request', goal=goal)
            if progress is not None:
                progress({'elapsed_s': time.monotonic() - t0, 'subgoals_processed': n,
                          'subgoals_not_reached': 0, 'best_cost_to_go_m': 1.0})
            n += 1
            time.sleep(0.1)
        return PlanResult(PlannerStatus.TIMEOUT, f'time limit of {self.hold} s reached',
                          goal=goal)


class Spy:
    """Planner factory wrapping the real planner: records every ``plan`` call, and raises an
    internal error for goals at x == ``boom_x`` (the injected-exception case)."""

    def __init__(self, boom_x=-999.0):
        self.calls = []
        self.boom_x = boom_x
        self.built = 0

    def __call__(self, terrain, config):
        from rover_kinoplan.ros.node import default_planner_factory
        real = default_planner_factory(terrain, config)
        self.built += 1
        spy = self

        class Wrapped:
            def plan(self, start, goal, **kw):
                spy.calls.append({'start': start, 'goal': goal, 'terrain': terrain, **kw})
                if goal.x == spy.boom_x:
                    raise RuntimeError('injected failure inside the planner')
                return real.plan(start, goal, **kw)

            def __getattr__(self, name):        # validate, relax_goal, ... of the real one
                return getattr(real, name)
        return Wrapped()
