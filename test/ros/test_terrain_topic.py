"""Terrain messages over the real topics: accepted maps, every rejection with the previous
terrain kept, traversability grids, orientation (no mirroring), big clouds, volatile QoS."""

import gc

import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2

from test.ros.harness import NS, Harness, rss_mb
from rover_kinoplan.ros import conversions as cv
from test.ros.test_conversions import (BAD_CLOUDS, EXTREME, _grid_map_cloud,
                                      _irregular_mask, _occupancy, _ramp)

pytestmark = pytest.mark.timeout(180)


@pytest.fixture(scope='module')
def h(domain_id):
    with Harness(domain_id, overrides={'node.default_scenario': ''}) as harness:
        yield harness


def _good(h, stamp=(1, 0)):
    assert h.send_terrain(cv.grid_to_cloud(_ramp(30, 40), 0.1, (2.0, 1.0), stamp=stamp))
    return h.node.terrain.current()


def test_asymmetric_ramp_arrives_unmirrored(h):
    z = _ramp(30, 40)
    msg = cv.grid_to_cloud(z, 0.1, (2.0, 1.0), stamp=(3, 4), transpose=True, flip_rows=True)
    assert h.send_terrain(msg)
    snap = h.node.terrain.current()
    g = snap.terrain.grid
    np.testing.assert_allclose(g.elevation, z, atol=1e-6)
    assert g.origin == pytest.approx((2.0, 1.0), abs=1e-6)
    # the terrain's own bilinear height grows along +x by 0.1 per 0.1 m and along +y by 0.01
    assert g.height(2.55, 1.0) == pytest.approx(0.55, abs=1e-5)
    assert g.height(2.0, 1.55) == pytest.approx(0.055, abs=1e-5)
    assert snap.stamp == '3.000000004' and snap.source == 'cloud'


@pytest.mark.parametrize('case', sorted(BAD_CLOUDS))
def test_rejected_cloud_keeps_previous_terrain(h, case):
    before = _good(h)
    rejected = h.node.terrain.counters.rejected
    make, text = BAD_CLOUDS[case]
    assert not h.send_terrain(make())
    assert h.node.terrain.current() is before                  # previous terrain kept
    d = h.node.diagnostics_values()
    assert d['rejected_maps'] == rejected + 1
    assert text in d['last_rejection']
    # the rejection count reaches /diagnostics too
    def published():
        for m in reversed(h.messages('diagnostics')):
            v = cv.status_values(m.status[0])
            if v['rejected_maps'] == rejected + 1:
                return v
    assert h.wait_for(published, 5.0, '/diagnostics with the rejection')


def test_grid_map_style_cloud_arrives_cell_for_cell(h):
    """An unorganised cloud of grid_map cell centres ((k + 0.5) r, valid cells only, a
    ``variance`` field, rotated point order) becomes the terrain at its own 0.05 m spacing with
    every cell known and its exact height (node.terrain_resolution is 0.1 m)."""
    mask = _irregular_mask(30, 40, seed=5)
    msg, want = _grid_map_cloud(0.05, mask, origin=(2.0, 1.0), roll=57)
    assert h.send_terrain(msg)
    g = h.node.terrain.current().terrain.grid
    assert g.resolution == pytest.approx(0.05, rel=1e-6)
    assert g.origin == pytest.approx((2.075, 1.075), abs=1e-6)
    known = np.isfinite(g.elevation)
    assert known.sum() == mask.sum()
    np.testing.assert_array_equal(known, mask[1:-1, 1:-1])
    np.testing.assert_array_equal(g.elevation[known], want[1:-1, 1:-1][known])


@pytest.mark.parametrize('case', ['organised x = +3e38', 'unorganised x = -3e38',
                                  'organised resolution 1e-30', 'organised resolution 1e30',
                                  'unorganised spacing 1e-30'])
def test_extreme_cloud_rejected_with_its_reason(h, case):
    """Through the node: the reason reaches last_rejection as one short line, never as an
    internal error, and the previous terrain stays."""
    before = _good(h)
    make, text = EXTREME[case]
    assert not h.send_terrain(make())
    assert h.node.terrain.current() is before
    last = h.node.diagnostics_values()['last_rejection']
    assert last.startswith('terrain cloud rejected: terrain cloud: ') and text in last
    assert 'internal error' not in last and '\n' not in last and len(last) < 230


@pytest.mark.parametrize('resolution', [1e-30, 1e30])
def test_extreme_traversability_resolution_rejected(h, resolution):
    keep = _good(h)
    assert not h.send_traversability(_occupancy(resolution))
    assert h.node.terrain.current() is keep
    last = h.node.diagnostics_values()['last_rejection']
    assert f'info.resolution {resolution:.6g} m must be finite and within [0.001, 100] m' in last
    assert 'internal error' not in last and len(last) < 230


def test_traversability_grid_blocks_cells(h):
    snap = _good(h)
    assert not snap.terrain.occupancy.any()
    blocked = np.zeros((15, 20), dtype=bool)
    blocked[5:8, 10:12] = True                 # 0.2 m cells: x 4.0..4.4, y 2.0..2.6
    assert h.send_traversability(cv.mask_to_occupancy(blocked, 0.2, (2.0, 1.0)))
    occ = h.node.terrain.current().terrain.occupancy
    assert occ.sum() == 6 * 4
    ii, jj = np.nonzero(occ)
    assert (ii.min(), ii.max(), jj.min(), jj.max()) == (10, 15, 20, 23)
    keep = h.node.terrain.current()
    for bad, text in ((cv.mask_to_occupancy(blocked, 0.2, frame='odom'), 'differs'),
                      (cv.mask_to_occupancy(blocked, float('nan')), 'resolution'),
                      (cv.mask_to_occupancy(blocked, 0.0), 'resolution')):
        assert not h.send_traversability(bad)
        assert h.node.terrain.current() is keep
        assert text in h.node.diagnostics_values()['last_rejection']
    # a later cloud gets the stored mask applied
    assert h.send_terrain(cv.grid_to_cloud(_ramp(30, 40), 0.1, (2.0, 1.0), stamp=(9, 0)))
    assert h.node.terrain.current().terrain.occupancy.sum() == occ.sum()
    h.send_traversability(cv.mask_to_occupancy(np.zeros((2, 2), bool), 0.2, (2.0, 1.0)))


def test_2000x2000_cloud_rejected_by_cell_limit_with_bounded_memory(h):
    before = _good(h)
    z = np.zeros((2000, 2000), dtype=np.float32)
    msg = cv.grid_to_cloud(z, 0.05)
    del z
    gc.collect()
    assert len(msg.data) == 2000 * 2000 * 12
    base = rss_mb()
    assert not h.send_terrain(msg, timeout=120.0)
    assert 'node.max_terrain_cells = 1000000' in h.node.diagnostics_values()['last_rejection']
    assert h.node.terrain.current() is before
    gc.collect()
    # the node decoded nothing: growth stays well below one more copy of the 48 MB message
    # plus DDS buffers (the received message itself is one copy)
    assert rss_mb() - base < 200.0


def test_volatile_qos_receives_live_clouds(other_domain_id):
    live = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
    with Harness(other_domain_id, overrides={'node.default_scenario': '',
                                             'node.terrain_durability': 'volatile'}) as h2:
        sub = h2.node.interfaces.subscriptions['terrain']
        assert sub.qos.durability == DurabilityPolicy.VOLATILE
        pub = h2.client.create_publisher(PointCloud2, f'{NS}/terrain', live)
        h2.wait_for(lambda: pub.get_subscription_count() > 0, 10.0, 'volatile match')
        c = h2.node.terrain.counters
        pub.publish(cv.grid_to_cloud(_ramp(), 0.1))
        h2.wait_for(lambda: c.accepted == 1, 30.0, 'volatile cloud accepted')


def test_traversability_applies_to_the_default_scenario(other_domain_id):
    from test.ros.harness import pose, request
    with Harness(other_domain_id, overrides={'node.default_scenario': 'fig5_slippery'}) as h2:
        snap = h2.node.terrain.current()
        assert snap.source == 'scenario:fig5_slippery'
        base_occ = snap.terrain.occupancy.copy()
        goal = snap.goal
        blocked = np.zeros((40, 40), dtype=bool)
        blocked[18:22, 18:22] = True            # 0.1 m cells around the goal
        origin = (goal.x - 2.0, goal.y - 2.0)
        assert h2.send_traversability(cv.mask_to_occupancy(blocked, 0.1, origin))
        now = h2.node.terrain.current()
        assert now.source == 'scenario:fig5_slippery' and now.terrain is not snap.terrain
        added = now.terrain.occupancy & ~base_occ
        assert added.sum() == 16
        assert now.terrain.regions.mu_static.min() == snap.terrain.regions.mu_static.min()
        resp, res = h2.plan(request(pose(snap.start.x, snap.start.y, snap.start.theta),
                                    pose(goal.x, goal.y, goal.theta)))
        assert res['error_code'] == 206, res
        # a new grid replaces the old one (not added on top)
        assert h2.send_traversability(cv.mask_to_occupancy(np.zeros((4, 4), bool), 1.0, origin))
        np.testing.assert_array_equal(h2.node.terrain.current().terrain.occupancy, base_occ)
