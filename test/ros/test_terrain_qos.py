"""~/terrain and ~/traversability hear the publishers ROS users have (issue 15 item 5).

Real rclpy publishers with the QoS of common publishers: a default one
(``create_publisher(..., 10)``: reliable, volatile), a SensorDataQoS one (best effort,
volatile) and a latched one (reliable, transient local) that published before the node
started.  Each case sets only the parameters DESIGN §6.4 names for it.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from nav_msgs.msg import OccupancyGrid
from rclpy.qos import (DurabilityPolicy, QoSProfile, ReliabilityPolicy,
                       qos_profile_sensor_data)
from sensor_msgs.msg import PointCloud2

from rover_kinoplan.ros import conversions as cv
from test.ros.harness import NS, Harness, SpunNode

pytestmark = pytest.mark.timeout(240)

DEFAULT_QOS = QoSProfile(depth=10)          # what create_publisher(T, name, 10) gives
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _ramp(n=31):
    ii, jj = np.mgrid[0:n, 0:n]
    return 0.01 * jj.astype(np.float64)


class Publisher(SpunNode):
    """A separate publishing node (own context), spun in a thread like any other process."""

    def __init__(self, domain_id, msg_type, topic, qos):
        super().__init__(domain_id, 'qos_test_publisher')
        self.pub = self.node.create_publisher(msg_type, topic, qos)
        self.start()


def _publish_until_accepted(h, pub, msg, what, timeout=60.0):
    """Wait until the node's subscription matched ``pub``, then publish and wait for ingest
    (best effort may drop a sample: republish every few seconds until one arrives)."""
    h.wait_for(lambda: pub.pub.get_subscription_count() > 0, 30.0, f'{what}: QoS match')
    c = h.node.terrain.counters
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        pub.pub.publish(msg)
        try:
            h.wait_for(lambda: c.accepted + c.rejected > 0, 5.0, what)
            break
        except AssertionError:
            continue
    assert c.accepted >= 1 and c.rejected == 0, (c.accepted, c.rejected, c.last_rejection)


def test_default_qos_publisher_is_heard_with_default_settings(domain_id):
    h = Harness(domain_id, overrides={'node.default_scenario': ''})
    pub = None
    try:
        sub = h.node.interfaces.subscriptions['terrain'].qos
        assert sub.reliability == ReliabilityPolicy.RELIABLE
        assert sub.durability == DurabilityPolicy.VOLATILE
        pub = Publisher(domain_id, PointCloud2, f'{NS}/terrain', DEFAULT_QOS)
        _publish_until_accepted(h, pub, cv.grid_to_cloud(_ramp(), 0.1, stamp=(11, 0)),
                                'default-QoS cloud')
        assert h.node.terrain.current().source == 'cloud'
    finally:
        if pub is not None:
            pub.close()
        h.close()


def test_sensor_data_publisher_is_heard_with_best_effort(domain_id):
    h = Harness(domain_id, overrides={'node.default_scenario': '',
                                      'node.terrain_reliability': 'best_effort'})
    pub = None
    try:
        sub = h.node.interfaces.subscriptions['terrain'].qos
        assert sub.reliability == ReliabilityPolicy.BEST_EFFORT
        pub = Publisher(domain_id, PointCloud2, f'{NS}/terrain', qos_profile_sensor_data)
        _publish_until_accepted(h, pub, cv.grid_to_cloud(_ramp(), 0.1, stamp=(12, 0)),
                                'SensorDataQoS cloud')
    finally:
        if pub is not None:
            pub.close()
        h.close()


def test_latched_cloud_published_before_the_node_started(domain_id):
    """node.terrain_durability:=transient_local: the latched cloud arrives from history."""
    pub = Publisher(domain_id, PointCloud2, f'{NS}/terrain', LATCHED)
    h = None
    try:
        pub.pub.publish(cv.grid_to_cloud(_ramp(), 0.1, stamp=(13, 0)))   # nobody listens yet
        h = Harness(domain_id, overrides={'node.default_scenario': '',
                                          'node.terrain_durability': 'transient_local'})
        c = h.node.terrain.counters
        h.wait_for(lambda: c.accepted + c.rejected > 0, 60.0, 'latched cloud from history')
        assert c.accepted == 1, c.last_rejection
        assert h.node.terrain.current().stamp == '13.000000000'
    finally:
        if h is not None:
            h.close()
        pub.close()


def test_traversability_defaults_hear_a_grid_latched_before_start(domain_id):
    """~/traversability keeps map_server's QoS by default (reliable, transient local)."""
    pub = Publisher(domain_id, OccupancyGrid, f'{NS}/traversability', LATCHED)
    h = None
    try:
        pub.pub.publish(cv.mask_to_occupancy(np.zeros((10, 10), bool), 0.1, (0.0, 0.0)))
        h = Harness(domain_id, overrides={'node.default_scenario': ''})
        c = h.node.terrain.counters
        h.wait_for(lambda: c.accepted + c.rejected > 0, 60.0, 'latched grid from history')
        assert c.accepted == 1, c.last_rejection
    finally:
        if h is not None:
            h.close()
        pub.close()


def test_traversability_volatile_hears_default_qos_publisher(domain_id):
    h = Harness(domain_id, overrides={'node.default_scenario': '',
                                      'node.traversability_durability': 'volatile'})
    pub = None
    try:
        sub = h.node.interfaces.subscriptions['traversability'].qos
        assert sub.durability == DurabilityPolicy.VOLATILE
        pub = Publisher(domain_id, OccupancyGrid, f'{NS}/traversability', DEFAULT_QOS)
        _publish_until_accepted(h, pub, cv.mask_to_occupancy(np.zeros((10, 10), bool), 0.1,
                                                             (0.0, 0.0)),
                                'default-QoS grid')
    finally:
        if pub is not None:
            pub.close()
        h.close()


def test_old_terrain_qos_name_still_sets_the_durability(domain_id):
    h = Harness(domain_id, overrides={'node.default_scenario': '',
                                      'node.terrain_qos': 'transient_local'})
    try:
        assert h.node.config.node.terrain_durability == 'transient_local'
        sub = h.node.interfaces.subscriptions['terrain'].qos
        assert sub.durability == DurabilityPolicy.TRANSIENT_LOCAL
    finally:
        h.close()
