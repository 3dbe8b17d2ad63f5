"""Planner facade on small terrains: success, edge cases, limits, determinism."""

import math
import time

import numpy as np
import pytest

from rover_kinoplan import physics
from rover_kinoplan.config.planner import PlannerConfig
from rover_kinoplan.planning import Budget, Planner
from rover_kinoplan.types import PlannerStatus, Pose2D

from .conftest import flat


def budget(time_limit_s=30.0):
    """A generous budget (the default iteration bound)."""
    return Budget(time_limit_s, PlannerConfig().max_iterations)


def test_straight_plan_is_feasible_and_replays_exactly(flat_terrain, config):
    pl = Planner(flat_terrain, config)
    start, goal = Pose2D(2.0, 3.0, 0.0), Pose2D(5.0, 3.0, 0.0)
    res = pl.plan(start, goal, budget())
    assert res.status is PlannerStatus.SUCCESS, res.message
    traj = res.trajectory
    assert traj.shape[1] == 15 and len(traj) > 100
    assert np.allclose(np.diff(traj[:, 0]), config.physics.control_dt, atol=1e-9)
    assert res.final_pose.distance(goal) <= config.planner.goal_tolerance_xy
    assert abs(traj[-1, 7]) <= config.planner.rest_speed      # at rest at the end
    assert np.all(np.abs(traj[:, 9:15]) <= config.rover.u_max + 1e-9)
    st = res.stats
    assert st.subgoals_on_path >= 2 and st.subgoals_processed >= st.subgoals_on_path
    assert st.cells_expanded > 0 and st.sim_steps > 0
    assert len(res.tree['subgoals']) == st.subgoals_processed
    # open-loop re-simulation of the torques with the true model reproduces the plan
    model = physics.build_model(config.rover, config.physics)
    packed = physics.pack_terrain(flat_terrain)
    s = physics.init(model, packed, start)
    ro = physics.rollout(model, packed, s, traj[:-1, 9:15], check=True)
    assert ro.violation is None
    assert np.allclose(ro.log[:, 1:9], traj[:, 1:9], atol=1e-9)


def test_deterministic(flat_terrain, config):
    a = Planner(flat_terrain, config).plan(Pose2D(2.0, 3.0, 0.0), Pose2D(4.5, 3.0, 0.0),
                                           budget())
    b = Planner(flat_terrain, config).plan(Pose2D(2.0, 3.0, 0.0), Pose2D(4.5, 3.0, 0.0),
                                           budget())
    assert a.status is b.status is PlannerStatus.SUCCESS
    assert np.array_equal(a.trajectory, b.trajectory)
    assert a.stats.as_dict() == b.stats.as_dict()


def test_start_equals_goal_is_trivial_success(flat_terrain, config):
    res = Planner(flat_terrain, config).plan(Pose2D(3.0, 3.0, 0.2), Pose2D(3.1, 3.0, 0.25),
                                             budget())
    assert res.status is PlannerStatus.SUCCESS
    assert res.trajectory.shape == (1, 15)
    assert res.trajectory[0, 0] == 0.0 and abs(res.trajectory[0, 7]) < 1e-3
    assert res.stats.subgoals_processed == 0


@pytest.mark.parametrize('start, goal, status', [
    (Pose2D(-1.0, 3.0, 0.0), Pose2D(5.0, 3.0, 0.0), PlannerStatus.START_OUTSIDE_MAP),
    (Pose2D(2.0, 3.0, 0.0), Pose2D(50.0, 3.0, 0.0), PlannerStatus.GOAL_OUTSIDE_MAP),
    (Pose2D(float('nan'), 3.0, 0.0), Pose2D(5.0, 3.0, 0.0), PlannerStatus.INVALID_REQUEST),
    (Pose2D(4.5, 3.0, 0.0), Pose2D(2.0, 3.0, 0.0), PlannerStatus.INVALID_START),
    (Pose2D(2.0, 3.0, 0.0), Pose2D(4.5, 3.0, 0.0), PlannerStatus.INVALID_GOAL),
    # centre on the map (8.9 m of 9 m), footprint past its edge: outside, not occupied
    (Pose2D(2.0, 3.0, 0.0), Pose2D(8.9, 3.0, 0.0), PlannerStatus.GOAL_OUTSIDE_MAP),
    (Pose2D(0.1, 3.0, 0.0), Pose2D(5.0, 3.0, 0.0), PlannerStatus.START_OUTSIDE_MAP),
])
def test_invalid_requests(config, start, goal, status):
    ter = flat(obstacles=[{'shape': 'cylinder', 'center': [4.5, 3.0], 'radius': 0.4,
                           'height': 1.0}])
    res = Planner(ter, config).plan(start, goal, budget())
    assert res.status is status
    assert res.message and '\n' not in res.message
    assert res.error_code == status.error_code and len(res.trajectory) == 0


def test_relax_goal_is_the_nearest_free_goal_within_the_tolerance(config):
    """nav_msgs/GetPlan's tolerance: an obstructed goal moves to the nearest pose (same
    heading) whose footprint is free, never farther than the tolerance; a free goal stays."""
    ter = flat(obstacles=[{'shape': 'cylinder', 'center': [4.5, 3.0], 'radius': 0.4,
                           'height': 1.0}])
    pl = Planner(ter, config)
    free = Pose2D(2.0, 3.0, 0.3)
    assert pl.relax_goal(free, 0.0) is free and pl.relax_goal(free, 5.0) is free
    blocked = Pose2D(4.5, 3.0, 0.0)
    assert pl.relax_goal(blocked, 0.3) is None           # the footprint needs more room
    q = pl.relax_goal(blocked, 2.0)
    assert q is not None and q.theta == blocked.theta
    moved = math.hypot(q.x - blocked.x, q.y - blocked.y)
    assert moved <= 2.0 and pl.validate(free, q) is None
    # nearest: no free candidate on the rings inside the one it came from
    inner = Pose2D(blocked.x + (moved - 0.1) * (q.x - blocked.x) / moved,
                   blocked.y + (moved - 0.1) * (q.y - blocked.y) / moved, 0.0)
    assert pl.validate(free, inner) is not None
    # a huge tolerance is capped at 64 rings: still an answer, found on the rings
    assert pl.relax_goal(blocked, 1e30) == q


def test_enclosed_goal_fails_at_once(config):
    walls = [{'shape': 'box', 'center': c, 'size': s, 'height': 1.0} for c, s in
             (([6.5, 5.2], [5.3, 0.3]), ([6.5, 0.8], [5.3, 0.3]),
              ([4.0, 3.0], [0.3, 4.7]), ([9.0, 3.0], [0.3, 4.7]))]
    ter = flat(nx=110, obstacles=walls)
    t0 = time.perf_counter()
    res = Planner(ter, config).plan(Pose2D(2.0, 3.0, 0.0), Pose2D(6.5, 3.0, 0.0),
                                    budget(20.0))
    assert res.status is PlannerStatus.NO_VALID_PATH
    assert time.perf_counter() - t0 < 20.0


def test_time_limit_honoured_within_10_percent(config):
    ter = flat(nx=200, ny=100)
    limit = 2.0
    t0 = time.perf_counter()
    res = Planner(ter, config).plan(Pose2D(2.0, 5.0, 0.0), Pose2D(18.0, 2.0, 3.1),
                                    budget(limit))
    took = time.perf_counter() - t0
    assert res.status is PlannerStatus.TIMEOUT
    assert res.stats.planning_time_s <= 1.1 * limit + 0.5      # init/settling included
    assert took <= 1.1 * limit + 1.0
    assert len(res.trajectory) >= 1      # best partial, never success


def test_cancel_and_progress(config):
    ter = flat(nx=200, ny=100)
    seen = []
    t0 = time.perf_counter()
    res = Planner(ter, config).plan(Pose2D(2.0, 5.0, 0.0), Pose2D(18.0, 2.0, 3.1),
                                    budget(30.0), progress=seen.append,
                                    cancel=lambda: time.perf_counter() - t0 > 1.5)
    assert res.status is PlannerStatus.CANCELED and not res.success
    assert time.perf_counter() - t0 < 3.0
    assert seen and {'elapsed_s', 'subgoals_processed', 'subgoals_not_reached',
                     'best_cost_to_go_m'} <= set(seen[-1])
    gaps = np.diff([0.0] + [p['elapsed_s'] for p in seen])
    assert gaps.max() <= 1.0 + 0.3


def test_thread_count_does_not_change_the_plan(flat_terrain, config):
    start, goal = Pose2D(2.0, 3.0, 0.0), Pose2D(5.0, 2.6, 0.3)
    runs = [Planner(flat_terrain, config.with_overrides(planner={'threads': n})).plan(
        start, goal, budget()) for n in (1, 2, 3)]
    assert all(r.status is PlannerStatus.SUCCESS for r in runs)
    for r in runs[1:]:
        assert np.array_equal(r.trajectory, runs[0].trajectory)
        # Table 1 counts and the work of the searches used, all equal
        assert r.stats.as_dict() == runs[0].stats.as_dict()



def _split_map(gap: bool):
    """6 m × 4 m flat map cut by a wall at x = 3 m; with ``gap``, a 2 m opening in it."""
    if gap:
        walls = [{'shape': 'box', 'center': [3.0, 0.51], 'size': [0.3, 0.98], 'height': 1.0},
                 {'shape': 'box', 'center': [3.0, 3.49], 'size': [0.3, 0.98], 'height': 1.0}]
    else:
        walls = [{'shape': 'box', 'center': [3.0, 2.0], 'size': [0.3, 3.96], 'height': 1.0}]
    return flat(nx=61, ny=41, obstacles=walls)


def test_disconnected_goal_is_208_before_any_search(config):
    """A wall across the whole map: the flood fill of the footprint-free cells puts start and
    goal in different components, so the answer is NO_VALID_PATH (208) with no sub-goal
    processed and no step simulated."""
    pl = Planner(_split_map(gap=False), config)
    start, goal = Pose2D(1.5, 2.0, 0.0), Pose2D(4.5, 2.0, 0.0)
    assert pl.validate(start, goal) is None
    assert not pl.free.connected((start.x, start.y), (goal.x, goal.y))
    res = pl.plan(start, goal, budget(20.0))
    assert res.status is PlannerStatus.NO_VALID_PATH and int(res.error_code) == 208
    assert res.message == 'goal is not connected to the start in the free space'
    assert res.stats.subgoals_processed == 0 and res.stats.sim_steps == 0
    assert len(res.trajectory) == 0


def test_connected_goal_plan_is_unchanged_by_the_flood_fill(config, monkeypatch):
    """With an opening the components join, and the plan is the very one found with the
    flood-fill check switched off."""
    from rover_kinoplan.planning.freespace import FreeSpace

    ter = _split_map(gap=True)
    start, goal = Pose2D(1.5, 2.0, 0.0), Pose2D(4.5, 2.0, 0.0)
    pl = Planner(ter, config)
    assert pl.free.connected((start.x, start.y), (goal.x, goal.y))
    a = pl.plan(start, goal, budget())
    monkeypatch.setattr(FreeSpace, 'connected', lambda self, p, q: True)
    b = Planner(ter, config).plan(start, goal, budget())
    assert a.status is b.status is PlannerStatus.SUCCESS
    assert np.array_equal(a.trajectory, b.trajectory)
    assert a.stats.as_dict() == b.stats.as_dict()


def test_a_shortened_plan_that_fails_the_body_check_falls_back_to_the_search_plan(
        flat_terrain, config, monkeypatch):
    """The fcl body check judges the shortened plan; where it fails, the search's own plan
    is checked and returned (and no shortcut counts as taken); where that fails too, the
    answer is NO_VALID_PATH with the check's message."""
    from types import SimpleNamespace
    from rover_kinoplan.planning import planner as planner_mod
    from rover_kinoplan.planning.shortcut import ShortcutReport
    start, goal = Pose2D(2.0, 3.0, 0.0), Pose2D(5.0, 3.0, 0.0)
    ref = Planner(flat_terrain, config).plan(start, goal, budget())
    assert ref.status is PlannerStatus.SUCCESS
    # a pass that "takes" a shortcut: another plan object with the same links
    monkeypatch.setattr(Planner, '_shortcut', lambda self, links, planners, stop:
                        (list(links), ShortcutReport(tries=1, taken=1)))
    real = planner_mod.check_trajectory
    calls = []

    def check(terrain, model, traj, fail=(0,)):
        calls.append(len(traj))
        if len(calls) - 1 in fail:
            return SimpleNamespace(message='body hits obstacle 0 at t = 1.00 s')
        return real(terrain, model, traj)

    monkeypatch.setattr(planner_mod, 'check_trajectory', check)
    res = Planner(flat_terrain, config).plan(start, goal, budget())
    assert res.status is PlannerStatus.SUCCESS and len(calls) == 2
    assert np.array_equal(res.trajectory, ref.trajectory)
    assert res.stats.shortcuts_tried == 1 and res.stats.shortcuts_taken == 0
    calls.clear()
    monkeypatch.setattr(planner_mod, 'check_trajectory',
                        lambda terrain, model, traj: check(terrain, model, traj, (0, 1)))
    res = Planner(flat_terrain, config).plan(start, goal, budget())
    assert res.status is PlannerStatus.NO_VALID_PATH and len(calls) == 2
    assert res.message == 'body hits obstacle 0 at t = 1.00 s'


def test_a_cancel_during_the_shortcut_pass_answers_canceled_and_a_timeout_success(
        flat_terrain, config, monkeypatch):
    """The pass polls the search's stop: a cancel that arrives while it runs is obeyed
    (CANCELED, with the plan found), the time limit only ends the pass (SUCCESS)."""
    from rover_kinoplan.planning import shortcut
    start, goal = Pose2D(2.0, 3.0, 0.0), Pose2D(5.0, 3.0, 0.0)
    ref = Planner(flat_terrain, config).plan(start, goal, budget())
    assert ref.status is PlannerStatus.SUCCESS and ref.stats.subgoals_on_path >= 2
    in_pass = {'on': False}
    original = shortcut.Shortcutter.shorten

    def shorten(self, links, should_stop):
        in_pass['on'] = True
        return original(self, links, should_stop)

    monkeypatch.setattr(shortcut.Shortcutter, 'shorten', shorten)
    res = Planner(flat_terrain, config).plan(start, goal, budget(),
                                             cancel=lambda: in_pass['on'])
    assert res.status is PlannerStatus.CANCELED and res.message == 'planning was canceled'
    assert np.array_equal(res.trajectory, ref.trajectory)
    # a time limit reached in the pass: the plan found stands
    monkeypatch.setattr(shortcut.Shortcutter, 'shorten', lambda self, links, stop: (
        links, shortcut.ShortcutReport(stopped='timeout')))
    res = Planner(flat_terrain, config).plan(start, goal, budget())
    assert res.status is PlannerStatus.SUCCESS
    assert np.array_equal(res.trajectory, ref.trajectory)
