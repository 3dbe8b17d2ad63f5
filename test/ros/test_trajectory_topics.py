"""The wheel trajectory topics (issue 15 items 1 and 2), through the node with the real planner.

Item 1: no motion without asking.  ``~/wheel_trajectory`` is volatile and published only on
``~/execute`` (stamped now) or, with ``node.execute_on_plan``, right after a successful plan:
a controller subscribed before a plan gets nothing from the plan alone, one that joins (or
restarts) later never gets an old trajectory.

Item 2: stock joint_trajectory_controller compatibility: no effort on ``~/wheel_trajectory``
(the torques go on ``~/wheel_effort_trajectory``), joint names from
``node.wheel_joint_names``, positions continuing from the angles on ``/joint_states``.

No assertion depends on timing: "received nothing" is checked after a barrier, a later
message on the same topic and subscription (reliable, in order), so anything the plan had
published would have arrived first.
"""

import threading

import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from rover_kinoplan.config import KinoplanConfig
from rover_kinoplan.errors import ConfigError
from rover_kinoplan.ros import conversions as cv
from test.ros.harness import LATCHED, NS, VOLATILE, Harness, pose, request

pytestmark = pytest.mark.timeout(300)
START, GOAL = (1.5, 3.0, 0.0), (3.0, 3.2, 0.3)
NAMES = ['left_front', 'right_front', 'left_mid', 'right_mid', 'left_back', 'right_back']


def flat(stamp=(1, 0)):
    return cv.grid_to_cloud(np.zeros((61, 61)), 0.1, (0.0, 0.0), stamp=stamp)


@pytest.fixture(scope='module')
def h(domain_id):
    harness = Harness(domain_id, overrides={'node.default_scenario': '',
                                            'planner.time_limit': 60.0})
    try:
        assert harness.send_terrain(flat())
        yield harness
    finally:
        harness.close()


@pytest.fixture
def fresh(h):
    h.node.set_parameters([Parameter('node.execute_on_plan', value=False),
                           Parameter('node.wheel_joint_names',
                                     value=list(cv.JOINT_NAMES))])
    for k in h.got:
        h.clear(k)
    return h


class Late:
    """Subscriptions made after a plan, like a controller that connects or restarts later."""

    def __init__(self, h, topic='wheel_trajectory'):
        self.h, self.lock = h, threading.Lock()
        self.got = {'volatile': [], 'transient_local': []}
        self.subs = [h.client.create_subscription(JointTrajectory, f'{NS}/{topic}',
                                                  self._keep(k), qos)
                     for k, qos in (('volatile', VOLATILE), ('transient_local', LATCHED))]
        pub = h.node._pubs[topic]
        # the volatile one has matched: the next message published reaches it
        h.wait_for(lambda: pub.get_subscription_count() >= 2, 20.0, 'late subscriber match')

    def _keep(self, k):
        def cb(msg):
            with self.lock:
                self.got[k].append(msg)
        return cb

    def messages(self, k):
        with self.lock:
            return list(self.got[k])

    def close(self):
        for s in self.subs:
            self.h.client.destroy_subscription(s)


def plan_ok(h, goal=GOAL):
    req = request(pose(*START), pose(*goal))
    resp, res = h.plan(req, timeout=180.0)
    assert res['error_code'] == 0, res
    return resp


def now_ns(h):
    return h.node.get_clock().now().nanoseconds


def stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def executed(h, key='wheel_trajectory'):
    """Call ~/execute; return (the trajectory it published, time before the call [ns])."""
    n = len(h.messages(key))
    t0 = now_ns(h)
    ans = h.execute()
    assert ans.success, ans.message
    msgs = h.wait_for(lambda: len(h.messages(key)) > n and h.messages(key), 10.0, key)
    return msgs[-1], t0, ans


def test_plan_alone_commands_no_motion_and_late_joiners_get_nothing_old(fresh):
    h = fresh
    before = h.execute()
    assert not before.success and 'no plan' in before.message
    plan_ok(h)
    late = Late(h)
    try:
        traj, t0, ans = executed(h)
        t1 = now_ns(h)
        # subscribed before the plan: the executed trajectory is the first and only one
        assert len(h.messages('wheel_trajectory')) == 1
        assert t0 <= stamp_ns(traj) <= t1                # stamped now, not 0
        # joined after the plan: the first message it sees is the executed one
        first = h.wait_for(lambda: late.messages('volatile'), 10.0, 'late volatile')[0]
        assert stamp_ns(first) == stamp_ns(traj)
        assert len(late.messages('volatile')) == 1
        # a transient-local (restarting, latching) controller gets nothing at all
        assert late.messages('transient_local') == []
        assert cv.check_joint_trajectory(traj, allow_effort=False) == []
    finally:
        late.close()


def test_execute_refuses_after_a_terrain_change_and_after_a_failure(fresh):
    h = fresh
    plan_ok(h)
    try:
        assert h.send_terrain(flat(stamp=(2, 0)))
        ans = h.execute()
        assert not ans.success and 'terrain changed' in ans.message
        # a failed request replaces the last plan: nothing to execute for the old goal
        plan_ok(h)
        resp, res = h.plan(request(pose(*START), pose(3.0, 9.0, 0.0)))
        assert res['error_code'] == 204
        ans = h.execute()
        assert not ans.success and 'no plan' in ans.message
        assert h.messages('wheel_trajectory') == []
    finally:
        assert h.send_terrain(flat())


def test_execute_on_plan_publishes_now_and_late_joiners_get_nothing(fresh):
    h = fresh
    h.node.set_parameters([Parameter('node.execute_on_plan', value=True)])
    try:
        t0 = now_ns(h)
        plan_ok(h)
        traj = h.wait_for(lambda: h.messages('wheel_trajectory'), 10.0, 'trajectory')[0]
        assert t0 <= stamp_ns(traj) <= now_ns(h)
        late = Late(h)
        try:
            again, t1, _ = executed(h)
            # the late subscriber's first message is the later execute, not the plan's one
            first = h.wait_for(lambda: late.messages('volatile'), 10.0, 'late volatile')[0]
            assert stamp_ns(first) == stamp_ns(again) > stamp_ns(traj)
            assert late.messages('transient_local') == []
        finally:
            late.close()
    finally:
        h.node.set_parameters([Parameter('node.execute_on_plan', value=False)])


def test_jtc_output_with_joint_names_and_angles_from_joint_states(fresh):
    h = fresh
    assert h.node.set_parameters([Parameter('node.wheel_joint_names', value=NAMES)])[0] \
        .successful
    angles = [0.25, -1.5, 2.0, 3.5, -0.75, 12.0]
    js = JointState(name=['arm_joint'] + NAMES[::-1], position=[9.0] + angles[::-1])
    pub = h.client.create_publisher(JointState, '/joint_states',
                                    QoSProfile(depth=10,
                                               reliability=ReliabilityPolicy.RELIABLE,
                                               durability=DurabilityPolicy.VOLATILE))
    try:
        h.wait_for(lambda: pub.get_subscription_count() > 0, 20.0, 'joint_states match')
        pub.publish(js)
        h.wait_for(lambda: all(n in h.node._joint_angles for n in NAMES), 10.0,
                   'joint states seen')
        plan_ok(h)
        traj, t0, ans = executed(h)
        eff = h.wait_for(lambda: h.messages('wheel_effort_trajectory'), 10.0, 'efforts')[-1]
        # motion: stock JTC rules, the parameter's names, no effort, positions continue
        assert list(traj.joint_names) == NAMES
        assert cv.check_joint_trajectory(traj, NAMES, allow_effort=False) == []
        a = cv.joint_trajectory_to_arrays(traj)
        np.testing.assert_allclose(a['positions'][0], angles, atol=0)
        assert a['effort'].size == 0
        # velocities are the simulated wheel spin (issue 15 item 2), not the no-slip rates:
        # the plan re-run in the planner's model from its start
        from rover_kinoplan.planning.wheel_motion import wheel_motion
        plan = h.node._last_plan
        sim_angles, sim_rates, _ = wheel_motion(plan['model'], plan['packed'], plan['start'],
                                                plan['trajectory'])
        v = a['velocities']
        assert v.shape == sim_rates.shape          # flat drive: every row's time advances
        np.testing.assert_allclose(v[:-1], sim_rates[:-1], atol=1e-12)
        assert np.abs(v[:-1]).max() > 0 and (v[-1] == 0).all()
        noslip = cv.wheel_rates(plan['trajectory'], h.node.config.rover)
        assert np.abs(v[:-1] - noslip[:-1]).max() > 1e-3    # the wheels slipped a little
        # positions continue from joint_states by the simulated angles, and the velocities
        # integrate to them (trapezoid rule over 10 ms ticks)
        np.testing.assert_allclose(a['positions'], angles + sim_angles, atol=1e-12)
        integ = angles + np.concatenate([np.zeros((1, 6)), np.cumsum(
            0.5 * (sim_rates[1:] + sim_rates[:-1]) * np.diff(a['t'])[:, None], axis=0)])
        np.testing.assert_allclose(a['positions'][-1], integ[-1], rtol=0.02, atol=0.05)
        # efforts: separate topic, same stamp and times, effort only
        assert list(eff.joint_names) == NAMES and stamp_ns(eff) == stamp_ns(traj)
        e = cv.joint_trajectory_to_arrays(eff)
        np.testing.assert_array_equal(e['t'], a['t'])
        assert e['positions'].size == 0 and e['velocities'].size == 0
        assert e['effort'].shape == (len(a['t']), 6)
        assert np.abs(e['effort']).max() <= h.node.config.rover.u_max + 1e-9
        assert np.abs(e['effort']).max() > 0
    finally:
        h.client.destroy_publisher(pub)


def test_trajectory_effort_false_keeps_the_motion_and_drops_the_effort_topic(fresh):
    h = fresh
    h.node.set_parameters([Parameter('node.trajectory_effort', value=False)])
    try:
        plan_ok(h)
        traj, _, _ = executed(h)
        assert cv.check_joint_trajectory(traj, allow_effort=False) == []
        assert h.messages('wheel_effort_trajectory') == []
    finally:
        h.node.set_parameters([Parameter('node.trajectory_effort', value=True)])


def test_joint_names_validated_one_per_wheel(fresh):
    with pytest.raises(ConfigError, match='wheel_joint_names'):
        KinoplanConfig.from_dict({'node': {'wheel_joint_names': NAMES[:5]}})
    with pytest.raises(ConfigError, match='duplicate'):
        KinoplanConfig.from_dict({'node': {'wheel_joint_names': ['a'] * 6}})
    KinoplanConfig.from_dict({'rover': {'n_axles': 2},
                              'node': {'wheel_joint_names': NAMES[:4]}})
    r = fresh.node.set_parameters([Parameter('node.wheel_joint_names', value=NAMES[:5])])[0]
    assert not r.successful and 'wheel_joint_names' in r.reason
    assert list(fresh.node.config.node.wheel_joint_names) == list(cv.JOINT_NAMES)
