"""The shortcut pass (planning/shortcut.py) on a kinematic double of the local planner.

The double drives every canonical path exactly; its state remembers where the canonical
path of the piece that reached it began, so a test can make a later sub-goal unreachable
from a state reached by a shortcut (what a different arrival state does in the physics).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rover_kinoplan.planning.high_level import LocalResult, SubGoal
from rover_kinoplan.planning.ompl_adapter import curve_space
from rover_kinoplan.planning.shortcut import (GOAL_RADII, Link, Shortcutter, count_reversals,
                                              manoeuvre_pieces, plan_cost, split_at_cusps)

SPEED, PENALTY, REST = 0.4, 4.8, 0.05


class State:
    """The double's rover state: the reached pose and where its piece's path began."""

    def __init__(self, q, origin):
        self.q, self.origin = np.asarray(q, float), origin


class Double:
    """Local planner double: follows sg.canonical exactly, unless ``refuse(state, sg)``."""

    def __init__(self, refuse=lambda state, sg: False):
        self.refuse = refuse
        self.calls = []

    def connect(self, state, sg, should_stop, budget=None):
        self.calls.append((tuple(np.round(sg.q, 6)), budget))
        if self.refuse(state, sg):
            return None
        path = np.asarray(sg.canonical, float)
        length = float(np.hypot(*np.diff(path[:, :2], axis=0).T).sum())
        seg = np.zeros((len(path) - 1, 15))
        seg[:, 1:3], seg[:, 4] = path[1:, :2], path[1:, 2]
        seg[:, 7] = sg.direction * SPEED
        return LocalResult(State(sg.q, tuple(path[0, :2])), np.asarray(sg.q, float).copy(),
                           sg.v, sg.omega, seg, length)


def line(a, b, n=5):
    return np.linspace(np.asarray(a, float), np.asarray(b, float), n)


def build(double, xs, dirs, goal_last=True):
    """A plan along the x axis through the sub-goals (x, 0, 0), driven in ``dirs``."""
    start = np.zeros(3)
    links = [Link(SubGoal(start, 0, 0, 0.0, 0.0, start[None, :], 0.2, 0.2),
                  LocalResult(State(start, None), start.copy(), 0.0, 0.0, np.zeros((0, 15)),
                              0.0))]
    for k, (x, d) in enumerate(zip(xs, dirs)):
        q = np.array([x, 0.0, 0.0])
        prev = links[-1].subgoal
        is_goal = goal_last and k == len(xs) - 1
        rev = prev.direction != 0 and d != prev.direction
        sg = SubGoal(q, d, 0, 0.0 if (rev or is_goal) else d * SPEED, 0.0,
                     line(prev.q, q), 0.2, 0.2, is_goal=is_goal, reversal=rev and not is_goal)
        links.append(Link(sg, double.connect(links[-1].result.state, sg, lambda: False)))
    return links


def cutter(planners, **kw):
    args = dict(speed=SPEED, penalty=PENALTY, rest_speed=REST, tries=8, min_saving=0.5,
                max_length=8.0, step=0.1, cells=30, cells_per_m=16.0)
    args.update(kw)
    return Shortcutter(planners, lambda x, y, th: True, curve_space(1.0, 'dubins'), **args)


def xs_of(links):
    return [round(float(link.subgoal.q[0]), 6) for link in links]


def test_count_reversals_counts_sign_changes_of_moving_samples():
    v = np.array([0.0, 0.1, 0.3, 0.02, -0.2, -0.3, -0.01, 0.04, 0.2, -0.1])
    # moving: + + − − + −  → 3 changes; standing samples in between do not count
    assert count_reversals(v, 0.05) == 3
    assert count_reversals(np.zeros(4), 0.05) == 0
    assert count_reversals(np.array([0.3]), 0.05) == 0


def test_plan_cost_is_length_plus_penalty_per_reversal():
    links = build(Double(), [1.0, 0.2, 1.4, 2.6, 3.8], [1, -1, 1, 1, 1])
    # 1.0 + 0.8 + 1.2 + 1.2 + 1.2 driven, two reversals
    assert plan_cost(links, PENALTY, REST) == pytest.approx(5.4 + 2 * PENALTY, abs=1e-12)


def test_a_back_and_forth_becomes_one_straight_drive_to_the_goal():
    double = Double()
    links = build(double, [1.0, 0.2, 1.4, 2.6, 3.8], [1, -1, 1, 1, 1])
    double.calls.clear()
    new, report = cutter([double]).shorten(links, lambda: None)
    assert xs_of(new) == [0.0, 3.8]
    assert new[-1].subgoal.is_goal and new[-1].subgoal.v == 0.0
    assert plan_cost(new, PENALTY, REST) == pytest.approx(3.8, abs=1e-9)
    assert report.taken == 1 and report.tries == 2          # one batch of two candidates
    assert report.cost_before == pytest.approx(5.4 + 2 * PENALTY, abs=1e-9)
    assert report.cost_after == pytest.approx(3.8, abs=1e-9)
    # the shortcut's canonical path is the Dubins path from the start to the goal
    assert np.allclose(new[-1].subgoal.canonical[[0, -1]], [[0, 0, 0], [3.8, 0, 0]])
    # a 3.8 m shortcut may expand 16 cells per metre: ceil(60.8) = 61 > 30
    assert (3.8, 0.0, 0.0) in [c[0] for c in double.calls]
    assert max(b for _, b in double.calls if b is not None) == 61


def test_a_shortcut_whose_later_subgoals_fail_is_not_taken_and_a_failed_batch_ends():
    # pieces longer than 2 m are not tried; a state reached by a piece that began at the
    # start cannot reach any sub-goal beyond x = 2 (not even along a Dubins repair)
    def refuse(state, sg):
        return state.origin is not None and state.origin[0] < 0.5 and sg.q[0] > 2.0
    double = Double()
    links = build(double, [1.0, 0.2, 1.4, 2.6, 3.8], [1, -1, 1, 1, 1])
    double.refuse = refuse
    double.calls.clear()
    new, report = cutter([double], max_length=2.0).shorten(links, lambda: None)
    # the first batch: start → 1.4 is reached but 2.6 and the goal are not reached again
    # after it (nor along a Dubins repair), and 1.0 → 2.6 fails at once; a batch with no
    # shortcut taken ends the pass, so the plan stays as it was
    asked = [c[0] for c in double.calls]
    assert asked[0] == (1.4, 0.0, 0.0) and (2.6, 0.0, 0.0) in asked[1:]
    assert new is links and report.tries == 2 and report.taken == 0


def test_a_later_subgoal_not_reached_again_is_repaired_by_a_dubins_piece():
    # the sub-goal at 2.6 refuses its own (original) canonical path after a shortcut, but
    # is reached along a Dubins path from where the rover is
    def refuse(state, sg):
        return (abs(sg.q[0] - 2.6) < 1e-9 and state.origin is not None
                and state.origin[0] < 0.5 and abs(sg.canonical[0, 0] - 1.4) < 1e-9
                and len(sg.canonical) == 5)
    double = Double()
    links = build(double, [1.0, 0.2, 1.4, 2.6, 3.8], [1, -1, 1, 1, 1])
    double.refuse = refuse
    new, report = cutter([double], max_length=2.0, tries=1).shorten(links, lambda: None)
    assert report.tries == 1 and report.taken == 1
    assert xs_of(new) == [0.0, 1.4, 2.6, 3.8]
    # the repaired piece runs along a Dubins path sampled at 0.1 m, not the 5-sample line
    assert len(new[2].subgoal.canonical) > 5


def test_the_plan_does_not_depend_on_the_number_of_local_planners():
    def refuse(state, sg):
        return state.origin is not None and state.origin[0] < 0.5 and sg.q[0] > 2.0
    plans = []
    for n in (1, 2):
        doubles = [Double(refuse) for _ in range(n)]
        links = build(Double(), [1.0, 0.2, 1.4, 2.6, 3.8, 2.9, 4.6], [1, -1, 1, 1, 1, -1, 1])
        new, report = cutter(doubles, max_length=2.0).shorten(links, lambda: None)
        plans.append((xs_of(new), round(plan_cost(new, PENALTY, REST), 9), report.tries,
                      report.taken))
    assert plans[0] == plans[1]


def test_the_tries_bound_and_the_stop_are_kept():
    links = build(Double(), [1.0, 0.2, 1.4, 2.6, 3.8], [1, -1, 1, 1, 1])
    never = Double(lambda state, sg: True)
    new, report = cutter([never], tries=3).shorten(links, lambda: None)
    assert new is links and report.tries == 2 and report.taken == 0    # one failed batch
    new, report = cutter([Double()], tries=1).shorten(links, lambda: None)
    assert report.tries == 1 and report.taken == 1
    new, report = cutter([Double()]).shorten(links, lambda: 'timeout')
    assert new is links and report.stopped and report.taken == 0
    new, report = cutter([Double()], tries=0).shorten(links, lambda: None)
    assert new is links and report.tries == 0


def test_nothing_is_tried_where_no_candidate_saves_enough():
    links = build(Double(), [1.2, 2.4, 3.6], [1, 1, 1])
    double = Double()
    new, report = cutter([double]).shorten(links, lambda: None)
    # straight on the axis already: a shortcut saves nothing (the Dubins path is as long)
    assert new is links and report.tries == 0 and double.calls == []


def test_a_goal_behind_is_reached_backward_without_an_overshoot():
    # the plan drives past the goal and backs into it (fig7's ending); the shortcut ends
    # at the goal forward, at rest, with no reversal
    links = build(Double(), [1.2, 2.4, 3.0, 2.0], [1, 1, 1, -1])
    new, report = cutter([Double()]).shorten(links, lambda: None)
    assert xs_of(new)[-1] == 2.0 and new[-1].subgoal.is_goal
    assert new[-1].subgoal.direction == 1
    v = np.concatenate([link.result.segment[:, 7] for link in new[1:]])
    assert count_reversals(v, REST) == 0
    assert plan_cost(new, PENALTY, REST) == pytest.approx(2.0, abs=1e-9)
    assert math.isclose(report.cost_before, 3.0 + 1.0 + PENALTY, abs_tol=1e-9)


# -- manoeuvres into the goal (second phase) ------------------------------------------------

def goal_cutter(planners, **kw):
    """A cutter with only the goal-manoeuvre phase (Reeds–Shepp at ρ 1 m)."""
    args = dict(tries=0, goal_tries=8, goal_curves=[curve_space(1.0, 'reeds_shepp')])
    args.update(kw)
    return cutter(planners, **args)


def test_split_at_cusps_splits_where_the_travel_direction_turns():
    fwd_back = np.array([[0, 0, 0], [0.5, 0, 0], [1, 0, 0], [0.5, 0, 0], [0, 0, 0]], float)
    pieces = split_at_cusps(fwd_back)
    assert [d for d, _ in pieces] == [1, -1]
    assert np.array_equal(pieces[0][1], fwd_back[:3]) and np.array_equal(pieces[1][1],
                                                                         fwd_back[2:])
    back = fwd_back[2:]
    assert [(d, len(p)) for d, p in split_at_cusps(back)] == [(-1, 3)]
    # heading π, moving towards −x: forward
    assert [d for d, _ in split_at_cusps(np.array([[1, 0, math.pi], [0, 0, math.pi]]))] == [1]
    assert split_at_cusps(np.zeros((1, 3))) == []


def _detour_plan(double, goal):
    """Forward 4.8 m along x in four links, then straight back to ``goal`` (the last link)."""
    links = build(double, [1.2, 2.4, 3.6, 4.8], [1, 1, 1, 1], goal_last=False)
    prev = links[-1].subgoal
    sg = SubGoal(np.asarray(goal, float), -1, 0, 0.0, 0.0, line(prev.q, goal), 0.2, 0.2,
                 is_goal=True)
    links.append(Link(sg, double.connect(links[-1].result.state, sg, lambda: False)))
    return links


def test_a_goal_beside_the_start_is_reached_by_a_manoeuvre_with_cusps():
    """The goal 0.6 m to the side of the start, same heading: the plan's 4.8 m out and back
    becomes the Reeds–Shepp manoeuvre from the start, driven piece by piece, every piece
    ending at rest and the piece after each cusp marked as a reversal."""
    goal = (0.5, 0.6, 0.0)
    links = _detour_plan(Double(), goal)
    before = plan_cost(links, 1.0, REST)
    new, report = goal_cutter([Double()], penalty=1.0).shorten(links, lambda: None)
    rs = curve_space(1.0, 'reeds_shepp')
    _, pieces = manoeuvre_pieces(rs, (0.0, 0.0, 0.0), goal, 0.1)
    assert len(pieces) >= 2                               # the manoeuvre has a cusp
    assert report.taken >= 1 and len(new) == 1 + len(pieces)
    assert [link.subgoal.direction for link in new[1:]] == [d for d, _ in pieces]
    assert all(link.subgoal.v == 0.0 and link.subgoal.omega == 0.0 for link in new[1:])
    assert [link.subgoal.reversal for link in new[1:-1]] == \
        [k > 0 for k in range(len(pieces) - 1)]
    assert new[-1].subgoal.is_goal and np.allclose(new[-1].subgoal.q, goal)
    for link, (_, path) in zip(new[1:], pieces):
        assert np.allclose(link.subgoal.canonical, path)
    # the double drives the samples exactly: cost = sampled length + one per cusp
    sampled = sum(float(np.hypot(*np.diff(p[:, :2], axis=0).T).sum()) for _, p in pieces)
    assert plan_cost(new, 1.0, REST) == pytest.approx(sampled + len(pieces) - 1, abs=1e-9)
    assert plan_cost(new, 1.0, REST) < before - 1.0
    # cusps found within 0.02 m: at most that much lost at each
    assert rs.length((0.0, 0.0, 0.0), goal) - 0.02 * 2 * (len(pieces) - 1) - 1e-9 <= \
        sampled <= rs.length((0.0, 0.0, 0.0), goal) + 1e-9


def test_manoeuvre_pieces_end_at_the_cusps_and_keep_the_path_ends():
    rs = curve_space(1.0, 'reeds_shepp')
    q0, q1 = (0.0, 0.0, 0.0), (0.5, 0.6, 0.0)
    fine, pieces = manoeuvre_pieces(rs, q0, q1, 0.1)
    assert np.allclose(pieces[0][1][0], q0) and np.allclose(pieces[-1][1][-1], q1, atol=1e-9)
    for (_, a), (_, b) in zip(pieces[:-1], pieces[1:]):
        assert np.array_equal(a[-1], b[0])              # a cusp ends one, starts the next
    steps = np.concatenate([np.hypot(*np.diff(p[:, :2], axis=0).T) for _, p in pieces])
    assert steps.max() <= 0.1 + 1e-9                     # thinned back to the step
    assert len(fine) > sum(len(p) for _, p in pieces)


def test_the_goal_phase_goes_on_after_a_failed_batch_and_keeps_its_bound():
    """Unlike the Dubins phase, a batch of manoeuvres that fail does not end the phase;
    ``goal_tries`` bounds it.  The goal (1, 0.5) faces +y: from every link of the plan
    its shortest Reeds–Shepp path has a cusp."""
    goal = (1.0, 0.5, math.pi / 2)
    calls = []

    def refuse(state, sg):
        calls.append(1)
        return len(calls) <= 2                 # the first two local searches fail

    links = _detour_plan(Double(), goal)
    new, report = goal_cutter([Double(refuse)], penalty=1.0).shorten(links, lambda: None)
    assert report.taken >= 1 and report.tries >= 3
    never = Double(lambda state, sg: True)
    new, report = goal_cutter([never], penalty=1.0, goal_tries=3).shorten(links, lambda: None)
    assert new is links and report.taken == 0 and report.tries == 3
    # with more tries than candidates (one per link before the goal's, links 0-3) the phase
    # ends when they run out
    new, report = goal_cutter([never], penalty=1.0).shorten(links, lambda: None)
    assert new is links and report.taken == 0 and report.tries == 4
    new, report = goal_cutter([Double()], penalty=1.0, goal_tries=0).shorten(links,
                                                                              lambda: None)
    assert new is links and report.tries == 0


def test_a_manoeuvre_without_a_cusp_is_left_to_the_dubins_phase():
    """A Reeds–Shepp path into the goal that is one piece is a Dubins path: the goal phase
    does not try it (here every path into the goal (2, 0, 0) is one straight piece)."""
    links = build(Double(), [1.2, 2.4, 3.0, 2.0], [1, 1, 1, -1])
    double = Double()
    new, report = goal_cutter([double]).shorten(links, lambda: None)
    assert new is links and report.tries == 0 and double.calls == []
    assert GOAL_RADII[0] == 1.0                 # the first radius is ρ_min itself


# -- in the physics --------------------------------------------------------------------------

def test_a_physics_back_and_forth_is_shortened_and_the_plan_replays_exactly(flat_terrain,
                                                                            config):
    """A plan of real local searches with a needless back-and-forth on flat ground (forward
    1.2 m, back 0.8 m to rest, forward to the goal) is cut to one drive; the shortened plan's
    torques, re-simulated open-loop with the true model, reproduce it to 1e-9 and end at rest
    in the goal neighbourhood."""
    from rover_kinoplan import physics
    from rover_kinoplan.planning import Planner, motion
    from rover_kinoplan.planning.low_level import BranchState
    from rover_kinoplan.planning.planner import _trajectory
    from rover_kinoplan.types import Pose2D

    pl = Planner(flat_terrain, config)
    pc = config.planner
    local = pl._local_planners()[0]
    start = Pose2D(2.0, 3.0, 0.0)
    s0 = physics.init(pl.model, pl.packed, start)
    q0 = np.array([start.x, start.y, start.theta])
    links = [Link(SubGoal(q0, 0, 0, 0.0, 0.0, q0[None, :], pc.h_xy, pc.h_theta),
                  LocalResult(BranchState(s0, motion.initial_filter(pl.model, s0)), q0, 0.0,
                              0.0, np.zeros((0, 15)), 0.0))]
    tol_xy, tol_th = pc.goal_tolerance_xy * pc.goal_margin, \
        pc.goal_tolerance_theta * pc.goal_margin
    for x, d, v, is_goal in ((3.2, 1, pc.nominal_speed, False), (2.4, -1, 0.0, False),
                             (4.8, 1, 0.0, True)):
        q = np.array([x, 3.0, 0.0])
        prev = links[-1].subgoal.q
        sg = SubGoal(q, d, 0, v, 0.0, line(prev, q), tol_xy if is_goal else pc.h_xy,
                     tol_th if is_goal else pc.h_theta, is_goal=is_goal,
                     reversal=d == -1)
        res = local.connect(links[-1].result.state, sg, lambda: False)
        assert res is not None, f'sub-goal {x} not reached'
        links.append(Link(sg, res))
    before = plan_cost(links, pc.reversal_penalty, pc.rest_speed)
    v_before = np.concatenate([link.result.segment[:, 7] for link in links[1:]])
    assert count_reversals(v_before, pc.rest_speed) == 2

    cut = Shortcutter([local], pl.free.pose_free, curve_space(config.rover.rho_min, 'dubins'),
                      speed=pc.nominal_speed, penalty=pc.reversal_penalty,
                      rest_speed=pc.rest_speed, tries=pc.shortcut_tries,
                      min_saving=pc.shortcut_min_saving, max_length=pc.shortcut_max_length,
                      step=0.5 * pc.h_xy, cells=pc.cells_per_subgoal,
                      cells_per_m=pc.shortcut_cells_per_m)
    new, report = cut.shorten(links, lambda: None)
    assert report.taken >= 1
    after = plan_cost(new, pc.reversal_penalty, pc.rest_speed)
    assert after < before - 2 * pc.reversal_penalty + 1e-9      # both reversals are gone
    traj = _trajectory(new, float(s0.t))
    assert count_reversals(traj[:, 7], pc.rest_speed) == 0
    # continuity: every piece starts where the previous one ended (time and pose)
    assert np.allclose(np.diff(traj[:, 0]), config.physics.control_dt, atol=1e-9)
    # the true model replays the shortened plan's torques exactly
    s = physics.init(pl.model, pl.packed, start)
    ro = physics.rollout(pl.model, pl.packed, s, traj[:-1, 9:15], check=True)
    assert ro.violation is None
    assert np.allclose(ro.log[:, 1:9], traj[:, 1:9], atol=1e-9)
    assert math.hypot(traj[-1, 1] - 4.8, traj[-1, 2] - 3.0) <= tol_xy
    assert abs(traj[-1, 7]) <= pc.rest_speed
