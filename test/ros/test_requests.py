"""Bad GetPlan requests answered with their code and a clear message; the node keeps serving.

The node here has no terrain and no default scenario, so a well-formed request is answered
251 (no terrain) without planning: that answer is the "still serving" probe after each bad one.
"""

import itertools
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from test.ros.harness import Harness, pose, request

pytestmark = pytest.mark.timeout(120)
GOOD = ((1.5, 3.0, 0.0), (3.5, 3.0, 0.0))


@pytest.fixture(scope='module')
def h(domain_id):
    with Harness(domain_id, overrides={'node.default_scenario': ''}) as harness:
        yield harness


def probe(h):
    """A well-formed request: answered 251 by this terrain-less node."""
    resp, res = h.plan(request(pose(*GOOD[0]), pose(*GOOD[1])))
    assert len(resp.plan.poses) == 0
    assert res['error_code'] == 251, res
    assert 'no terrain' in res['message'] and 'default_scenario' in res['message']
    return res


def test_no_terrain_and_no_default_is_251(h):
    res = probe(h)
    assert res['level'] == b'\x02'
    assert h.node.diagnostics_values()['terrain_source'] == 'none'


Q_ZERO = (0.0, 0.0, 0.0, 0.0)
Q_LONG = (0.0, 0.0, 0.0, 1.2)
BAD = {
    'start NaN x': (dict(start=pose(math.nan, 3.0)), 250, 'position.x is nan'),
    'goal Inf y': (dict(goal=pose(3.5, math.inf)), 250, 'position.y is inf'),
    'start NaN quaternion': (dict(start=pose(1.5, 3.0, quat=(0, 0, math.nan, 1))), 250,
                             'orientation.z is nan'),
    'goal zero quaternion': (dict(goal=pose(3.5, 3.0, quat=Q_ZERO)), 250, 'zero quaternion'),
    'start non-unit quaternion': (dict(start=pose(1.5, 3.0, quat=Q_LONG)), 250, 'norm 1.2'),
    'goal empty frame': (dict(goal=pose(3.5, 3.0, frame='')), 202, 'frame_id is empty'),
    'start wrong frame': (dict(start=pose(1.5, 3.0, frame='odom')), 202, "'odom' differs"),
    'start nanosec 1e9': (dict(start=pose(1.5, 3.0, stamp=(1, 1_000_000_000))), 250,
                          'nanosec 1000000000 must be < 1e9'),
    'goal nanosec max': (dict(goal=pose(3.5, 3.0, stamp=(2, 4_294_967_295))), 250,
                         'nanosec'),
    'negative tolerance': (dict(tolerance=-0.1), 250, 'tolerance'),
    'NaN tolerance': (dict(tolerance=math.nan), 250, 'tolerance nan'),
    'Inf tolerance': (dict(tolerance=math.inf), 250, 'tolerance inf'),
}


@pytest.mark.parametrize('case', sorted(BAD))
def test_bad_request_code_message_and_still_serving(h, case):
    change, code, text = BAD[case]
    args = dict(start=pose(*GOOD[0]), goal=pose(*GOOD[1]), tolerance=0.0)
    args.update(change)
    req = request(args['start'], args['goal'], args['tolerance'])
    resp, res = h.plan(req)
    assert len(resp.plan.poses) == 0                   # empty plan = failure
    assert resp.plan.header.frame_id == 'map'
    assert res['error_code'] == code, res
    assert text in res['message'], res['message']
    assert '\n' not in res['message']
    probe(h)


def _expected(start, goal, tol):
    """Independent oracle of the validation order: start, then goal, then tolerance."""
    for p in (start, goal):
        if p['frame'] != 'map':
            return 202
        if p['nanosec'] >= 1_000_000_000:
            return 250
        vals = p['xyz'] + p['q']
        if not all(math.isfinite(v) for v in vals):
            return 250
        n = math.sqrt(sum(v * v for v in p['q']))
        if n == 0.0 or abs(n - 1.0) > 1e-3:
            return 250
    if not math.isfinite(tol) or tol < 0:
        return 250
    return 251


_num = st.one_of(st.floats(-1e6, 1e6), st.sampled_from([math.nan, math.inf, -math.inf, 0.0]))
_quat = st.one_of(
    st.floats(-math.pi, math.pi).map(lambda a: (0.0, 0.0, math.sin(a / 2), math.cos(a / 2))),
    st.tuples(_num, _num, _num, _num))
_pose = st.fixed_dictionaries({
    'frame': st.sampled_from(['map', 'map', 'map', '', 'odom', 'Map', 'map ']),
    'nanosec': st.one_of(st.integers(0, 999_999_999), st.integers(1_000_000_000, 2**32 - 1)),
    'xyz': st.tuples(_num, _num, _num), 'q': _quat})
_sec = itertools.count(500_000)


@settings(max_examples=200, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(start=_pose, goal=_pose, tol=st.one_of(st.floats(width=32), st.just(0.0)))
def test_fuzz_request_fields(h, start, goal, tol):
    def make(p, sec):
        ps = pose(p['xyz'][0], p['xyz'][1], frame=p['frame'], quat=p['q'],
                  stamp=(sec, p['nanosec']))
        ps.pose.position.z = p['xyz'][2]
        return ps
    req = request(make(start, next(_sec)), make(goal, next(_sec)), tol)
    resp, res = h.plan(req, timeout=30.0)
    assert len(resp.plan.poses) == 0
    assert res['error_code'] == _expected(start, goal, tol), (res, start, goal, tol)
    assert res['message'] and '\n' not in res['message']


def test_node_alive_after_fuzz(h):
    probe(h)
    d = h.node.diagnostics_values()
    assert d['requests'] >= 200 + len(BAD)
    assert d['busy_count'] == 0


def _late_result(h, req):
    """The ~/plan_result a subscriber created only now (after the call returned) receives."""
    import threading

    import rclpy
    from diagnostic_msgs.msg import DiagnosticStatus
    from rclpy.executors import SingleThreadedExecutor

    from test.ros.harness import LATCHED, NS
    from rover_kinoplan.ros.conversions import status_values
    from rover_kinoplan.ros.spinning import Spinner
    node = rclpy.create_node('late_subscriber', context=h.ctx)
    ex = SingleThreadedExecutor(context=h.ctx)
    got, lock = [], threading.Lock()

    def keep(msg):
        with lock:
            got.append(msg)
    spinner = Spinner(ex)
    try:
        node.create_subscription(DiagnosticStatus, f'{NS}/plan_result', keep, LATCHED)
        ex.add_node(node)
        spinner.start()
        msgs = h.wait_for(lambda: list(got), 30.0, 'the latched ~/plan_result')
        m = msgs[-1]
        v = status_values(m)
        v['message'] = m.message
        return v
    finally:
        spinner.stop()             # before the node is destroyed
        node.destroy_node()


@pytest.mark.parametrize('kind', ['well-formed', 'bad frame'])
def test_result_readable_by_a_subscriber_that_joins_after_the_call(h, kind):
    # issue 15 item 3: ~/plan_result is latched (transient local, depth 1) and carries the
    # request's goal stamp and request id, so the reason for an empty plan can be read after
    # a `ros2 service call`
    goal = pose(*GOOD[1], frame='map' if kind == 'well-formed' else 'odom')
    req = request(pose(*GOOD[0]), goal)
    resp, seen = h.plan(req)                     # seen by the harness's early subscriber
    assert len(resp.plan.poses) == 0
    late = _late_result(h, req)
    key = f'{req.goal.header.stamp.sec}.{req.goal.header.stamp.nanosec:09d}'
    assert late['goal_stamp'] == key
    assert late['request_id'] == seen['request_id']
    assert late['error_code'] == (251 if kind == 'well-formed' else 202)
    assert late['message'] == seen['message'] and late['message']
