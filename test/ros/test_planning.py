"""Planning through the node with the real planner on small terrains (6 m x 6 m flat).

Outcomes come from the real planner; a spy wrapping it records what the node passed and
injects the one internal exception (200).
"""

import math
import threading
import time

import numpy as np
import pytest
from nav_msgs.srv import GetPlan

from test.ros.harness import Harness, Spy, pose, request
from rover_kinoplan.ros import conversions as cv

pytestmark = pytest.mark.timeout(240)
START, GOAL = (1.5, 3.0, 0.0), (3.5, 3.0, 0.0)
BOOM_X = 3.25


def flat(n=61, r=0.1, stamp=(1, 0), z=0.0):
    return cv.grid_to_cloud(np.full((n, n), z), r, (0.0, 0.0), stamp=stamp)


@pytest.fixture(scope='module')
def spy():
    return Spy(boom_x=BOOM_X)


@pytest.fixture(scope='module')
def h(domain_id, spy):
    with Harness(domain_id, overrides={'node.default_scenario': '',
                                       'planner.time_limit': 60.0},
                 planner_factory=spy) as harness:
        assert harness.send_terrain(flat())
        yield harness


@pytest.fixture
def fresh(h):
    """Flat terrain, no traversability mask, default time limit, cleared outputs."""
    from rclpy.parameter import Parameter
    h.node.set_parameters([Parameter('planner.time_limit', value=60.0)])
    h.send_traversability(cv.mask_to_occupancy(np.zeros((2, 2), bool), 3.0))
    assert h.send_terrain(flat())
    for k in h.got:
        h.clear(k)
    return h


def plan_ok(h, start=START, goal=GOAL, tol=0.0):
    req = request(pose(*start), pose(*goal), tol)
    resp, res = h.plan(req, timeout=180.0)
    assert res['error_code'] == 0, res
    assert len(resp.plan.poses) > 0
    return req, resp, res


def test_success_publishes_path_trajectory_tree_and_result(fresh):
    h = fresh
    req, resp, res = plan_ok(h)
    assert res['level'] == b'\x00' and res['message'] == ''
    assert res['subgoals_on_path'] >= 1 and res['planning_time_s'] > 0
    assert res['terrain_source'] == 'cloud' and res['terrain_stamp'] == '1.000000000'
    # issue 13 item 5: what mission software needs to decide whether to execute: the plan's
    # own margins to its bounds, the search model's clearance margin and the tracking law
    # (the same object result.json carries)
    import json

    from rover_kinoplan.config.tracking import tracking_law
    law = json.loads(res['tracking_law'])
    assert law == tracking_law(h.node.config), law
    assert law['name'] == 'kanayama_pi_v4'
    for k in ('roll', 'pitch', 'yaw_rate', 'torque'):
        assert 0.0 <= res[f'margin_{k}'] <= 1.0, (k, res)
    assert res['margin_roll'] < 0.05 and res['margin_pitch'] < 0.05     # flat ground
    assert res['margin_torque'] > 0.0                                   # it drove
    assert res['clearance_margin_m'] == h.node.config.planner.clearance_margin
    arr = cv.path_to_arrays(resp.plan)
    assert resp.plan.header.frame_id == 'map'
    assert (np.diff(arr[:, 0]) >= 0).all()                       # stamps = planned times
    assert np.hypot(arr[-1, 1] - GOAL[0], arr[-1, 2] - GOAL[1]) <= \
        h.node.config.planner.goal_tolerance_xy + 1e-6
    np.testing.assert_allclose(arr[:, 3], 0.0, atol=1e-9)        # z from the flat terrain
    latched = h.wait_for(lambda: h.messages('plan'), 10.0, '~/plan')[-1]
    assert len(latched.poses) == len(resp.plan.poses)
    assert h.execute().success
    jt = h.wait_for(lambda: h.messages('wheel_trajectory'), 10.0, 'trajectory')[-1]
    assert cv.check_joint_trajectory(jt, allow_effort=False) == []
    eff = h.wait_for(lambda: h.messages('wheel_effort_trajectory'), 10.0, 'efforts')[-1]
    a = cv.joint_trajectory_to_arrays(eff)
    assert a['effort'].shape[1] == 6
    assert np.abs(a['effort']).max() <= h.node.config.rover.u_max + 1e-9
    tree = h.wait_for(lambda: h.messages('search_tree'), 10.0, 'search tree')[-1]
    assert tree.markers[0].action == tree.markers[0].DELETEALL
    assert len(cv.markers_to_tree(tree)['subgoals']) >= 1
    d = h.node.diagnostics_values()
    assert d['last_error_code'] == 0 and d['plans_served'] >= 1


def test_plan_result_carries_the_planner_s_own_check_when_it_runs(fresh):
    from rclpy.parameter import Parameter
    h = fresh
    _, _, res = plan_ok(h)
    assert not any(k.startswith('robust_') for k in res)          # off by default
    h.node.set_parameters([Parameter('planner.robust_trials', value=3)])
    try:
        _, _, res = plan_ok(h)
    finally:
        h.node.set_parameters([Parameter('planner.robust_trials', value=0)])
    from rover_kinoplan.planning.robustness import CHECK_SEED
    assert res['robust_trials'] == 3 and res['robust_trials_run'] == 3, res
    assert res['robust_seed'] == CHECK_SEED
    # a 2 m straight on flat ground: every perturbed world reaches the goal, on track
    assert res['robust_success_rate'] == 1.0 and res['robust_hard_violation_rate'] == 0.0
    assert 0.0 <= res['robust_cross_track_max_m'] < 0.1
    assert res['robust_slip_peak_ratio_max'] >= 0.0


def test_start_equals_goal_is_a_trivial_success(fresh):
    req, resp, res = plan_ok(fresh, START, START)
    assert len(resp.plan.poses) <= 2
    assert fresh.execute().success
    jt = fresh.wait_for(lambda: fresh.messages('wheel_trajectory'), 10.0, 'trajectory')[-1]
    assert cv.check_joint_trajectory(jt) == []
    assert all(v == 0.0 for v in jt.points[-1].velocities)


@pytest.mark.parametrize('start,goal,code,text', [
    ((-2.0, 3.0, 0.0), GOAL, 203, 'start'),
    (START, (3.0, 9.0, 0.0), 204, 'goal'),
])
def test_outside_map(fresh, start, goal, code, text):
    resp, res = fresh.plan(request(pose(*start), pose(*goal)))
    assert res['error_code'] == code and text in res['message'] and not resp.plan.poses
    plan_ok(fresh)                                              # still serving


def _mask(cells):
    m = np.zeros((60, 60), dtype=bool)
    for (i0, i1, j0, j1) in cells:
        m[i0:i1, j0:j1] = True
    return cv.mask_to_occupancy(m, 0.1)


@pytest.mark.parametrize('which,code', [('start', 205), ('goal', 206)])
def test_start_or_goal_in_obstacle(fresh, which, code):
    x = START[0] if which == 'start' else GOAL[0]
    j = int(x / 0.1)
    assert fresh.send_traversability(_mask([(27, 34, j - 3, j + 3)]))
    resp, res = fresh.plan(request(pose(*START), pose(*GOAL)))
    assert res['error_code'] == code, res
    assert which in res['message'] and not resp.plan.poses
    assert fresh.send_traversability(_mask([]))
    plan_ok(fresh)                                              # still serving


def test_enclosed_goal_is_208_within_budget(fresh):
    assert fresh.send_terrain(flat(n=81, stamp=(4, 0)))           # 8 m x 8 m
    # a closed 0.2 m thick wall around x 3..6, y 2.5..5.5; the goal inside has 1.3 m clearance
    ring = [(25, 27, 30, 60), (53, 55, 30, 60), (25, 55, 30, 32), (25, 55, 58, 60)]
    m = np.zeros((80, 80), dtype=bool)
    for (i0, i1, j0, j1) in ring:
        m[i0:i1, j0:j1] = True
    assert fresh.send_traversability(cv.mask_to_occupancy(m, 0.1))
    t0 = time.monotonic()
    resp, res = fresh.plan(request(pose(1.5, 4.0, 0.0), pose(4.5, 4.0, 0.0)))
    assert res['error_code'] == 208, res
    assert time.monotonic() - t0 < fresh.node.config.planner.time_limit
    assert not resp.plan.poses
    assert 'tracking_law' not in res and 'margin_roll' not in res    # no plan: nothing to run
    assert fresh.send_traversability(cv.mask_to_occupancy(np.zeros((80, 80), bool), 0.1))
    plan_ok(fresh, (1.5, 4.0, 0.0), (3.0, 4.0, 0.0))             # the ring removed: served


def test_budget_exceeded_is_207(fresh):
    from rclpy.parameter import Parameter
    assert fresh.node.set_parameters([Parameter('planner.time_limit', value=0.05)])[0].successful
    resp, res = fresh.plan(request(pose(*START), pose(4.5, 4.0, 1.5)))
    assert res['error_code'] == 207, res
    assert not resp.plan.poses and res['planning_time_s'] < 5.0
    assert fresh.node.set_parameters([Parameter('planner.time_limit', value=60.0)])[0].successful
    plan_ok(fresh)


def test_injected_internal_exception_is_200_and_node_keeps_serving(fresh):
    resp, res = fresh.plan(request(pose(*START), pose(BOOM_X, 3.0, 0.0)))
    assert res['error_code'] == 200 and 'injected failure' in res['message']
    assert not resp.plan.poses
    plan_ok(fresh)


def test_tolerance_never_changes_the_goal_radius(fresh, spy):
    """nav_msgs semantics: ``tolerance`` moves an obstructed goal; it is not the goal radius
    (``planner.goal_tolerance_xy``), whatever its value — a free goal is planned to as given,
    also with tolerance 1e30 (a real plan, not a one-pose "success")."""
    spy.calls.clear()
    for tol in (0.9, 0.0, 0.1, 1e30):
        _, resp, res = plan_ok(fresh, tol=tol)
        assert len(resp.plan.poses) > 10 and res['message'] == ''
    assert all('goal_tolerance_xy' not in c for c in spy.calls)
    assert [(c['goal'].x, c['goal'].y) for c in spy.calls] == [GOAL[:2]] * 4


def test_tolerance_moves_an_obstructed_goal_to_the_nearest_free_one(fresh, spy):
    """A goal inside a blocked patch (10 m map): 206 without tolerance and with too small a
    tolerance; with 1.0 m the nearest free goal within 1 m is planned to (the message says
    where); with 1e30 the same goal (the rings stop at the first free one)."""
    start, goal = (1.5, 5.0, 0.0), (6.0, 5.0, 0.0)
    assert fresh.send_terrain(flat(n=101, stamp=(5, 0)))
    m = np.zeros((100, 100), dtype=bool)
    m[47:54, 57:63] = True                                   # 0.6 m x 0.7 m around the goal
    assert fresh.send_traversability(cv.mask_to_occupancy(m, 0.1))
    for tol in (0.0, 0.05):
        resp, res = fresh.plan(request(pose(*start), pose(*goal), tolerance=tol))
        assert res['error_code'] == 206, res
    spy.calls.clear()
    moved = []
    for tol in (1.0, 1e30):
        resp, res = fresh.plan(request(pose(*start), pose(*goal), tolerance=tol),
                               timeout=180.0)
        assert res['error_code'] == 0, res
        assert 'goal obstructed: planned to' in res['message'] and len(resp.plan.poses) > 10
        g = spy.calls[-1]['goal']
        moved.append((g.x, g.y))
        assert 0.0 < math.hypot(g.x - goal[0], g.y - goal[1]) <= 1.0
    assert moved[0] == moved[1]
    assert fresh.send_traversability(cv.mask_to_occupancy(np.zeros((100, 100), bool), 0.1))


def test_goal_footprint_off_the_map_is_204(fresh):
    """A goal whose centre is on the 6 m map but whose footprint is not: outside the map
    (204), not occupied (206)."""
    resp, res = fresh.plan(request(pose(*START), pose(5.9, 3.0, 0.0)))
    assert res['error_code'] == 204 and 'leaves the known map' in res['message'], res


def test_three_clients_ten_requests_each_all_answered(fresh):
    import rclpy
    h = fresh
    clients = [h.client.create_client(GetPlan, '/rover_kinoplan/get_plan') for _ in range(3)]
    for c in clients:
        assert c.wait_for_service(timeout_sec=10.0)
    codes = [[] for _ in clients]

    def run(k):
        for n in range(10):
            req = request(pose(*START), pose(*GOAL))
            fut = clients[k].call_async(req)
            h.wait_for(fut.done, 180.0, 'load answer')
            codes[k].append(h.result_for(req, 30.0)['error_code'])
    threads = [threading.Thread(target=run, args=(k,)) for k in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=200.0)
    flat_codes = [c for cs in codes for c in cs]
    assert len(flat_codes) == 30
    assert set(flat_codes) <= {0, 252}, flat_codes
    assert flat_codes.count(0) >= 1
    assert h.node.diagnostics_values()['busy_count'] >= flat_codes.count(252)
    for c in clients:
        h.client.destroy_client(c)
    assert rclpy.ok(context=h.ctx)


def test_terrain_republished_at_10hz_does_not_change_running_plan(fresh, spy):
    h = fresh
    goal = (4.5, 4.0, 0.0)
    _, quiet, _ = plan_ok(h, START, goal)
    ref = cv.path_to_arrays(quiet.plan)
    rejected = h.node.terrain.counters.rejected
    stop = threading.Event()
    sent, swapped_while_busy = [0], []

    def republish():
        # a different (raised, tilted) terrain every 100 ms while the plan runs
        ii, jj = np.mgrid[0:61, 0:61]
        while not stop.is_set():
            sent[0] += 1
            z = 0.5 + 0.002 * jj + 0.001 * sent[0]
            h.terrain_pub.publish(cv.grid_to_cloud(z, 0.1, stamp=(100 + sent[0], 0)))
            time.sleep(0.1)
            if h.node.diagnostics_values()['busy'] and \
                    h.node.terrain.current().stamp != '1.000000000':
                swapped_while_busy.append(h.node.terrain.current().stamp)
    spy.calls.clear()
    req = request(pose(*START), pose(*goal))
    fut = h.call_async(req)
    # republish only once the plan runs: the plan must keep the terrain it started with
    h.wait_for(lambda: h.node.diagnostics_values()['busy'] or fut.done(), 60.0, 'plan start')
    th = threading.Thread(target=republish)
    th.start()
    try:
        h.wait_for(fut.done, 180.0, 'plan answer')
        resp, res = fut.result(), h.result_for(req)
    finally:
        stop.set()
        th.join()
    assert res['error_code'] == 0, res
    assert res['terrain_stamp'] == '1.000000000'
    assert spy.calls[-1]['terrain'].grid.elevation.max() == 0.0     # the flat terrain
    assert swapped_while_busy, 'no new terrain was swapped in while the plan ran'
    busy_arr = cv.path_to_arrays(resp.plan)
    assert busy_arr.shape == ref.shape
    np.testing.assert_allclose(busy_arr[:, 1:], ref[:, 1:], atol=1e-9)   # same plan
    assert h.node.terrain.counters.rejected == rejected             # no map error
    resp2, res2 = h.plan(request(pose(*START), pose(*goal)))
    assert res2['terrain_stamp'] != '1.000000000'                   # the next plan: new map


def test_map_size_change_between_requests(fresh):
    h = fresh
    assert h.send_terrain(flat(n=81, stamp=(2, 0)))                 # 8 m x 8 m
    plan_ok(h, START, (5.0, 3.0, 0.0))
    assert h.send_terrain(flat(n=51, stamp=(3, 0)))                 # 5 m x 5 m
    resp, res = h.plan(request(pose(1.5, 2.5, 0.0), pose(6.5, 2.5, 0.0)))
    assert res['error_code'] == 204 and res['terrain_stamp'] == '3.000000000'
    plan_ok(h, (1.5, 2.5, 0.0), (3.5, 2.5, 0.0))


def test_cancel_stops_the_real_planner_on_a_scenario_cloud(fresh):
    from rover_kinoplan.scenario import load_scenario
    h = fresh
    sc = load_scenario('fig5_slippery')
    g, reg = sc.terrain.grid, sc.terrain.regions
    cloud = cv.grid_to_cloud(g.elevation, g.resolution, g.origin, stamp=(77, 0),
                             extra={'mu_static': reg.mu_static, 'mu_kinetic': reg.mu_kinetic})
    assert h.send_terrain(cloud)
    snap = h.node.terrain.current()
    np.testing.assert_allclose(snap.terrain.regions.mu_static, reg.mu_static)   # regions kept
    h.clear('progress')
    req = request(pose(sc.start.x, sc.start.y, sc.start.theta),
                  pose(sc.goal.x, sc.goal.y, sc.goal.theta))
    fut = h.call_async(req)
    h.wait_for(lambda: h.messages('progress'), 60.0, 'progress of the real plan')
    assert not fut.done()
    t0 = time.monotonic()
    assert h.cancel().success
    assert time.monotonic() - t0 < 2.0                    # answered while the plan runs
    h.wait_for(fut.done, 60.0, 'cancelled answer')
    res = h.result_for(req)
    assert res['error_code'] == 253 and not fut.result().plan.poses
    # stopped by the cancel, well before the 60 s budget ran out
    assert res['planning_time_s'] < 0.75 * h.node.config.planner.time_limit
    print(f'cancel latency of the planner: {time.monotonic() - t0:.2f} s')
    assert res['terrain_stamp'] == '77.000000000'
