"""High planning level (paper §4.1): A* over sub-configurations (x, y, θ).

A node of the graph G is a sub-goal q with its neighbourhood V(q) = {d_xy ≤ h_xy} ×
{|Δθ| ≤ h_θ}.  N⁻ nodes wait in the open list (their incoming arcs are nominal planar arcs);
processing one calls the local planner from the full state reached at its parent, turning it
into an N⁺ node that is either reached (incoming arc = feasible trajectory) or recorded as not
reachable and never retried.  Expanding a reached N⁺ creates up to six new sub-goals — the
extreme kinematic motions forward/backward × (left turn at ρ_min, straight, right turn) held
for ΔT — in neighbourhoods not visited yet, with free footprints along their arcs.  The goal
itself is added (to be reached at rest) once it is within a motion's reach.

Each lattice motion has fallback versions (:meth:`HighLevelSearch.fallback_children`): half
its length, and for a turn twice ρ_min, driven from the pose the rover actually reached, at
half the nominal speed, with ``fallback_penalty`` on their priority.  With ``planner.fallback``
"failed_motions" (the default) a motion that fails from a node hands the node its own
fallback versions at once (a failed reversal does not); "exhausted" waits for the open list
to run dry (the search before issue 14 item 3's change).
In both modes, before the search answers that the open list is exhausted, every reached node
gets all the fallback motions it has not had yet; only when these are exhausted too is there
no plan (NO_VALID_PATH).  Why at once: lattice children start from the nominal sub-goal, but
the rover stands anywhere in V(q), up to h_xy away; where it cannot steer (a low-friction
band ahead) every child that asks for a lateral correction fails, while a shorter motion
along the heading it has succeeds.  Waiting for the open list to run dry (the search before)
left such a node stuck for the whole search: low_friction-01 of the suite timed out with 900
sub-goals processed in front of its first band.

The local planner is an interface (:class:`LocalPlanner`) so this search can be tested with
a kinematic double on tiny maps; the product uses the physics-based one (``low_level``).
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field
from typing import Any, Callable, Protocol

import numpy as np

from rover_kinoplan.planning.lookahead import StopLatch, local_searches
from rover_kinoplan.types import wrap_angle

#: (direction, turn) of the six extreme motions: direction +1 forward / −1 backward,
#: turn +1 left (yaw grows along the arc), 0 straight, −1 right
MOTIONS = ((1, 1), (1, 0), (1, -1), (-1, 1), (-1, 0), (-1, -1))
#: when a node gets its fallback motions (``planner.fallback``, :class:`HighLevelSearch`)
FALLBACK_MODES = ('failed_motions', 'exhausted')


@dataclass
class SubGoal:
    """A sub-goal q_i handed to the local planner.

    :param q: target sub-configuration (x [m], y [m], θ [rad]), array (3,)
    :param direction: +1 reached driving forward, −1 backward (0: the start, at rest)
    :param turn: +1 left arc, 0 straight, −1 right arc (of radius ρ_min)
    :param v: desired translation speed at q (signed) [m/s]
    :param omega: desired yaw rate at q [rad/s]
    :param canonical: the nominal planar path from the parent to q, array (n, 3)
    :param tol_xy: neighbourhood radius to reach [m]
    :param tol_theta: neighbourhood yaw half-width to reach [rad]
    :param is_goal: True for the final goal (to be reached at rest)
    :param reversal: True when reaching q reverses the parent's direction of travel (a cusp)
    :param length: nominal arc length of the motion to q [m] (None: one extreme motion,
        ``motion_length``; fallback motions are shorter)
    """

    q: np.ndarray
    direction: int
    turn: int
    v: float
    omega: float
    canonical: np.ndarray
    tol_xy: float
    tol_theta: float
    is_goal: bool = False
    reversal: bool = False
    length: float | None = None


@dataclass
class LocalResult:
    """A sub-goal reached by the local planner.

    :param state: the full state at the end (opaque to this module)
    :param pose: reached sub-configuration (x, y, θ), array (3,)
    :param v: translation speed at the end [m/s]
    :param omega: yaw rate at the end [rad/s]
    :param segment: trajectory rows after the start state, array (k, 15)
    :param length: planar length of the segment [m]
    """

    state: Any
    pose: np.ndarray
    v: float
    omega: float
    segment: np.ndarray
    length: float


class LocalPlanner(Protocol):
    """What the high level needs from a local planner.

    It may also have ``work() -> (cells expanded, physics steps)``, running totals: the search
    then sums the work of the local searches whose results it used (so the counts do not
    depend on how much was searched ahead).
    """

    def connect(self, state: Any, subgoal: SubGoal,
                should_stop: Callable[[], bool]) -> LocalResult | None:
        """Steer from ``state`` into V(subgoal.q) with the desired velocity, or return None."""


@dataclass
class Node:
    """One node of G (an N⁻ sub-goal, later an N⁺ reached or unreached one)."""

    subgoal: SubGoal
    parent: 'Node | None'
    g_parent: float
    result: LocalResult | None = None
    processed: bool = False
    depth: int = 0
    #: whether this node has had its whole fallback expansion (goal attempt included)
    fallback: bool = False
    #: the lattice motions (direction, turn) whose fallback motions it has had
    fallback_done: set = field(default_factory=set)

    @property
    def g(self) -> float:
        """Cost of the feasible trajectory from the start to this node [m]."""
        return self.g_parent + (self.result.length if self.result is not None else 0.0)


@dataclass
class SearchOutcome:
    """What :meth:`HighLevelSearch.search` returns."""

    goal_node: Node | None
    best_node: Node
    stop_reason: str | None           # None, 'timeout', 'canceled', 'iterations', 'exhausted'
    processed: list = field(default_factory=list)   # every N⁺ node, in processing order
    reached: int = 0
    unreached: int = 0
    #: work of the local searches whose results were used, summed (see ``LocalPlanner.work``)
    work: np.ndarray = field(default_factory=lambda: np.zeros(2, dtype=np.int64))

    def record(self, node: Node, work: np.ndarray) -> None:
        """Count a node the local planner has just processed (reached or not).

        :param node: the node, its ``result`` set
        :param work: the work of its local search, array (2,) (see ``LocalPlanner.work``)
        """
        node.processed = True
        self.processed.append(node)
        self.work += work

    def chain(self, node: Node | None = None) -> list[Node]:
        """Nodes from the start to ``node`` (default: the goal, else the best partial)."""
        node = node or self.goal_node or self.best_node
        out = []
        while node is not None:
            out.append(node)
            node = node.parent
        return out[::-1]


def motion_end(q, direction: int, turn: int, s: float, rho: float) -> np.ndarray:
    """End pose of a planar motion of arc length s from q (exact arc geometry).

    :param q: start (x [m], y [m], θ [rad])
    :param direction: +1 forward, −1 backward
    :param turn: +1 left, 0 straight, −1 right
    :param s: arc length [m]
    :param rho: turning radius [m]
    :return: end pose array (3,)
    """
    x, y, th = float(q[0]), float(q[1]), float(q[2])
    if turn == 0:
        return np.array([x + direction * s * math.cos(th), y + direction * s * math.sin(th), th])
    th1 = th + turn * s / rho
    r = direction * rho / turn
    return np.array([x + r * (math.sin(th1) - math.sin(th)),
                     y - r * (math.cos(th1) - math.cos(th)), wrap_angle(th1)])


def motion_samples(q, direction: int, turn: int, s: float, rho: float, step: float) -> np.ndarray:
    """Poses along a planar motion, array (n, 3), first row q, last row its end."""
    n = max(2, int(math.ceil(s / step)) + 1)
    return np.array([motion_end(q, direction, turn, s * k / (n - 1), rho) for k in range(n)])


class _Neighbourhoods:
    """Spatial hash of visited sub-configurations answering "q lies in some V(q')"."""

    def __init__(self, h_xy: float, h_theta: float):
        self.h_xy, self.h_theta = h_xy, h_theta
        self._cells: dict[tuple[int, int], list] = {}

    def _key(self, q) -> tuple[int, int]:
        return int(math.floor(q[0] / self.h_xy)), int(math.floor(q[1] / self.h_xy))

    def add(self, q) -> None:
        self._cells.setdefault(self._key(q), []).append((float(q[0]), float(q[1]), float(q[2])))

    def remove(self, q) -> None:
        entry = (float(q[0]), float(q[1]), float(q[2]))
        lst = self._cells.get(self._key(q), [])
        if entry in lst:
            lst.remove(entry)

    def count(self, q) -> int:
        """How many stored sub-configurations have q in their neighbourhood."""
        i, j = self._key(q)
        n = 0
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                for (x, y, th) in self._cells.get((i + di, j + dj), ()):
                    if (math.hypot(q[0] - x, q[1] - y) <= self.h_xy
                            and abs(wrap_angle(q[2] - th)) <= self.h_theta):
                        n += 1
        return n

    def visited(self, q) -> bool:
        return self.count(q) > 0


class _Frontier:
    """The A* bookkeeping: the open list of N⁻ nodes, the visited and failed neighbourhoods.

    Open-list entries are ``(f, key, node)`` with ``key`` a push counter: unique, so equal f
    pop in push order and nodes are never compared (the look-ahead workers also key their
    searches by it).

    :param h_xy: neighbourhood radius [m]
    :param h_theta: neighbourhood yaw half-width [rad]
    :param retries: how often a neighbourhood whose sub-goal was not reached may be tried
        again from another parent
    """

    def __init__(self, h_xy: float, h_theta: float, retries: int):
        self.open: list = []
        self.visited = _Neighbourhoods(h_xy, h_theta)
        self.failed = _Neighbourhoods(h_xy, h_theta)
        self.retries = retries
        self._pushed = 0

    def claim(self, sg: SubGoal, fallback: bool = False) -> bool:
        """Whether a new sub-goal may join; if so its neighbourhood counts as visited.

        :param sg: the sub-goal
        :param fallback: a fallback motion (its neighbourhood may have failed any number of
            times: it is tried from another pose, shorter or gentler, as a last resort)
        :return: True for the goal (always) and for a sub-goal in a neighbourhood neither
            visited nor failed more than ``retries`` times
        """
        if sg.is_goal:
            return True
        if self.visited.visited(sg.q) or (not fallback
                                          and self.failed.count(sg.q) > self.retries):
            return False
        self.visited.add(sg.q)
        return True

    def push(self, f: float, node: 'Node') -> None:
        """Put an N⁻ node on the open list with priority f [m]."""
        self._pushed += 1
        heapq.heappush(self.open, (f, self._pushed, node))

    def pop(self) -> tuple[int, 'Node']:
        """Take the node of least f off the open list.

        :return: (its key, the node)
        """
        _, key, node = heapq.heappop(self.open)
        return key, node

    def refuted(self, sg: SubGoal) -> None:
        """Record a sub-goal the local planner did not reach: it is never tried again, but
        its neighbourhood may be, from another parent (at most ``retries`` times)."""
        if not sg.is_goal:
            self.visited.remove(sg.q)
            self.failed.add(sg.q)


class HighLevelSearch:
    """A* over sub-goals with a pluggable local planner.

    :param local: the local planner
    :param is_free: ``is_free(x, y, θ) -> bool`` — rover footprint free, known and on the map
    :param heuristic: ``heuristic(q, goal) -> float`` — cost-to-go estimate [m]
        (:class:`.heuristic.CostToGo`: Reeds–Shepp, with a price on driving backward)
    :param rho: minimum turning radius ρ_min [m]
    :param motion_length: arc length ṽ·ΔT of one extreme motion [m]
    :param speed: nominal speed ṽ at non-reversal sub-goals [m/s]
    :param h_xy: neighbourhood radius [m]
    :param h_theta: neighbourhood yaw half-width [rad]
    :param goal_tol_xy: goal neighbourhood radius [m]
    :param goal_tol_theta: goal neighbourhood yaw half-width [rad]
    :param heuristic_weight: weight w of f = g + arc + w·h (1 = plain A*)
    :param goal_reach_factor: goal becomes a sub-goal when within factor · motion_length
    :param retries: how often a neighbourhood whose sub-goal was not reached may be tried
        again from another parent (the failed sub-goal itself is never retried)
    :param reversal_penalty: cost added to a motion that reverses the direction of travel [m]
    :param fallback_penalty: cost added to a fallback motion's priority [m]
    :param fallback: when a node gets its fallback motions (:meth:`fallback_children`):
        "failed_motions" = those of a lattice motion as soon as that motion failed from it,
        "exhausted" = only when the open list runs dry (which gives every node all of them
        in both modes)
    """

    def __init__(self, local: LocalPlanner, is_free: Callable[[float, float, float], bool],
                 heuristic: Callable, *, rho: float, motion_length: float, speed: float,
                 h_xy: float, h_theta: float, goal_tol_xy: float, goal_tol_theta: float,
                 heuristic_weight: float = 1.0, goal_reach_factor: float = 1.5,
                 retries: int = 0, reversal_penalty: float = 0.0,
                 fallback_penalty: float = 0.0, fallback: str = 'failed_motions'):
        self.local, self.is_free, self.heuristic = local, is_free, heuristic
        self.rho, self.s, self.speed = rho, motion_length, speed
        self.h_xy, self.h_theta = h_xy, h_theta
        self.goal_tol_xy, self.goal_tol_theta = goal_tol_xy, goal_tol_theta
        self.w, self.goal_reach = heuristic_weight, goal_reach_factor
        self.retries = retries
        self.reversal_penalty = reversal_penalty
        if fallback not in FALLBACK_MODES:
            raise ValueError(f'fallback must be one of {FALLBACK_MODES}, got {fallback!r}')
        self.fallback = fallback
        self.fallback_penalty = fallback_penalty

    def _arc_free(self, path: np.ndarray) -> bool:
        return all(self.is_free(float(p[0]), float(p[1]), float(p[2])) for p in path)

    def children(self, node: Node, goal: np.ndarray) -> list[SubGoal]:
        """Sub-goals generated by expanding a reached N⁺ node (visited test excluded).

        :param node: the reached node
        :param goal: goal pose (3,)
        :return: the sub-goals whose arcs are collision-free, goal first when in reach
        """
        # Expand from the nominal sub-goal that was reached within V(q_i), not from the
        # reached pose (the paper): the sub-goals stay on a regular lattice, so small heading
        # errors do not accumulate from motion to motion (narrow corridors).  The start has
        # no nominal pose of its own: it expands from where the rover stands.
        q = node.subgoal.q if node.parent is not None else node.result.pose
        motions = [(d, t, None, self.rho) for d, t in MOTIONS]
        return self._children(q, node.subgoal.direction, goal, motions, self.speed)

    def fallback_children(self, node: Node, goal: np.ndarray, motions=MOTIONS,
                          goal_attempt: bool = True) -> list[SubGoal]:
        """Fallback motions of a reached node (see the module docstring for when).

        What the lattice of :meth:`children` cannot reach may still be reachable by
        shorter or gentler motions, or from where the rover actually stands: each of
        ``motions`` at half the length, and the turns among them at twice ρ_min (full
        length), all from the reached pose, at half the nominal speed.  Their neighbourhoods
        may have failed before (from other parents, by other motions); only visited ones are
        skipped.

        :param node: the reached node
        :param goal: goal pose (3,)
        :param motions: the lattice motions (direction, turn) whose fallbacks are wanted
        :param goal_attempt: whether the goal joins when within reach of a half motion
        :return: the sub-goals whose arcs are collision-free, goal first when in reach
        """
        half = 0.5 * self.s
        wanted = [m for m in MOTIONS if m in motions]
        arcs = [(d, t, half, self.rho) for d, t in wanted]
        arcs += [(d, t, self.s, 2.0 * self.rho) for d, t in wanted if t != 0]
        return self._children(node.result.pose, node.subgoal.direction, goal, arcs,
                              0.5 * self.speed, reach_length=half, goal_attempt=goal_attempt)

    def _children(self, q, prev_dir: int, goal: np.ndarray, motions, speed: float,
                  reach_length: float | None = None,
                  goal_attempt: bool = True) -> list[SubGoal]:
        """Sub-goals at the ends of ``motions`` from q (see :meth:`children`).

        :param q: the pose expanded from (3,)
        :param prev_dir: direction of travel into q (0: the start)
        :param goal: goal pose (3,)
        :param motions: (direction, turn, arc length [m] or None for ``s``, turning radius
            [m]) per motion
        :param speed: nominal speed at a sub-goal that is not a reversal [m/s]
        :param reach_length: motion length of the goal's reach test (default: ``s``)
        :param goal_attempt: whether the goal joins when in reach
        """
        out = []
        step = 0.5 * self.h_xy
        if goal_attempt:
            sg = self._goal_subgoal(q, goal, reach_length)
            if sg is not None:
                out.append(sg)
        for direction, turn, length, rho in motions:
            path = motion_samples(q, direction, turn, self.s if length is None else length,
                                  rho, step)
            if not self._arc_free(path):
                continue
            # A sub-goal reached by reversing the direction of motion is a cusp: the rover
            # is asked to arrive there at rest, otherwise at the nominal velocity of its arc.
            reversal = prev_dir != 0 and direction != prev_dir     # the start is at rest
            v = 0.0 if reversal else direction * speed
            omega = 0.0 if reversal else turn * speed / rho
            out.append(SubGoal(path[-1], direction, turn, v, omega, path, self.h_xy,
                               self.h_theta, reversal=reversal, length=length))
        return out

    def _goal_subgoal(self, q, goal: np.ndarray, reach_length: float | None) -> SubGoal | None:
        """The goal as a sub-goal from q, when it is in reach (see :meth:`_children`)."""
        # The goal joins as a sub-goal once it lies within reach of one motion.  Euclidean
        # reach (not Reeds–Shepp): with a turning radius of a few metres the exact goal pose
        # looks far for small lateral offsets that V(q_goal) tolerates anyway.
        dist = math.hypot(goal[0] - q[0], goal[1] - q[1])
        reach = dist <= self.goal_reach * (self.s if reach_length is None else reach_length)
        # ...and only when the heading error left outside V(q_goal) can be turned within that
        # distance at ρ_min (no turning on the spot: |ω| ≤ |v|/ρ_min).  A goal attempt that
        # must turn more costs a full cell budget and cannot succeed (a corridor exit facing
        # away from the goal produced such attempts at every step of the turn).
        turn = max(0.0, abs(wrap_angle(goal[2] - q[2])) - self.goal_tol_theta)
        if not (reach and self.rho * turn <= dist + self.goal_tol_xy):
            return None
        if not self.is_free(float(goal[0]), float(goal[1]), float(goal[2])):
            return None
        d = goal[:2] - q[:2]
        fwd = 1 if d[0] * math.cos(q[2]) + d[1] * math.sin(q[2]) >= 0.0 else -1
        canon = np.array([q, goal], dtype=float)
        return SubGoal(np.asarray(goal, float), fwd, 0, 0.0, 0.0, canon, self.goal_tol_xy,
                       self.goal_tol_theta, is_goal=True)

    def _priority(self, node: Node, sg: SubGoal, goal: np.ndarray) -> float:
        """f of a child: g of the parent + nominal arc to the sub-goal + weighted cost-to-go."""
        arc = self.heuristic(node.result.pose, sg.q) if sg.is_goal else \
            (self.s if sg.length is None else sg.length)
        if sg.reversal:
            # a cusp stops the rover and costs a local search of its own: like the
            # direction-change penalty of Hybrid A*, it is taken only when it pays
            arc += self.reversal_penalty
        if sg.length is not None:
            # a fallback motion is a last resort: taken over the lattice only when that
            # saves more than the penalty (without it, the fallback motions of every failed
            # motion crowded the open list: side_slope 1.7x the sim_steps, fig7_obstacles
            # a reversal more; BENCHMARKS.md "Fallback motions")
            arc += self.fallback_penalty
        return node.g + arc + self.w * self.heuristic(sg.q, goal)

    def _expand(self, node: Node, goal: np.ndarray, front: _Frontier) -> int:
        """Put the children of a reached node in new neighbourhoods on the open list.

        :return: how many joined the open list
        """
        return self._push(node, self.children(node, goal), goal, front, fallback=False)

    def _expand_fallback(self, node: Node, goal: np.ndarray, front: _Frontier,
                         motions=MOTIONS, goal_attempt: bool = True) -> int:
        """Put the fallback motions of ``motions`` (those it has not had yet) of a reached
        node on the open list; with ``goal_attempt`` its fallback expansion is complete.

        :return: how many joined the open list
        """
        todo = [m for m in motions if m not in node.fallback_done]
        node.fallback_done.update(todo)
        if goal_attempt:
            node.fallback = True
        subgoals = self.fallback_children(node, goal, todo, goal_attempt)
        return self._push(node, subgoals, goal, front, fallback=True)

    def _push(self, node: Node, subgoals: list[SubGoal], goal: np.ndarray, front: _Frontier,
              fallback: bool) -> int:
        """Put the sub-goals of ``node`` that claim a new neighbourhood on the open list.

        :param fallback: they are fallback motions (see :meth:`_Frontier.claim`)
        :return: how many joined the open list
        """
        n = 0
        for sg in subgoals:
            if front.claim(sg, fallback):
                front.push(self._priority(node, sg, goal),
                           Node(sg, node, node.g, depth=node.depth + 1))
                n += 1
        return n

    def _child_failed(self, child: Node, goal: np.ndarray, front: _Frontier) -> None:
        """With ``fallback`` "failed_motions": a lattice motion the local planner did not
        reach hands its parent that motion's fallback versions now."""
        sg = child.subgoal
        # a failed reversal gets none: the rover turns back only where it must, and the open
        # list's exhaustion still gives every node all of its fallback motions
        if (self.fallback == 'failed_motions' and sg.length is None and not sg.is_goal
                and not sg.reversal):
            self._expand_fallback(child.parent, goal, front, [(sg.direction, sg.turn)], False)

    def _fall_back(self, root: Node, processed: list, goal: np.ndarray,
                   front: _Frontier) -> bool:
        """The fallback expansion of the start and of every reached node that has not had
        one, in processing order; whether any new sub-goal joined the open list."""
        pushed = 0
        for node in [root, *processed]:
            if node.result is not None and not node.fallback:
                pushed += self._expand_fallback(node, goal, front)
        return pushed > 0

    def search(self, start_state: Any, start_pose, goal, *, should_stop: Callable[[], str | None],
               max_iterations: int = 100_000,
               on_processed: Callable[[Node], None] | None = None,
               speculative: list | None = None) -> SearchOutcome:
        """Run A* from the (reached) start to the goal.

        With ``speculative`` local planners (independent instances), the local searches run on
        1 + len(speculative) worker threads: the popped sub-goal and the next best ones on the
        open list are connected at the same time (:mod:`.lookahead`).  The nodes are
        processed in the same order and get the same results as one at a time — the plan
        does not change, only the wall time does.

        :param start_state: full state at the start (passed to the local planner)
        :param start_pose: start (x, y, θ)
        :param goal: goal (x, y, θ)
        :param should_stop: returns 'timeout'/'canceled' when the search must end, else None
            (polled from this thread only)
        :param max_iterations: bound on sub-goals processed
        :param on_processed: called after each local-planner call with the processed node
        :param speculative: extra local planners for searching ahead (None or empty: one
            local search at a time, on this thread)
        :return: the outcome (goal node or None, best partial node, stop reason, counters)
        """
        start_pose = np.asarray(start_pose, float)
        goal = np.asarray(goal, float)
        root_sg = SubGoal(start_pose, 0, 0, 0.0, 0.0, start_pose[None, :], self.h_xy,
                          self.h_theta)
        root = Node(root_sg, None, 0.0, LocalResult(start_state, start_pose, 0.0, 0.0,
                                                    np.zeros((0, 15)), 0.0), True)
        outcome = SearchOutcome(None, root, None)
        best_h = self.heuristic(start_pose, goal)
        front = _Frontier(self.h_xy, self.h_theta, self.retries)
        front.visited.add(start_pose)
        self._expand(root, goal, front)
        stop = StopLatch(should_stop)
        with local_searches(self.local, speculative, front.open, stop) as searches:
            while front.open or self._fall_back(root, outcome.processed, goal, front):
                # between sub-goals: the caller's limits first, then the iteration bound
                outcome.stop_reason = should_stop()
                if outcome.stop_reason is None and len(outcome.processed) >= max_iterations:
                    outcome.stop_reason = 'iterations'
                if outcome.stop_reason is not None:
                    return outcome
                key, node = front.pop()
                node.result, work = searches.connect(key, node)
                outcome.record(node, work)
                if on_processed is not None:
                    on_processed(node)
                if node.result is None:
                    if stop.reason is not None:
                        # the local search was cut short, which says nothing about the
                        # sub-goal: the search ends here
                        outcome.stop_reason = stop.reason
                        return outcome
                    outcome.unreached += 1
                    front.refuted(node.subgoal)
                    self._child_failed(node, goal, front)
                    continue
                outcome.reached += 1
                front.visited.add(node.result.pose)
                if node.subgoal.is_goal:
                    outcome.goal_node = outcome.best_node = node
                    return outcome
                h = self.heuristic(node.result.pose, goal)
                if h < best_h:
                    best_h, outcome.best_node = h, node
                self._expand(node, goal, front)
        outcome.stop_reason = 'exhausted'
        return outcome
