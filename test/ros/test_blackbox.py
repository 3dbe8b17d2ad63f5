"""Black box: the installed ``<prefix>/lib/rover_kinoplan/planner_node`` run as a subprocess
(what ``ros2 run rover_kinoplan planner_node`` does) with a params file, driven by a client;
bad parameters stop it; SIGINT during planning exits cleanly without a traceback."""

import os
import subprocess
import sys
import pathlib
import time

import pytest
import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.srv import GetPlan
from rclpy.executors import SingleThreadedExecutor

from test.ros.conftest import stop_process
from test.ros.harness import pose, request
from rover_kinoplan.ros.conversions import status_values
from rover_kinoplan.ros.spinning import Spinner

# generous: the installed copy compiles its kernels on its first start (its numba cache
# entries are per install path), which takes minutes on a loaded machine
pytestmark = pytest.mark.timeout(900)
HERE = pathlib.Path(__file__).resolve().parent


class Client:
    """A client node in a private context, spun in a background thread."""

    def __init__(self, domain_id):
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain_id)
        self.node = rclpy.create_node('blackbox_client', context=self.ctx)
        self.results, self.progress, self.diagnostics = [], [], []
        self.node.create_subscription(DiagnosticStatus, '/rover_kinoplan/plan_result',
                                      self.results.append, 50)
        self.node.create_subscription(DiagnosticStatus, '/rover_kinoplan/progress',
                                      self.progress.append, 50)
        # a /diagnostics message proves the node matched this client (else Fast DDS may drop
        # an early answer) and that its executor spins
        self.node.create_subscription(DiagnosticArray, '/diagnostics',
                                      self.diagnostics.append, 10)
        self.cli = self.node.create_client(GetPlan, '/rover_kinoplan/get_plan')
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.spinner = Spinner(self.ex).start()

    def wait(self, pred, timeout, what, proc=None):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if pred():
                return True
            if proc is not None and proc.poll() is not None:
                raise AssertionError(f'node exited ({proc.returncode}) waiting for {what}')
            time.sleep(0.05)
        raise AssertionError(f'timed out waiting for {what}')

    def ready(self, proc, timeout=600.0):
        self.wait(self.cli.service_is_ready, timeout, 'get_plan', proc)
        self.wait(lambda: self.node.count_publishers('/rover_kinoplan/plan_result') > 0 and
                  self.node.count_publishers('/rover_kinoplan/progress') > 0, 30.0,
                  'publishers', proc)
        self.wait(lambda: len(self.diagnostics) > 0, timeout, '/diagnostics', proc)

    def result_for(self, req, timeout, proc=None):
        key = f'{req.goal.header.stamp.sec}.{req.goal.header.stamp.nanosec:09d}'
        found = []

        def look():
            for m in self.results:
                v = status_values(m)
                if v.get('goal_stamp') == key:
                    v['message'] = m.message
                    found.append(v)
                    return True
        self.wait(look, timeout, f'plan_result {key}', proc)
        return found[0]

    def close(self):
        self.spinner.stop()        # before the node is destroyed
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


def _env(installed_prefix, domain_id):
    env = dict(installed_prefix['env'])
    env['ROS_DOMAIN_ID'] = str(domain_id)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.pop('ROS_LOCALHOST_ONLY', None)
    return env


def _params(installed_prefix, tmp_path, **changes):
    shipped = installed_prefix['prefix'] / 'share' / 'rover_kinoplan' / 'params' / \
        'rover_kinoplan.yaml'
    data = yaml.safe_load(shipped.read_text())
    for key, value in changes.items():
        section, name = key.split('__')
        data['/**']['ros__parameters'][section][name] = value
    p = tmp_path / 'params.yaml'
    p.write_text(yaml.safe_dump(data))
    return p


def _stop(proc, timeout=20.0):
    """SIGINT and wait; the node's log. The node_process fixture kills it if this fails."""
    rc, dt, killed = stop_process(proc, grace=timeout)
    out = proc.log_path.read_text()
    assert not killed, f'node ignored SIGINT for {timeout} s:\n{out[-4000:]}'
    return rc, out, dt


def test_installed_node_serves_default_scenario_and_stops_on_sigint_while_planning(
        installed_prefix, domain_id, tmp_path, node_process):
    exe = installed_prefix['planner_node']
    assert exe.is_file() and os.access(exe, os.X_OK)
    params = _params(installed_prefix, tmp_path, planner__time_limit=4.0)
    proc = node_process([str(exe), '--ros-args', '--params-file', str(params)],
                        _env(installed_prefix, domain_id))
    c = Client(domain_id)
    try:
        c.ready(proc)
        from rover_kinoplan.scenario import load_scenario
        sc = load_scenario('fig5_slippery')
        req = request(pose(sc.start.x, sc.start.y, sc.start.theta),
                      pose(sc.goal.x, sc.goal.y, sc.goal.theta))
        fut = c.cli.call_async(req)
        c.wait(fut.done, 240.0, 'first plan', proc)
        res = c.result_for(req, 30.0, proc)
        # the node alone is useful: it planned on its built-in default scenario
        assert res['terrain_source'] == 'scenario:fig5_slippery'
        assert res['error_code'] in (0, 207), res
        assert (len(fut.result().plan.poses) > 0) == (res['error_code'] == 0)
        # a second plan; SIGINT as soon as it reports progress (the planner is running)
        c.progress.clear()
        req2 = request(pose(sc.start.x, sc.start.y, sc.start.theta),
                       pose(sc.goal.x, sc.goal.y, sc.goal.theta))
        c.cli.call_async(req2)
        c.wait(lambda: len(c.progress) > 0, 60.0, 'progress of the second plan', proc)
    finally:
        c.close()
    rc, out, dt = _stop(proc)
    assert rc == 0, out
    assert 'Traceback' not in out, out


def test_bad_parameter_stops_installed_node_with_clear_message(installed_prefix, domain_id):
    proc = subprocess.run([str(installed_prefix['planner_node']), '--ros-args', '-p',
                           'rover.u_max:=-1.0'], env=_env(installed_prefix, domain_id),
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1
    assert 'rover.u_max' in proc.stderr and 'Traceback' not in proc.stderr + proc.stdout


def test_sigint_during_slow_planning_exits_cleanly(installed_prefix, domain_id, node_process):
    env = _env(installed_prefix, domain_id)
    proc = node_process([sys.executable, str(HERE / 'slow_node.py'), '--ros-args', '-p',
                         'node.default_scenario:=fig5_slippery'], env)
    c = Client(domain_id)
    try:
        c.ready(proc)
        req = request(pose(3.0, 10.0), pose(17.0, 10.0))
        fut = c.cli.call_async(req)
        c.wait(lambda: len(c.progress) >= 2, 60.0, 'slow plan progress', proc)
        assert not fut.done()
    finally:
        c.close()
    rc, out, dt = _stop(proc)
    assert rc == 0, out
    assert 'Traceback' not in out and 'Error' not in out.replace('error_code', ''), out
