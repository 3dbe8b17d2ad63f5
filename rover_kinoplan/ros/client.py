"""A small GetPlan client for programs that drive the node from outside (demo, benchmarks).

It runs in a private rclpy context, calls ``~/get_plan`` once and collects what the node
publishes for that request: the ``~/plan_result`` values (matched by the goal stamp echoed in
``goal_stamp``), the latched ``~/plan`` and, after a success, the ``~/wheel_trajectory`` and
``~/wheel_effort_trajectory`` it asks for with ``~/execute`` (those topics are volatile: the
node publishes them only when asked, so this client subscribes before the call).

Before the first call it waits for a ``/diagnostics`` message of the node: that proves the
node's executor spins (its start-up warm-up is over) and that the node's writers have matched
this client's readers.  A client that only waits for ``service_is_ready`` sees the node's
endpoints before its own response reader and the node's response writer have matched, and
Fast DDS then drops a quick answer silently — the call would wait forever (issue 15 item 11;
the node repeats its answers to new clients to cover this, ``rover_kinoplan/ros/answers.py``).
Should the answer still be lost, the ``~/plan_result`` of the request and the latched outputs
stand in for it.  With ``node_pid`` the answer is taken only from the node the caller started
(its ``pid`` on /diagnostics), never from another node left running on the same domain.
"""

from __future__ import annotations

import contextlib
import math
import os
import pathlib
import sys
import threading
import time
from typing import Callable

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Path
from nav_msgs.srv import GetPlan
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from std_srvs.srv import Trigger

from rover_kinoplan.ros.conversions import NODE_NAME, status_values
from rover_kinoplan.ros.spinning import Spinner

NS = '/rover_kinoplan'
_LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: how long after the request's ~/plan_result the service answer may still arrive [s]
LOST_ANSWER_GRACE_S = 5.0


def prefix_env(prefix: pathlib.Path, domain_id: int) -> dict:
    """Environment of the node process: the install prefix on every search path.

    :param prefix: pip/colcon install prefix
    :param domain_id: ROS_DOMAIN_ID shared by node and client
    """
    env = dict(os.environ)
    site = prefix / 'lib' / f'python{sys.version_info.major}.{sys.version_info.minor}' / \
        'site-packages'
    env['PATH'] = os.pathsep.join([str(prefix / 'bin'), str(pathlib.Path(sys.executable).parent),
                                   env.get('PATH', '')])
    env['PYTHONPATH'] = os.pathsep.join([str(site), env.get('PYTHONPATH', '')]).rstrip(os.pathsep)
    env['AMENT_PREFIX_PATH'] = str(prefix)
    env['ROS_DOMAIN_ID'] = str(domain_id)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    env.pop('ROS_LOCALHOST_ONLY', None)     # deprecated; it disables the variable above
    return env


class NodeTimeout(RuntimeError):
    """The node did not answer in time (or its process died)."""


class WrongNode(RuntimeError):
    """Another ``rover_kinoplan`` node is on the domain, not (only) the one the caller started:
    its answers would be taken for the caller's own."""


def _check_own_node(statuses: list, node_pid: int, domain_id: int) -> bool:
    """Whether the node with ``node_pid`` has been heard; WrongNode on any other one.

    :param statuses: the ``rover_kinoplan: node`` statuses received on /diagnostics
    """
    pids = {status_values(s).get('pid') for s in list(statuses)}
    foreign = sorted(str(p) for p in pids - {node_pid})
    if foreign:
        raise WrongNode(f'another {NS[1:]} node (pid {", ".join(foreign)}) runs on '
                        f'ROS_DOMAIN_ID {domain_id}, not only the one started here (pid '
                        f'{node_pid}); stop it or use another domain')
    return node_pid in pids


def nodes_on_domain(domain_id: int, wait: float = 3.0) -> list:
    """Names of the ROS nodes running on ``domain_id``, polled for up to ``wait`` [s] (about
    the time a new participant needs to discover the existing ones on this machine)."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain_id)
    try:
        probe = rclpy.create_node('domain_probe', context=ctx)
        try:
            end = time.monotonic() + wait
            while True:
                names = [n for n in probe.get_node_names() if n != 'domain_probe']
                if names or time.monotonic() >= end:
                    return names
                time.sleep(0.1)
        finally:
            probe.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)


@contextlib.contextmanager
def free_domain_id(tries: int = 8):
    """A ROS_DOMAIN_ID no other process on this machine holds (domain_coordinator) and no
    node runs on.

    domain_coordinator only knows the ids that live processes hold: a node left running by a
    killed program holds none, yet answers on its domain.  A domain with nodes on it is kept
    held (so that it is not offered again) while the next one is tried.
    domain_coordinator's own context manager retries on OSError raised in its body, so it is
    entered and left explicitly here: errors of the body propagate unchanged.

    :param tries: domains probed before giving up (RuntimeError)
    """
    import domain_coordinator
    held = []
    try:
        for _ in range(tries):
            cm = domain_coordinator.domain_id()
            d = cm.__enter__()
            held.append(cm)
            if not nodes_on_domain(d):
                break
        else:
            raise RuntimeError(f'every ROS domain tried ({tries}) already has nodes on it')
        yield d
    finally:
        for cm in reversed(held):
            cm.__exit__(None, None, None)


def _wait(pred, timeout: float, what: str, alive: Callable[[], bool] | None):
    """``pred()`` once it is truthy (tested at least once); NodeTimeout after ``timeout`` [s]."""
    end = time.monotonic() + timeout
    while True:
        v = pred()
        if v:
            return v
        if alive is not None and not alive():
            raise NodeTimeout(f'node exited while waiting for {what}')
        if time.monotonic() >= end:
            raise NodeTimeout(f'timed out waiting for {what}')
        time.sleep(0.02)


def _result_for(messages: list, key: str) -> dict | None:
    """The ``~/plan_result`` values (+ 'message') whose ``goal_stamp`` is ``key``, or None."""
    for m in messages:
        v = status_values(m)
        if v.get('goal_stamp') == key:
            v['message'] = m.message
            return v
    return None


def make_request(start, goal, frame: str = 'map', stamp_sec: int = 0) -> GetPlan.Request:
    """GetPlan request between two planar poses (objects with x, y, theta)."""
    req = GetPlan.Request()
    for ps, p in ((req.start, start), (req.goal, goal)):
        ps.header.frame_id = frame
        ps.pose.position.x, ps.pose.position.y = float(p.x), float(p.y)
        ps.pose.orientation.z = math.sin(p.theta / 2)
        ps.pose.orientation.w = math.cos(p.theta / 2)
    req.goal.header.stamp.sec = int(stamp_sec)
    return req


def _execute(node, exe, got: dict, seen: dict, alive, tries: int = 5) -> None:
    """Ask ~/execute for the trajectories of the last plan until both arrive.

    They are volatile: one published before the node's writers have matched this client's
    readers is lost (the node's side of the match is not visible here), so the call is
    repeated (each call republishes the same plan, stamped anew) until both have arrived.
    """
    for topic in ('wheel_trajectory', 'wheel_effort_trajectory'):
        _wait(lambda: node.count_publishers(f'{NS}/{topic}') > 0, 10.0,
              f'the ~/{topic} publisher', alive)
    _wait(exe.service_is_ready, 10.0, 'the ~/execute service', alive)
    for _ in range(tries):
        seen['trajectory'], seen['effort'] = len(got['trajectory']), len(got['effort'])
        fut = exe.call_async(Trigger.Request())
        _wait(fut.done, 10.0, 'the ~/execute answer', alive)
        if not fut.result().success:
            raise NodeTimeout(f'~/execute refused: {fut.result().message}')
        try:
            _wait(lambda: len(got['trajectory']) > seen['trajectory'] and
                  len(got['effort']) > seen['effort'], 2.0, 'the executed trajectories', alive)
            return
        except NodeTimeout:
            continue
    raise NodeTimeout('the executed ~/wheel_trajectory never arrived')


def request_plan(domain_id: int, start, goal, timeout: float, *,
                 alive: Callable[[], bool] | None = None, repeats: int = 1,
                 node_pid: int | None = None) -> dict:
    """Call ~/get_plan ``repeats`` times and collect the node's outputs for the last call.

    :param domain_id: ROS domain of the node
    :param start: start pose (x, y, theta)
    :param goal: goal pose (x, y, theta)
    :param timeout: longest wait for the node to become ready, and then for each answer [s]
    :param alive: returns False when the node process died (stops waiting early)
    :param repeats: number of identical calls (for timing)
    :param node_pid: process id of the node the caller started: no request is sent before
        that node's /diagnostics (its ``pid`` value) arrived, and any other
        ``rover_kinoplan`` node heard on the domain (before or after the call) raises
        :class:`WrongNode` (None: any node will do)
    :return: ``{'response' (None if the answer was lost), 'result' (plan_result values +
        'message'), 'path', 'trajectory', 'effort' (the executed ~/wheel_trajectory and
        ~/wheel_effort_trajectory, None unless the plan succeeded),
        'tree' (the last ~/search_tree), 'elapsed_s' (round trip of each call),
        'ready_s' (time until the node was ready for the first call)}``
    :raises NodeTimeout: when the node never answers
    :raises WrongNode: see ``node_pid``
    """
    t_start = time.monotonic()
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain_id)
    node = rclpy.create_node('kinoplan_client', context=ctx)
    got = {'result': [], 'path': [], 'trajectory': [], 'effort': [], 'tree': [],
           'diagnostics': []}
    # volatile: matches the node's latched ~/plan_result and any volatile publisher of it
    node.create_subscription(DiagnosticStatus, f'{NS}/plan_result', got['result'].append, 50)
    node.create_subscription(
        DiagnosticArray, '/diagnostics',
        lambda m: got['diagnostics'].extend(s for s in m.status if s.name == NODE_NAME), 10)
    node.create_subscription(Path, f'{NS}/plan', got['path'].append, _LATCHED)
    # volatile: published only on ~/execute (called below after a success)
    node.create_subscription(JointTrajectory, f'{NS}/wheel_trajectory',
                             got['trajectory'].append, 10)
    node.create_subscription(JointTrajectory, f'{NS}/wheel_effort_trajectory',
                             got['effort'].append, 10)
    node.create_subscription(MarkerArray, f'{NS}/search_tree', got['tree'].append, _LATCHED)
    cli = node.create_client(GetPlan, f'{NS}/get_plan')
    exe = node.create_client(Trigger, f'{NS}/execute')
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    spinner = Spinner(ex).start()
    try:
        # one budget for the node to become ready (start-up warm-up included)
        left = lambda: max(0.0, t_start + timeout - time.monotonic())  # noqa: E731
        _wait(cli.service_is_ready, left(), 'the ~/get_plan service', alive)
        # ~/plan_result matched before the call, so every result of ours arrives live
        _wait(lambda: node.count_publishers(f'{NS}/plan_result') > 0, left(),
              'the ~/plan_result publisher', alive)

        # the node sees us (see the module docstring) and spins: its /diagnostics reach us
        def heard():
            if node_pid is None:
                return bool(got['diagnostics'])
            return _check_own_node(got['diagnostics'], node_pid, domain_id)
        _wait(heard, left(), "the node's /diagnostics", alive)
        if node_pid is not None and node.count_publishers(f'{NS}/plan_result') > 1:
            raise WrongNode(f'{node.count_publishers(f"{NS}/plan_result")} nodes publish '
                            f'{NS}/plan_result on ROS_DOMAIN_ID {domain_id}, not only the one '
                            f'started here (pid {node_pid}); stop the other one or use another '
                            'domain')
        ready = time.monotonic() - t_start
        elapsed, key, fut, lost = [], '', None, False
        for n in range(repeats):
            # a stamp unique to this call (Time.sec is int32) to find its ~/plan_result
            req = make_request(start, goal, stamp_sec=(int(time.time()) % 1_000_000) * 1000 + n)
            key = f'{req.goal.header.stamp.sec}.{0:09d}'
            done = threading.Event()
            # latched outputs of earlier plans arrive on subscription: count only newer ones
            seen = {k: len(v) for k, v in got.items()}
            t0 = time.monotonic()
            fut = cli.call_async(req)
            fut.add_done_callback(lambda _f: done.set())
            result_seen = [None]

            def answered():
                # an event, not polling, so the measured round trip has no sleep granularity
                if done.wait(0.5):
                    return True
                if result_seen[0] is None and _result_for(got['result'], key) is not None:
                    result_seen[0] = time.monotonic()
                return (result_seen[0] is not None and
                        time.monotonic() - result_seen[0] > LOST_ANSWER_GRACE_S)
            _wait(answered, timeout, 'the plan', alive)
            lost = not done.is_set()
            if lost:
                node.get_logger().warning(
                    f'the answer to request {key} was lost; using its ~/plan_result and the '
                    f'latched outputs')
            elapsed.append(time.monotonic() - t0)

        result = _wait(lambda: _result_for(got['result'], key), 10.0, '~/plan_result', alive)
        if node_pid is not None:     # another node that appeared meanwhile may have answered
            _check_own_node(got['diagnostics'], node_pid, domain_id)

        def fresh(key):
            return got[key][-1] if len(got[key]) > seen[key] else None
        if result['subgoals_processed'] > 0:
            _wait(lambda: fresh('tree'), 5.0, 'the latched ~/search_tree', alive)
        if result['error_code'] == 0:
            _execute(node, exe, got, seen, alive)
            _wait(lambda: fresh('path') and fresh('trajectory') and fresh('effort'), 10.0,
                  'the latched ~/plan and the executed ~/wheel_trajectory', alive)
        return {'response': None if lost else fut.result(), 'result': result,
                'path': fresh('path'),
                'trajectory': fresh('trajectory'), 'effort': fresh('effort'),
                'tree': fresh('tree'),
                'elapsed_s': elapsed if repeats > 1 else elapsed[0], 'ready_s': ready}
    finally:
        spinner.stop()               # before the node is destroyed
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
