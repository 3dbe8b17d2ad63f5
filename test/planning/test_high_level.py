"""High-level A* on tiny maps with a kinematic local-planner double (exact answers)."""

import math

import numpy as np
import pytest

from rover_kinoplan.planning.high_level import (HighLevelSearch, LocalResult, motion_end,
                                                motion_samples)
from rover_kinoplan.planning.ompl_adapter import curve_space


class KinematicDouble:
    """Reaches every sub-goal exactly along its canonical arc, except those it refuses."""

    def __init__(self, refuse=lambda q: False):
        self.refuse = refuse
        self.calls = []

    def connect(self, state, sg, should_stop):
        self.calls.append(tuple(np.round(sg.q, 6)))
        if self.refuse(sg.q):
            return None
        path = sg.canonical
        length = float(np.hypot(*np.diff(path[:, :2], axis=0).T).sum())
        seg = np.zeros((len(path) - 1, 15))
        seg[:, 1:3], seg[:, 4] = path[1:, :2], path[1:, 2]
        return LocalResult(sg.q.copy(), np.asarray(sg.q, float), sg.v, sg.omega, seg, length)


def make(local, is_free=lambda x, y, th=0.0: True, rho=1.0, s=1.0, w=1.0):
    rs = curve_space(rho)
    return HighLevelSearch(local, is_free, rs.length, rho=rho, motion_length=s, speed=0.4,
                           h_xy=0.4, h_theta=0.3, goal_tol_xy=0.2, goal_tol_theta=0.2,
                           heuristic_weight=w, goal_reach_factor=1.5)


def never():
    return None


def test_motion_end_geometry():
    # left quarter circle of radius 2 from the origin ends at (2, 2, π/2)
    assert np.allclose(motion_end((0, 0, 0), 1, 1, math.pi, 2.0), (2.0, 2.0, math.pi / 2))
    # backward right turn mirrors the forward left one in x: ends at (−2, 2, −π/2)... check
    # by the nonholonomic relation dx = direction·cosθ ds along sampled points
    pts = motion_samples((0, 0, 0), -1, -1, 1.0, 2.0, 0.01)
    d = np.diff(pts, axis=0)
    heading = pts[:-1, 2] + 0.5 * d[:, 2]
    assert np.allclose(d[:, 0], -np.cos(heading) * 0.01, atol=1e-6)
    assert np.all(d[:, 2] < 0)        # backward with right turn: yaw decreases


def test_straight_corridor_exact_answer():
    local = KinematicDouble()
    out = make(local).search(None, (0, 0, 0), (3.0, 0, 0), should_stop=never)
    chain = out.chain()
    assert out.goal_node is not None and out.stop_reason is None
    xs = [round(n.result.pose[0], 9) for n in chain]
    assert xs == [0.0, 1.0, 2.0, 3.0]
    assert chain[-1].subgoal.is_goal and chain[-1].subgoal.v == 0.0
    # A*: exactly the three sub-goals on the path were processed, nothing else
    assert len(local.calls) == 3 and out.unreached == 0
    assert chain[-1].g == pytest.approx(3.0)


def test_goal_behind_uses_backward_motions():
    out = make(KinematicDouble()).search(None, (0, 0, 0), (-2.0, 0, 0), should_stop=never)
    chain = out.chain()
    assert out.goal_node is not None
    assert [n.subgoal.direction for n in chain[1:]] == [-1, -1]
    assert chain[-1].g == pytest.approx(2.0)


def test_wall_is_avoided_and_refused_subgoals_never_retried():
    wall = lambda x, y, th=0.0: not (1.2 < x < 1.8 and -0.8 < y < 0.8)
    refuse = lambda q: 2.2 < q[0] < 3.2 and q[1] > 0.7     # the left detour is refused
    local = KinematicDouble(refuse)
    out = make(local, is_free=wall, w=1.5).search(None, (0, 0, 0), (5.0, 0, 0),
                                                  should_stop=never)
    assert out.goal_node is not None
    for n in out.chain():
        samples = n.subgoal.canonical
        assert all(wall(x, y) for x, y in samples[:, :2])
        assert not refuse(n.result.pose)
    assert out.unreached >= 1
    assert len(local.calls) == len(set(local.calls))     # nothing processed twice


def test_enclosed_goal_exhausts():
    box = lambda x, y, th=0.0: not (max(abs(x - 4.0), abs(y)) < 1.5 and max(abs(x - 4.0), abs(y)) > 1.0)
    out = make(KinematicDouble(), is_free=lambda x, y, th: box(x, y) and abs(x) < 8 and abs(y) < 4
               ).search(None, (0, 0, 0), (4.0, 0, 0), should_stop=never)
    assert out.goal_node is None and out.stop_reason == 'exhausted'
    assert out.best_node.result is not None


def test_stop_and_iteration_limit():
    calls = {'n': 0}

    def stop_after_two():
        calls['n'] += 1
        return 'canceled' if calls['n'] > 2 else None

    out = make(KinematicDouble()).search(None, (0, 0, 0), (9.0, 0, 0),
                                         should_stop=stop_after_two)
    assert out.stop_reason == 'canceled' and out.goal_node is None
    out = make(KinematicDouble()).search(None, (0, 0, 0), (9.0, 0, 0), should_stop=never,
                                         max_iterations=3)
    assert out.stop_reason == 'iterations' and len(out.processed) == 3
    assert out.best_node.result.pose[0] == pytest.approx(3.0)


def test_reversal_subgoals_are_at_rest_others_nominal():
    search = make(KinematicDouble())
    out = search.search(None, (0, 0, 0), (1.0, 0, 0), should_stop=never)
    # from the start (at rest) every child carries its nominal velocity
    root_kids = search.children(out.chain()[0], np.array([9.0, 9.0, 0.0]))
    assert all(k.v == pytest.approx(0.4 * k.direction) for k in root_kids)
    first = out.chain()[1]
    kids = search.children(first, np.array([9.0, 9.0, 0.0]))
    fwd = [k for k in kids if k.direction == 1]
    back = [k for k in kids if k.direction == -1]
    assert len(fwd) == 3 and len(back) == 3
    assert all(k.v == pytest.approx(0.4) for k in fwd)
    assert {round(k.omega, 6) for k in fwd} == {0.4, 0.0, -0.4}
    assert all(k.v == 0.0 and k.omega == 0.0 for k in back)


def _reversals(out):
    return sum(1 for n in out.processed if n.subgoal.reversal)


def test_reversal_penalty_defers_cusps_without_changing_the_cost():
    # the goal lies one motion ahead but faces back, with a wall behind it: driving forward
    # and then backing up (a cusp) is one way in; the penalty makes the search try the
    # cusp-free ways first
    wall = lambda x, y, th=0.0: not (1.6 < x < 2.2 and -1.2 < y < 1.2)
    searches = {}
    for penalty in (0.0, 100.0):
        local = KinematicDouble()
        rs = curve_space(1.0)
        search = HighLevelSearch(local, wall, rs.length, rho=1.0, motion_length=1.0, speed=0.4,
                                 h_xy=0.4, h_theta=0.3, goal_tol_xy=0.2, goal_tol_theta=0.2,
                                 heuristic_weight=1.0, goal_reach_factor=1.5,
                                 reversal_penalty=penalty)
        searches[penalty] = search.search(None, (0, 0, 0), (1.0, 0.0, math.pi),
                                          should_stop=never, max_iterations=400)
    plain, penalised = searches[0.0], searches[100.0]
    assert plain.goal_node is not None and penalised.goal_node is not None
    assert _reversals(plain) > _reversals(penalised)
    # g stays the driven length: the penalty orders the search, it is not a trajectory cost
    for out in (plain, penalised):
        chain = out.chain()
        assert chain[-1].g == pytest.approx(sum(n.result.length for n in chain[1:]))
    # the flag marks exactly the backward children of a node that drives forward
    first = [n for n in plain.processed if n.subgoal.direction == 1 and n.result][0]
    kids = make(KinematicDouble()).children(first, np.array([9.0, 9.0, 0.0]))
    assert [k.reversal for k in kids if not k.is_goal] == [k.direction == -1 for k in kids
                                                           if not k.is_goal]


def test_searching_ahead_on_threads_processes_the_same_nodes_in_the_same_order():
    wall = lambda x, y, th=0.0: not (1.2 < x < 1.8 and -0.8 < y < 0.8)
    refuse = lambda q: 2.2 < q[0] < 3.2 and q[1] > 0.7
    outs = []
    for extra in (0, 1, 2):
        doubles = [KinematicDouble(refuse) for _ in range(extra)]
        out = make(KinematicDouble(refuse), is_free=wall, w=1.5).search(
            None, (0, 0, 0), (5.0, 0, 0), should_stop=never, speculative=doubles)
        outs.append(out)
        if extra:
            # the extra planners did take part
            assert sum(len(d.calls) for d in doubles) > 0
    order = [[tuple(np.round(n.subgoal.q, 9)) for n in o.processed] for o in outs]
    assert order[1] == order[0] and order[2] == order[0]
    assert [o.unreached for o in outs] == [outs[0].unreached] * 3
    assert outs[0].unreached >= 1
    for o in outs[1:]:
        assert o.chain()[-1].g == pytest.approx(outs[0].chain()[-1].g)


class GatedDouble(KinematicDouble):
    """Blocks the search of sub-goal ``hold`` until ``need`` other searches have ended."""

    def __init__(self, shared, hold, need):
        super().__init__()
        self.shared, self.hold, self.need = shared, np.asarray(hold, float), need

    def connect(self, state, sg, should_stop):
        sh = self.shared
        if np.allclose(sg.q, self.hold):
            sh['released'] = sh['gate'].wait(timeout=10.0)
        out = super().connect(state, sg, should_stop)
        with sh['lock']:
            sh['done'] += 1
            if sh['done'] >= self.need:
                sh['gate'].set()
        return out


def test_a_worker_that_finishes_ahead_takes_the_next_node_at_once():
    # the first popped sub-goal (straight ahead, (1, 0, 0)) takes long; meanwhile the other
    # worker must go on down the open list instead of idling after one search ahead
    import threading
    shared = {'gate': threading.Event(), 'lock': threading.Lock(), 'done': 0,
              'released': None}
    main, ahead = (GatedDouble(shared, (1.0, 0.0, 0.0), 3) for _ in range(2))
    out = make(main).search(None, (0, 0, 0), (5.0, 0, 0), should_stop=never,
                            speculative=[ahead])
    assert shared['released'] is True
    ref = make(KinematicDouble()).search(None, (0, 0, 0), (5.0, 0, 0), should_stop=never)
    assert ([tuple(np.round(n.subgoal.q, 9)) for n in out.processed]
            == [tuple(np.round(n.subgoal.q, 9)) for n in ref.processed])


def test_frontier_claims_neighbourhoods_and_pops_ties_in_push_order():
    from rover_kinoplan.planning.high_level import SubGoal, _Frontier

    def sg(x, y=0.0, th=0.0, goal=False):
        q = np.array([x, y, th])
        return SubGoal(q, 1, 0, 0.4, 0.0, q[None, :], 0.4, 0.3, is_goal=goal)

    front = _Frontier(0.4, 0.3, retries=1)
    assert front.claim(sg(1.0)) and not front.claim(sg(1.2))       # same neighbourhood
    assert front.claim(sg(1.2, th=1.0))                            # another heading
    assert front.claim(sg(1.0, goal=True)) and front.claim(sg(1.0, goal=True))   # the goal
    # a refuted sub-goal frees its neighbourhood for `retries` more tries
    front.refuted(sg(1.0))
    assert front.claim(sg(1.1))
    front.refuted(sg(1.1))
    assert not front.claim(sg(1.05))                               # failed twice > 1 retry
    for name, f in (('a', 2.0), ('b', 1.0), ('c', 2.0), ('d', 1.0)):
        front.push(f, name)
    assert [front.pop()[1] for _ in range(4)] == ['b', 'd', 'a', 'c']
    assert front.open == []


class ShortReach(KinematicDouble):
    """Reaches only sub-goals whose canonical path is at most ``reach`` long."""

    def __init__(self, reach):
        super().__init__()
        self.reach = reach

    def connect(self, state, sg, should_stop):
        length = float(np.hypot(*np.diff(sg.canonical[:, :2], axis=0).T).sum())
        if length > self.reach + 1e-9:
            self.calls.append(tuple(np.round(sg.q, 6)))
            return None
        return super().connect(state, sg, should_stop)


def test_when_every_full_motion_fails_half_motions_reach_the_goal():
    # full motions (1 m) all fail; only the fallback's half motions (0.5 m) and goal
    # attempts up to 0.75 m are reached: the plan steps along the axis by 0.5 m
    out = make(ShortReach(0.75)).search(None, (0, 0, 0), (3.0, 0, 0), should_stop=never)
    assert out.goal_node is not None and out.stop_reason is None
    xs = [round(float(n.subgoal.q[0]), 6) for n in out.chain()]
    assert xs == [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0]
    assert all(abs(n.subgoal.q[1]) < 1e-9 for n in out.chain())
    # each fallback motion asks for half the nominal speed; the goal is reached at rest
    assert [n.subgoal.v for n in out.chain()[1:-1]] == [0.2] * 5
    assert all(n.subgoal.length == 0.5 for n in out.chain()[1:-1])
    # the old search (no fallback) answered 'exhausted' here after the six full motions
    assert out.unreached >= 6


def test_exhaustion_comes_after_the_fallback_motions_and_no_twice():
    # nothing is reachable: the 6 extreme motions, then the root's fallback expansion
    # (6 half-length motions and 4 turns at 2 rho_min), then exhausted
    local = KinematicDouble(refuse=lambda q: True)
    out = make(local).search(None, (0, 0, 0), (5.0, 0, 0), should_stop=never)
    assert out.goal_node is None and out.stop_reason == 'exhausted'
    assert len(out.processed) == 16 and out.unreached == 16
    lengths = sorted(n.subgoal.length or 1.0 for n in out.processed)
    assert lengths == [0.5] * 6 + [1.0] * 10
    gentle = [n.subgoal for n in out.processed if n.subgoal.length == 1.0]
    # a turn of 1 m at 2 rho_min (2 m) turns 0.5 rad and asks for 0.4 / 2 rad/s
    assert sorted(round(abs(sg.omega), 9) for sg in gentle) == [0.1] * 4
    assert sorted(round(abs(float(sg.q[2])), 6) for sg in gentle) == [0.5] * 4
    assert len(local.calls) == len(set(local.calls))


class Band(KinematicDouble):
    """Full lattice motions that end inside the band 1.2 < x < 2.8 fail (a slippery band the
    rover crosses only in short steps); every shorter motion is reached."""

    def connect(self, state, sg, should_stop):
        if 1.2 < sg.q[0] < 2.8 and (sg.length or 1.0) > 0.5:
            self.calls.append(tuple(np.round(sg.q, 6)))
            return None
        return super().connect(state, sg, should_stop)


def band_search(mode, penalty=0.0):
    box = lambda x, y, th=0.0: -1.0 < x < 5.0 and abs(y) < 2.0
    search = HighLevelSearch(Band(), box, curve_space(1.0).length, rho=1.0, motion_length=1.0,
                             speed=0.4, h_xy=0.4, h_theta=0.3, goal_tol_xy=0.2,
                             goal_tol_theta=0.2, heuristic_weight=1.0, goal_reach_factor=1.5,
                             fallback=mode, fallback_penalty=penalty)
    return search.search(None, (0, 0, 0), (4.0, 0, 0), should_stop=never)


def path_of(out):
    return [(round(float(n.subgoal.q[0]), 3), round(float(n.subgoal.q[1]), 3), n.subgoal.length)
            for n in out.chain()]


def test_a_failed_motion_gets_its_fallback_motions_at_once():
    # 'failed_motions': when the straight motion into the band fails from (1, 0), its half
    # motion is tried next; the band is crossed in two half steps, the open list never ran
    # dry and only 7 sub-goals were processed (2 of them not reached)
    out = band_search('failed_motions')
    assert out.goal_node is not None and out.stop_reason is None
    assert path_of(out) == [(0.0, 0.0, None), (1.0, 0.0, None), (1.5, 0.0, 0.5), (2.0, 0.0, 0.5),
                            (3.0, 0.0, None), (4.0, 0.0, None)]
    assert len(out.processed) == 7 and out.unreached == 2
    # the fallback motions ask for half the nominal speed
    assert [n.subgoal.v for n in out.chain()[2:4]] == [0.2, 0.2]


def test_fallback_only_when_exhausted_explores_the_whole_box_first():
    # 'exhausted' (the search before issue 14 item 3's change): the same path, but only
    # after every lattice neighbourhood of the box was tried and the open list ran dry
    out = band_search('exhausted')
    assert out.goal_node is not None
    assert path_of(out) == path_of(band_search('failed_motions'))
    assert len(out.processed) == 579 and out.unreached == 140


def test_the_fallback_penalty_delays_fallback_motions():
    # with a penalty of 2 m in f the lattice detours that cost less are tried first: more
    # sub-goals processed before the band is crossed in half steps, the path the same
    cheap, dear = band_search('failed_motions'), band_search('failed_motions', 2.0)
    assert path_of(dear) == path_of(cheap)
    assert len(dear.processed) > len(cheap.processed)


def test_unknown_fallback_mode_is_refused():
    with pytest.raises(ValueError, match='fallback must be one of'):
        HighLevelSearch(Band(), lambda x, y, th=0.0: True, curve_space(1.0).length, rho=1.0,
                        motion_length=1.0, speed=0.4, h_xy=0.4, h_theta=0.3, goal_tol_xy=0.2,
                        goal_tol_theta=0.2, fallback='sometimes')
