"""Round trips of every message conversion, and the decoders' validation (no node needed)."""

import math
import re

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from sensor_msgs.msg import PointField

from rover_kinoplan.config import RoverConfig
from rover_kinoplan.errors import TerrainError
from rover_kinoplan.ros import conversions as cv
from rover_kinoplan.types import PlanStats, TRAJECTORY_COLUMNS

pytestmark = pytest.mark.timeout(60)
LIMITS = cv.CloudLimits(frame='map', bin_resolution=0.1, max_cells=1_000_000)


def _trajectory(n=40, dt=0.01):
    """A curved drive that starts and ends at rest; columns TRAJECTORY_COLUMNS."""
    t = np.arange(n) * dt
    tr = np.zeros((n, len(TRAJECTORY_COLUMNS)))
    tr[:, 0] = t
    s = np.sin(np.pi * t / t[-1])
    tr[:, 7] = 0.4 * s                       # v
    tr[:, 8] = 0.2 * s                       # omega
    tr[:, 4] = np.cumsum(tr[:, 8]) * dt + 0.3
    tr[:, 1] = 1.0 + np.cumsum(tr[:, 7] * np.cos(tr[:, 4])) * dt
    tr[:, 2] = 2.0 + np.cumsum(tr[:, 7] * np.sin(tr[:, 4])) * dt
    tr[:, 3] = 0.35
    tr[:, 9:15] = np.linspace(-30, 30, 6)[None, :] * s[:, None]
    tr[-1, 7:9] = 1e-9                       # "at rest" within tolerance, not exactly 0
    return tr


def test_path_round_trip_stamps_yaw_and_terrain_z():
    tr = _trajectory()
    start = Time(sec=100, nanosec=900_000_000)
    path = cv.trajectory_to_path(tr, frame='map', start=start,
                                 height=lambda x, y: 0.1 * np.asarray(x))
    assert path.header.frame_id == 'map' and len(path.poses) == len(tr)
    assert all(p.header.frame_id == 'map' for p in path.poses)
    back = cv.path_to_arrays(path)
    np.testing.assert_allclose(back[:, 0], tr[:, 0], atol=1e-9)        # stamps = planned times
    np.testing.assert_allclose(back[:, 1:3], tr[:, 1:3], atol=1e-12)
    np.testing.assert_allclose(back[:, 3], 0.1 * tr[:, 1], atol=1e-12)  # z from the terrain
    np.testing.assert_allclose(np.unwrap(back[:, 4]), tr[:, 4], atol=1e-9)
    q = path.poses[5].pose.orientation
    assert q.x == 0.0 and q.y == 0.0 and math.isclose(q.z ** 2 + q.w ** 2, 1.0, abs_tol=1e-12)
    # stamp arithmetic carries nanoseconds into seconds
    assert (path.poses[-1].header.stamp.sec, path.poses[-1].header.stamp.nanosec) == \
        (101, 290_000_000)


def test_joint_trajectory_round_trip_and_jtc_rules():
    tr = _trajectory()
    rover = RoverConfig()
    msg = cv.trajectory_to_joint_trajectory(tr, rover)
    assert list(msg.joint_names) == [f'wheel_{w}_joint' for w in ('fl', 'fr', 'ml', 'mr', 'rl',
                                                                  'rr')]
    # the default motion message is what stock JTC accepts: no effort field at all
    assert cv.check_joint_trajectory(msg, allow_effort=False) == []
    assert all(len(p.effort) == 0 for p in msg.points)
    a = cv.joint_trajectory_to_arrays(msg)
    np.testing.assert_allclose(a['t'], tr[:, 0], atol=1e-9)
    assert (np.diff(a['t']) > 0).all()
    rates = cv.wheel_rates(tr, rover)
    np.testing.assert_allclose(a['velocities'][:-1], rates[:-1], atol=1e-12)
    assert (a['velocities'][-1] == 0.0).all()
    # left/right rates reproduce v and omega: v = R (wl + wr)/2, omega = R (wr - wl)/d
    wl, wr = rates[:, 0], rates[:, 1]
    np.testing.assert_allclose(rover.wheel_radius * (wl + wr) / 2, tr[:, 7], atol=1e-12)
    np.testing.assert_allclose(rover.wheel_radius * (wr - wl) / rover.track, tr[:, 8],
                               atol=1e-12)
    # positions integrate the rates (trapezoid rule), from 0 without start angles
    np.testing.assert_allclose(a['positions'][0], 0.0, atol=0)
    np.testing.assert_allclose(a['positions'][-1, 0],
                               np.trapezoid(rates[:, 0], tr[:, 0]), rtol=1e-9)
    # effort=True is the old (JTC-rejected) layout, kept for callers that want it
    old = cv.trajectory_to_joint_trajectory(tr, rover, effort=True)
    assert any('effort' in p for p in cv.check_joint_trajectory(old, allow_effort=False))


def test_joint_trajectory_names_start_angles_and_stamp():
    tr = _trajectory()
    rover = RoverConfig()
    names = [f'j{k}' for k in range(6)]
    q0 = np.array([0.5, -1.0, 2.0, 3.0, -4.0, 10.0])
    msg = cv.trajectory_to_joint_trajectory(tr, rover, joint_names=names, start_positions=q0,
                                            stamp=Time(sec=7, nanosec=5))
    assert list(msg.joint_names) == names
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (7, 5)
    assert cv.check_joint_trajectory(msg, names, allow_effort=False) == []
    a = cv.joint_trajectory_to_arrays(msg)
    np.testing.assert_allclose(a['positions'][0], q0, atol=0)        # continue from q0
    rates = cv.wheel_rates(tr, rover)
    for j in range(6):                                                 # then integrate
        np.testing.assert_allclose(a['positions'][:, j] - q0[j], [
            np.trapezoid(rates[:k + 1, j], tr[:k + 1, 0]) for k in range(len(tr))],
            atol=1e-12)
    # left (even index) and right wheels differ on a curve
    assert not np.allclose(a['positions'][-1, 0] - q0[0], a['positions'][-1, 1] - q0[1])
    # known angles by name; a joint never seen starts at 0
    angles, missing = cv.start_angles(names, {'j0': 1.5, 'j3': -2.0, 'other': 9.0})
    np.testing.assert_array_equal(angles, [1.5, 0, 0, -2.0, 0, 0])
    assert missing == ['j1', 'j2', 'j4', 'j5']


def test_effort_trajectory_carries_only_the_torques():
    tr = _trajectory()
    names = [f'j{k}' for k in range(6)]
    eff = cv.trajectory_to_effort_trajectory(tr, joint_names=names, stamp=Time(sec=7))
    assert list(eff.joint_names) == names and eff.header.stamp.sec == 7
    assert all(len(p.positions) == 0 and len(p.velocities) == 0 and len(p.effort) == 6
               for p in eff.points)
    a = cv.joint_trajectory_to_arrays(eff)
    np.testing.assert_allclose(a['effort'], tr[:, 9:15], atol=1e-12)
    # same time_from_start as the motion message
    jt = cv.trajectory_to_joint_trajectory(tr, RoverConfig(), joint_names=names)
    np.testing.assert_array_equal(a['t'], cv.joint_trajectory_to_arrays(jt)['t'])
    with pytest.raises(ValueError, match='torque columns'):
        cv.trajectory_to_effort_trajectory(tr, joint_names=names[:4])


def test_joint_trajectory_drops_repeated_times_and_single_point():
    tr = _trajectory(10)
    tr[4, 0] = tr[3, 0]                      # duplicate time stamp
    msg = cv.trajectory_to_joint_trajectory(tr, RoverConfig())
    assert len(msg.points) == 9 and cv.check_joint_trajectory(msg) == []
    one = cv.trajectory_to_joint_trajectory(tr[:1], RoverConfig())
    assert len(one.points) == 1 and cv.check_joint_trajectory(one) == []


def test_jtc_check_catches_each_rule():
    msg = cv.trajectory_to_joint_trajectory(_trajectory(5), RoverConfig())
    msg.points[-1].velocities = [0.1] * 6
    assert any('last point' in p for p in cv.check_joint_trajectory(msg))
    msg = cv.trajectory_to_joint_trajectory(_trajectory(5), RoverConfig())
    msg.points[2].time_from_start = msg.points[1].time_from_start
    assert any('strictly increasing' in p for p in cv.check_joint_trajectory(msg))
    msg.joint_names = msg.joint_names[:5]
    assert any('positions size' in p for p in cv.check_joint_trajectory(msg))


def test_plan_result_layout_round_trip():
    stats = PlanStats(subgoals_processed=12, subgoals_on_path=5, subgoals_not_reached=3,
                      cells_expanded=99, sim_steps=12345)
    st = cv.plan_result_status(0, '', planning_time_s=1.25, stats=stats, terrain_stamp='7.5',
                               request_id=4, goal_stamp='12.000000003')
    assert st.name == 'rover_kinoplan: plan' and st.level == st.OK
    v = cv.status_values(st)
    assert v['error_code'] == 0 and v['planning_time_s'] == 1.25
    assert (v['subgoals_processed'], v['subgoals_on_path'], v['subgoals_not_reached']) == \
        (12, 5, 3)
    assert v['terrain_stamp'] == '7.5' and v['goal_stamp'] == '12.000000003'
    err = cv.plan_result_status(208, 'no path', planning_time_s=0.1)
    assert err.level == err.ERROR and err.message == 'no path'
    assert cv.status_values(err)['status'] == 'NO_VALID_PATH'


def test_progress_and_node_diagnostics():
    st = cv.progress_status({'elapsed_s': 2.5, 'subgoals_processed': 7,
                             'subgoals_not_reached': 2, 'best_cost_to_go_m': 3.25}, 9)
    v = cv.status_values(st)
    assert v == {'request_id': 9, 'elapsed_s': 2.5, 'subgoals_processed': 7,
                 'subgoals_not_reached': 2, 'best_cost_to_go_m': 3.25}
    arr = cv.node_diagnostics({'rejected_maps': 3, 'busy': True}, Time(sec=1))
    assert arr.status[0].name == 'rover_kinoplan: node'
    assert cv.status_values(arr.status[0]) == {'rejected_maps': 3, 'busy': True}


def test_markers_round_trip_with_deleteall_first():
    from rover_kinoplan.terrain import build_terrain
    labels = np.zeros((20, 30), dtype=np.int32)
    labels[5:8, 10:14] = 1
    terrain = build_terrain(np.zeros((20, 30)), 0.1, (1.0, 2.0), labels=labels,
                            classes={1: {'name': 'ice', 'mu_static': 0.0, 'mu_kinetic': 0.0}})
    tree = {'subgoals': np.array([[1.5, 2.5, 0.3], [2.0, 2.2, -2.0]]),
            'reached': np.array([[1.5, 2.5, 0.3]]), 'unreached': np.zeros((0, 3))}
    msg = cv.tree_to_markers(tree, frame='map', stamp=Time(), height=terrain.grid.height,
                             regions=terrain.regions, resolution=0.1, origin=(1.0, 2.0))
    assert msg.markers[0].action == msg.markers[0].DELETEALL
    back = cv.markers_to_tree(msg)
    for k in cv.TREE_KEYS:
        np.testing.assert_allclose(back[k], tree[k].reshape(-1, 3), atol=1e-9)
    assert len(back['regions']) == 12
    np.testing.assert_allclose(back['regions'].min(axis=0), [2.0, 2.5], atol=1e-9)


def _ramp(ny=12, nx=17):
    """An asymmetric ramp: z rises 0.1 per column (+x) and 0.01 per row (+y)."""
    ii, jj = np.mgrid[0:ny, 0:nx]
    return 0.1 * jj + 0.01 * ii


@pytest.mark.parametrize('transpose,flip', [(False, False), (True, False), (False, True),
                                            (True, True)])
def test_organised_cloud_ramp_arrives_unmirrored(transpose, flip):
    z = _ramp()
    msg = cv.grid_to_cloud(z, 0.2, (3.0, -1.0), stamp=(5, 7), transpose=transpose,
                           flip_rows=flip)
    out = cv.cloud_to_arrays(msg, LIMITS)
    np.testing.assert_allclose(out.elevation, z, atol=1e-6)
    assert out.resolution == pytest.approx(0.2, abs=1e-6)
    assert out.origin == pytest.approx((3.0, -1.0), abs=1e-6)
    assert out.stamp == (5, 7) and out.organised and out.labels is None


def test_unorganised_cloud_is_binned():
    rng = np.random.default_rng(1)
    xy = rng.uniform([0, 0], [2, 1], size=(20000, 2))
    pts = np.column_stack([xy, 0.5 * xy[:, 0] + 0.25 * xy[:, 1]])
    out = cv.cloud_to_arrays(cv.points_to_cloud(pts), LIMITS)
    assert not out.organised and out.resolution == 0.1
    assert out.elevation.shape == (11, 21)
    gx = out.origin[0] + 0.1 * np.arange(21)
    gy = out.origin[1] + 0.1 * np.arange(11)
    want = 0.5 * gx[None, :] + 0.25 * gy[:, None]
    ok = np.isfinite(out.elevation)
    assert ok.mean() > 0.95
    # a bin's mean height differs from its centre's plane height by less than the slope
    # times the half cell
    assert np.abs(out.elevation[ok] - want[ok]).max() < 0.5 * 0.1 * 0.75 + 1e-6


def test_property_fields_become_region_classes():
    z = np.zeros((10, 10))
    mu = np.full((10, 10), 0.8)
    mu[:, 5:] = 0.0
    stiff = np.zeros((10, 10))
    stiff[:3] = 3.0e4
    msg = cv.grid_to_cloud(z, 0.1, extra={'mu_static': mu, 'mu_kinetic': 0.75 * mu,
                                          'stiffness': stiff,
                                          'damping': np.full((10, 10), 800.0)})
    out = cv.cloud_to_arrays(msg, LIMITS)
    assert len(out.classes) == 4
    from rover_kinoplan.terrain import build_terrain
    t = build_terrain(out.elevation, out.resolution, out.origin, labels=out.labels,
                      classes=out.classes)
    np.testing.assert_allclose(t.regions.mu_static, mu)
    np.testing.assert_allclose(t.regions.mu_kinetic, 0.75 * mu)
    assert t.regions.deformable_mask[:3].all() and not t.regions.deformable_mask[3:].any()
    # per-cell stiffness [N/m] and damping [N*s/m] stand for a cell area r^2 of soil
    np.testing.assert_allclose(t.regions.soil_modulus[:3], 3.0e4 / 0.1 ** 2)
    np.testing.assert_allclose(t.regions.soil_damping[:3], 800.0 / 0.1 ** 2)
    assert (t.regions.soil_modulus[3:] == 0).all()


def _cloud(**change):
    msg = cv.grid_to_cloud(_ramp(), 0.1)
    for k, v in change.items():
        setattr(msg, k, v)
    return msg


def _bad_field(name, datatype):
    msg = _cloud()
    msg.fields = [PointField(name=f.name, offset=f.offset,
                             datatype=datatype if f.name == name else f.datatype, count=1)
                  for f in msg.fields]
    return msg


def _nan_xy():
    z = _ramp()
    msg = cv.grid_to_cloud(z, 0.1)
    a = np.frombuffer(bytes(msg.data), dtype='<f4').copy().reshape(z.shape + (3,))
    a[2, 3, 0] = np.nan
    msg.data = a.tobytes()
    return msg


def _header(frame):
    msg = _cloud()
    msg.header.frame_id = frame
    return msg


BAD_CLOUDS = {
    'empty frame_id': (lambda: _header(''), 'frame_id is empty'),
    'wrong frame_id': (lambda: _header('odom'), 'differs from the global frame'),
    'zero width': (lambda: _cloud(width=0, data=b''), 'zero size'),
    'zero height': (lambda: _cloud(height=0, data=b''), 'zero size'),
    'data length': (lambda: _cloud(data=bytes(_cloud().data)[:-4]), 'data length'),
    'missing z': (lambda: _cloud(fields=_cloud().fields[:2]), "required field 'z' missing"),
    'non-float x': (lambda: _bad_field('x', PointField.FLOAT64), "field 'x' must be one FLOAT32"),
    'big endian': (lambda: _cloud(is_bigendian=True), 'big-endian'),
    'too many cells': (lambda: cv.grid_to_cloud(np.zeros((1001, 1001)), 0.1), 'exceed'),
    'all NaN': (lambda: cv.grid_to_cloud(np.full((5, 5), np.nan), 0.1), 'every z is NaN'),
    'non-finite x/y': (_nan_xy, 'non-finite values in x/y'),
    'zero resolution': (lambda: cv.grid_to_cloud(_ramp(), 0.0), 'resolution'),
}


def _grid_map_cloud(res, mask, origin=(1.0, -2.0), roll=0, seed=0):
    """A cloud as grid_map's ``GridMapRosConverter::toPointCloud`` writes it: height 1, one
    point per valid cell only, at the cell centre (k + 0.5) res from the map's corner, a
    ``variance`` layer as an extra field, points in the map's storage order (column-major
    from the max-x/max-y corner), rotated by the circular buffer's start index.

    :return: (message, expected (ny, nx) elevation with NaN at invalid cells)
    """
    ny, nx = mask.shape
    ii, jj = np.mgrid[0:ny, 0:nx]
    z = 0.3 * np.sin(ii / 3.0) + 0.02 * jj + 0.001 * ii * jj     # no symmetry to hide a flip
    x = origin[0] + (jj + 0.5) * res
    y = origin[1] + (ii + 0.5) * res
    order = np.arange(ny * nx).reshape(ny, nx)[::-1, ::-1].T.ravel()   # grid_map's layout
    order = np.roll(order, roll)
    keep = order[mask.ravel()[order]]
    pts = np.column_stack([x.ravel()[keep], y.ravel()[keep], z.ravel()[keep]])
    var = np.random.default_rng(seed).uniform(0.0, 0.01, len(keep))
    msg = cv.points_to_cloud(pts, extra={'variance': var})
    want = np.where(mask, z.astype(np.float32).astype(np.float64), np.nan)
    return msg, want


def _irregular_mask(ny, nx, seed):
    rng = np.random.default_rng(seed)
    mask = rng.uniform(size=(ny, nx)) < 0.7
    mask[:, 0] = mask[0, :] = mask[-1, :] = mask[:, -1] = False     # invalid border too
    mask[ny // 2, 1] = mask[1, nx // 2] = mask[-2, nx // 3] = mask[ny // 3, -2] = True
    mask[ny // 3: ny // 2, nx // 3: nx // 2] = False                 # a hole
    return mask


@pytest.mark.parametrize('res,roll', [(0.05, 0), (0.05, 137), (0.1, 0), (0.1, 391)])
def test_grid_map_style_cloud_keeps_every_cell(res, roll):
    """Unorganised cell centres at (k + 0.5) res: each point becomes its own cell with its
    exact height, at the cloud's own spacing (not node.terrain_resolution) and offset."""
    mask = _irregular_mask(23, 31, seed=int(res * 100) + roll)
    msg, want = _grid_map_cloud(res, mask, roll=roll)
    assert msg.height == 1 and [f.name for f in msg.fields] == ['x', 'y', 'z', 'variance']
    limits = cv.CloudLimits(frame='map', bin_resolution=0.1, max_cells=1_000_000)
    out = cv.cloud_to_arrays(msg, limits)
    # every valid cell known, with its exact (float32) height; nothing else known
    known = np.isfinite(out.elevation)
    assert known.sum() == mask.sum()
    assert out.resolution == pytest.approx(res, rel=1e-6)
    # sample [0, 0] is the centre of the first column/row holding a valid cell
    assert out.origin == pytest.approx((1.0 + 1.5 * res, -2.0 + 1.5 * res), abs=1e-6)
    sub = want[1:-1, 1:-1]
    assert out.elevation.shape == sub.shape
    np.testing.assert_array_equal(known, mask[1:-1, 1:-1])
    np.testing.assert_array_equal(out.elevation[known], sub[known])
    assert not out.organised and out.lattice and out.labels is None   # variance ignored


def test_grid_map_style_cloud_far_from_the_origin():
    """Float32 rounding of coordinates 300 m out still counts as on the lattice."""
    mask = _irregular_mask(40, 50, seed=4)
    msg, want = _grid_map_cloud(0.05, mask, origin=(312.4, -287.65), roll=11)
    out = cv.cloud_to_arrays(msg, LIMITS)
    assert np.isfinite(out.elevation).sum() == mask.sum()
    assert out.resolution == pytest.approx(0.05, rel=1e-5)
    np.testing.assert_array_equal(np.isfinite(out.elevation), mask[1:-1, 1:-1])
    np.testing.assert_array_equal(out.elevation[mask[1:-1, 1:-1]],
                                  want[1:-1, 1:-1][mask[1:-1, 1:-1]])
    assert out.lattice


@pytest.mark.parametrize('shift', [(0.3, 0.0), (0.0, 0.37), (0.3, 0.37), (0.0, 0.005)])
def test_off_lattice_clouds_are_binned(shift):
    """Points off a square lattice (every other column or row shifted by 0.3 or 0.37 of the
    spacing, or by 5 x the tolerance) are binned at node.terrain_resolution as before."""
    ii, jj = np.mgrid[0:20, 0:30]
    x = (jj + 0.5) * 0.05 + shift[0] * 0.05 * (jj % 2)
    y = (ii + 0.5) * 0.05 + shift[1] * 0.05 * (ii % 2)
    pts = np.column_stack([x.ravel(), y.ravel(), 0.1 * x.ravel()])
    out = cv.cloud_to_arrays(cv.points_to_cloud(pts), LIMITS)
    assert not getattr(out, 'lattice', False) and out.resolution == 0.1


def test_rectangular_and_sparse_lattices_are_binned():
    # 0.05 m along x, 0.1 m along y: not a square lattice (a 0.05 m one with every other row
    # empty would make stripes of unknown cells)
    ii, jj = np.mgrid[0:10, 0:20]
    pts = np.column_stack([0.05 * jj.ravel(), 0.1 * ii.ravel(), np.zeros(200)])
    out = cv.cloud_to_arrays(cv.points_to_cloud(pts), LIMITS)
    assert not getattr(out, 'lattice', False) and out.resolution == 0.1
    # points quantised to 1 cm but far sparser than that (under LATTICE_MIN_FILL)
    rng = np.random.default_rng(3)
    xy = np.round(rng.uniform(0, 2, size=(2000, 2)), 2)
    out = cv.cloud_to_arrays(cv.points_to_cloud(np.column_stack([xy, xy[:, 0]])), LIMITS)
    assert not getattr(out, 'lattice', False) and out.resolution == 0.1
    # the same points shifted half a cell, as the issue compares: on the lattice, every cell
    mask = _irregular_mask(12, 14, seed=9)
    msg, _ = _grid_map_cloud(0.1, mask, origin=(0.05, 0.05))
    out = cv.cloud_to_arrays(msg, LIMITS)
    assert np.isfinite(out.elevation).sum() == mask.sum()


def _points(x, y, z=0.0):
    return cv.points_to_cloud(np.array([[x, y, z], [x + 0.1, y + 0.1, z]]))


def _occupancy(resolution=0.2, origin=(0.0, 0.0)):
    return cv.mask_to_occupancy(np.zeros((4, 5), dtype=bool), resolution, origin)


def _z(value):
    z = _ramp()
    z[3, 4] = value
    return cv.grid_to_cloud(z, 0.1)


#: extreme values (plain text expected in the message): TerrainError naming the field and the bound, never an internal error
EXTREME = {
    'organised x = +3e38': (lambda: cv.grid_to_cloud(_ramp(), 0.1, (3e38, 0.0)),
                            '|x| = 3e+38 m exceeds the bound 1e+06 m'),
    'organised x = -3e38': (lambda: cv.grid_to_cloud(_ramp(), 0.1, (-3e38, 0.0)),
                            '|x| = 3e+38 m exceeds the bound 1e+06 m'),
    'organised y = 2e6': (lambda: cv.grid_to_cloud(_ramp(), 0.1, (0.0, 2e6)),
                          '|y| = 2e+06 m exceeds the bound 1e+06 m'),
    'organised x = 1e300': (lambda: cv.grid_to_cloud(_ramp(), 0.1, (1e300, 0.0)),
                            'non-finite values in x/y'),     # float32 on the wire: inf
    'organised z = 1e300': (lambda: _z(1e300), 'z contains +-inf'),
    'organised z = 3e38': (lambda: _z(3e38), '|z| = 3e+38 m exceeds the bound 1e+06 m'),
    'organised resolution 1e-30': (lambda: cv.grid_to_cloud(_ramp(), 1e-30),
                                   'lattice resolution (x) 1e-30 m must be finite and within '
                                   '[0.001, 100] m'),
    'organised resolution 1e30': (lambda: cv.grid_to_cloud(_ramp(), 1e30),
                                  'lattice resolution (x) 1e+30 m must be finite and within '
                                  '[0.001, 100] m'),
    'unorganised x = +3e38': (lambda: _points(3e38, 0.0), '|x| = 3e+38 m exceeds the bound'),
    'unorganised x = -3e38': (lambda: _points(-3e38, 0.0), '|x| = 3e+38 m exceeds the bound'),
    'unorganised y = 1e300': (lambda: _points(0.0, 1e300), 'non-finite values in x/y'),
    'unorganised z = 3e38': (lambda: _points(0.0, 0.0, 3e38),
                             '|z| = 3e+38 m exceeds the bound 1e+06 m'),
    # points 1e-30 apart bin into a single 0.1 m cell
    'unorganised spacing 1e-30': (
        lambda: cv.points_to_cloud(np.column_stack([np.arange(9) % 3 * 1e-30,
                                                    np.arange(9) // 3 * 1e-30, np.zeros(9)])),
        'binning at 0.1 m gives 1 x 1 cells, need at least 2 x 2'),
    'unorganised spacing 1e30': (
        lambda: cv.points_to_cloud(np.column_stack([np.arange(9) % 3 * 1e30,
                                                    np.arange(9) // 3 * 1e30, np.zeros(9)])),
        '|x| = 2e+30 m exceeds the bound 1e+06 m'),
}


@pytest.mark.parametrize('case', sorted(EXTREME))
def test_extreme_cloud_values_rejected_with_one_short_line(case):
    make, text = EXTREME[case]
    with pytest.raises(TerrainError, match=re.escape(text)) as info:
        cv.cloud_to_arrays(make(), LIMITS)
    m = info.value.message
    assert '\n' not in m and len(m) < 200 and 'internal' not in m
    assert m.startswith('terrain cloud: ')


@pytest.mark.parametrize('change,text', [
    ({'resolution': 1e-30}, r'info.resolution 1e-30 m must be finite and within \[0.001, 100\] m'),
    ({'resolution': 1e30}, r'info.resolution 1e\+30 m must be finite and within \[0.001, 100\] m'),
    ({'resolution': 5e-4}, r'info.resolution 0.0005 m must be finite'),
    ({'resolution': float('inf')}, r'info.resolution inf m must be finite'),
    ({'origin': (1e300, 0.0)}, r'\|info.origin.position.x\| = 1e\+300 m exceeds the bound 1e\+06 m'),
    ({'origin': (0.0, -3e38)}, r'\|info.origin.position.y\| = 3e\+38 m exceeds the bound 1e\+06 m'),
])
def test_extreme_occupancy_grid_rejected_with_one_short_line(change, text):
    with pytest.raises(TerrainError, match=text) as info:
        cv.occupancy_to_mask(_occupancy(**change), 'map', 10_000)
    m = info.value.message
    assert '\n' not in m and len(m) < 200 and m.startswith('traversability grid: ')


def test_bounds_themselves_are_accepted():
    lo, hi = 1e-3, 100.0                    # the documented range (docs/DESIGN.md §6.4)
    assert cv.cloud.RESOLUTION_RANGE == (lo, hi) and cv.cloud.COORD_LIMIT == 1e6
    for r in (lo, hi):
        m = cv.occupancy_to_mask(_occupancy(r, (1e6, -1e6)), 'map', 10_000)
        assert m.resolution == pytest.approx(r, rel=1e-6)
    out = cv.cloud_to_arrays(cv.grid_to_cloud(np.full((3, 3), -1e6), 100.0, (-1e5, 2e5)),
                             LIMITS)
    assert out.resolution == pytest.approx(100.0) and out.elevation.min() == -1e6
    for r in (lo, hi):          # spacings measured on float32 points, a little off the bound
        out = cv.cloud_to_arrays(cv.grid_to_cloud(_ramp(), r, (0.5, -0.25)), LIMITS)
        assert out.resolution == pytest.approx(r, rel=1e-3)
        mask = _irregular_mask(12, 14, seed=2)
        msg, want = _grid_map_cloud(r, mask, origin=(0.5, -0.25))
        out = cv.cloud_to_arrays(msg, LIMITS)
        assert out.lattice and out.resolution == pytest.approx(r, rel=1e-3)
        assert np.isfinite(out.elevation).sum() == mask.sum()


@pytest.mark.parametrize('case', sorted(BAD_CLOUDS))
def test_bad_cloud_rejected_with_clear_message(case):
    make, text = BAD_CLOUDS[case]
    with pytest.raises(TerrainError, match=text) as info:
        cv.cloud_to_arrays(make(), LIMITS)
    assert '\n' not in info.value.message


def test_occupancy_round_trip_and_resampling():
    blocked = np.zeros((8, 10), dtype=bool)
    blocked[2:4, 6:9] = True
    msg = cv.mask_to_occupancy(blocked, 0.2, (1.0, 1.0))
    m = cv.occupancy_to_mask(msg, 'map', 10_000)
    np.testing.assert_array_equal(m.blocked, blocked)
    on = m.on_grid((16, 20), 0.1, (1.0, 1.0))            # twice as fine
    np.testing.assert_array_equal(on, np.repeat(np.repeat(blocked, 2, 0), 2, 1))
    msg.info.resolution = float('nan')
    with pytest.raises(TerrainError, match='resolution'):
        cv.occupancy_to_mask(msg, 'map', 10_000)
    msg = cv.mask_to_occupancy(blocked, 0.2)
    msg.data = msg.data[:-1]
    with pytest.raises(TerrainError, match='data length'):
        cv.occupancy_to_mask(msg, 'map', 10_000)


def test_trajectory_rebuilt_from_published_messages():
    tr = _trajectory()
    rover = RoverConfig()
    path = cv.trajectory_to_path(tr, frame='map', start=Time(sec=3))
    jt = cv.trajectory_to_joint_trajectory(tr, rover, start_positions=np.full(6, 3.0))
    eff = cv.trajectory_to_effort_trajectory(tr)
    back = cv.messages_to_trajectory(path, jt, rover, eff)
    cols = [TRAJECTORY_COLUMNS.index(c) for c in ('t', 'x', 'y', 'z', 'v', 'omega')]
    np.testing.assert_allclose(back[:-1, cols], tr[:-1, cols], atol=1e-9)
    np.testing.assert_allclose(back[:, 9:15], tr[:, 9:15], atol=1e-12)
    np.testing.assert_allclose(np.unwrap(back[:, 4]), tr[:, 4], atol=1e-9)
    assert (back[:, 5:7] == 0).all()                      # roll, pitch are not published


def test_joint_trajectory_with_simulated_wheel_motion():
    # the node passes the simulated wheel angles and rates (planning/wheel_motion.py):
    # positions = start angles + simulated angles, velocities = simulated rates, row for row
    traj = _trajectory()
    n = len(traj)
    rng = np.random.default_rng(3)
    rates = rng.uniform(0.5, 3.0, (n, 6))
    angles = np.cumsum(rates, axis=0) * 0.01
    q0 = np.arange(6) * 0.5
    msg = cv.trajectory_to_joint_trajectory(traj, RoverConfig(), start_positions=q0,
                                            simulated=(angles, rates))
    a = cv.joint_trajectory_to_arrays(msg)
    np.testing.assert_allclose(a['positions'], q0 + angles, atol=0)
    np.testing.assert_allclose(a['velocities'][:-1], rates[:-1], atol=0)
    assert (a['velocities'][-1] == 0).all()
    assert cv.check_joint_trajectory(msg, allow_effort=False) == []
    with pytest.raises(ValueError, match='simulated wheel motion of shape'):
        cv.trajectory_to_joint_trajectory(traj, RoverConfig(), simulated=(angles[1:], rates))
