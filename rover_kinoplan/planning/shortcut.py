"""Shortcuts after the search (issue 14 item 4): drive past needless detours and manoeuvres.

The A* over sub-goals (:mod:`.high_level`) builds its plan from extreme motions on a lattice,
so a plan found early in a hard search keeps the detours of that search: a backup manoeuvre
near the start that a gentler turn would have avoided, or a three-point turn at the goal
because the last motions arrived at the wrong heading (fig6_large_slippery: 6 reversals, four
of them within 0.8 m of the goal).

:class:`Shortcutter` tries to replace a piece of the plan, from the state reached at link i
to the sub-goal of link j > i + 1, by one local search along the shortest Dubins path between
the two poses (driven in link j's direction).  The pieces after j start from another state
then, so each of them is simulated again with its own sub-goal and canonical path; a
shortcut is taken only when every later sub-goal is reached again and the whole plan costs
less than before, cost = driven length + ``reversal_penalty`` per change of travel direction
(the search's own measure, :func:`plan_cost`).  Every piece of the result is therefore a
physics simulation from the exact state where the previous one ended, with every constraint
checked, as in the search.

Candidates are tried best first by their estimated saving (Dubins length instead of the
piece's driven length and reversals), two at a time; the pass ends at the first batch with
no shortcut taken, or after ``tries`` local searches of candidates, so it is deterministic
and bounded.  A pass cut short by the caller's stop (time limit,
cancel) returns the best complete plan found so far.

A second phase then tries manoeuvres into the goal (``goal_tries`` candidates, 0 = none):
the shortest Reeds–Shepp path from the state reached at link i to the goal, at each turning
radius of :data:`GOAL_RADII`, where it has a cusp (one piece is a Dubins path, the first
phase's business), driven piece by piece (split at its cusps; a piece before a
cusp ends there at rest, as does the last one, in the goal).
Why: where the slip bounds hold the yaw rate well below v/ρ_min, no forward path into the
goal can be driven from the plan's last links and the search ends with an overshoot and a
long back-up (fig6_large_slippery: the rover turns at about 0.09 rad/s, a 2.5 m radius at
its final 0.2 m/s); a short back-and-forth at a gentler radius can.  Nothing follows the
goal, so a candidate costs only its own local searches: this phase does not end at a
failed batch, only when its tries or candidates run out.
"""

from __future__ import annotations

import math
import queue
from concurrent.futures import ThreadPoolExecutor
from concurrent.futures import wait as futures_wait
from dataclasses import dataclass, field, replace
from typing import Any, Callable

import numpy as np

from rover_kinoplan.planning.high_level import LocalResult, SubGoal
from rover_kinoplan.planning.lookahead import POLL_S


#: turning radii of the goal manoeuvres, as multiples of ρ_min (measured: the manoeuvres
#: taken on the built-ins and the suite, fig6's and passages-01's, are at 1.3, where their
#: ρ_min candidates fail; in a first version fig6's at 1.6 was driven as well)
GOAL_RADII = (1.0, 1.3, 1.6)


def split_at_cusps(path: np.ndarray) -> list[tuple[int, np.ndarray]]:
    """Pieces of a sampled Reeds–Shepp path between its cusps.

    :param path: samples (n, 3) of (x [m], y [m], θ [rad]), θ the rover's heading
    :return: (direction, samples (k, 3)) per piece, +1 forward along θ, −1 backward; the
        cusp sample ends one piece and starts the next
    """
    path = np.asarray(path, dtype=float)
    if len(path) < 2:
        return []
    d = np.diff(path[:, :2], axis=0)
    along = d[:, 0] * np.cos(path[:-1, 2]) + d[:, 1] * np.sin(path[:-1, 2])
    sgn = np.where(along >= 0.0, 1, -1)
    out, start = [], 0
    for k in range(1, len(sgn) + 1):
        if k == len(sgn) or sgn[k] != sgn[k - 1]:
            out.append((int(sgn[start]), path[start:k + 1]))
            start = k
    return out


def manoeuvre_pieces(curve, q0, q1, step: float,
                     fine: int = 5) -> tuple[np.ndarray, list[tuple[int, np.ndarray]]]:
    """The shortest path of ``curve`` from q0 to q1, split at its cusps.

    Sampled ``fine`` times finer than ``step`` so that a cusp falls within step/fine of a
    sample (at ``step`` a piece could end up to a step short of its cusp and lose that
    length twice); each piece is then thinned back to every ``fine``-th sample, its two
    ends kept.

    :param curve: a :class:`~.ompl_adapter.CurveSpace` (Reeds–Shepp)
    :param q0: start pose (x [m], y [m], θ [rad])
    :param q1: end pose
    :param step: spacing of the returned samples [m]
    :param fine: refinement factor of the sampling that finds the cusps
    :return: the fine samples (n, 3) (for the footprint test) and the pieces as
        :func:`split_at_cusps` gives them, thinned
    """
    path = curve.sample(tuple(q0), tuple(q1), step / fine)
    pieces = []
    for direction, p in split_at_cusps(path):
        keep = np.unique(np.r_[np.arange(0, len(p), fine), len(p) - 1])
        pieces.append((direction, p[keep]))
    return path, pieces


def count_reversals(v: np.ndarray, rest_speed: float) -> int:
    """Number of changes of travel direction in a speed profile.

    :param v: forward speeds [m/s], array (n,)
    :param rest_speed: speeds with |v| below this count as standing [m/s]
    :return: sign changes of v between moving samples
    """
    v = np.asarray(v, dtype=float)
    s = np.sign(v[np.abs(v) > rest_speed])
    return int(np.count_nonzero(s[1:] != s[:-1])) if len(s) > 1 else 0


@dataclass
class Link:
    """One piece of a plan: the sub-goal and what the local planner reached for it.

    :param subgoal: the sub-goal (the start's own for link 0)
    :param result: the reached result (for link 0: the start state, no segment)
    """

    subgoal: SubGoal
    result: LocalResult


def plan_cost(links: list[Link], penalty: float, rest_speed: float) -> float:
    """Cost of a plan [m]: driven length + ``penalty`` per reversal of the travel direction.

    :param links: the plan, link 0 the start
    :param penalty: cost of one reversal [m] (``planner.reversal_penalty``)
    :param rest_speed: speeds below this count as standing [m/s]
    """
    length = sum(link.result.length for link in links[1:])
    speeds = [link.result.segment[:, 7] for link in links[1:]]
    v = np.concatenate(speeds) if speeds else np.zeros(0)
    return length + penalty * count_reversals(v, rest_speed)


@dataclass
class ShortcutReport:
    """What one pass did.

    :param tries: local searches spent on candidate shortcuts
    :param taken: shortcuts taken
    :param cost_before: plan cost before the pass [m]
    :param cost_after: plan cost after the pass [m]
    :param stopped: why the caller's stop ended the pass early (its reason, e.g.
        'timeout' or 'canceled'), else None
    :param work: cells expanded and physics steps of all the pass's local searches, array
        (2,) (filled in by the caller, who knows its planners' counters)
    """

    tries: int = 0
    taken: int = 0
    cost_before: float = 0.0
    cost_after: float = 0.0
    stopped: str | None = None
    work: np.ndarray = field(default_factory=lambda: np.zeros(2, dtype=np.int64))


class Shortcutter:
    """Shortcut pass over a finished plan.

    Candidates are tried in batches of :attr:`BATCH`, on as many threads as there are
    local planners (each search on a planner of its own); of a batch the cheapest success
    is taken.  The batches do not depend on the number of planners, so neither does the plan.

    :param locals_: the local planners (``connect(state, subgoal, should_stop, budget)``), one
        per worker thread; independent instances
    :param is_free: ``is_free(x, y, θ) -> bool``, the rover footprint is clear
    :param curve: a forward-only (Dubins) :class:`~.ompl_adapter.CurveSpace` at ρ_min
    :param speed: nominal speed at a sub-goal that is not a reversal [m/s]
    :param penalty: cost of one reversal [m]
    :param rest_speed: speeds below this count as standing [m/s]
    :param tries: most candidate local searches per pass (0: the pass does nothing)
    :param min_saving: least estimated saving for a candidate to be tried [m]
    :param max_length: longest Dubins path tried as one local search [m]
    :param step: spacing of the canonical path samples and of the footprint test [m]
    :param cells: least cell expansions of a local search (the search's per sub-goal)
    :param cells_per_m: cell expansions of a local search per metre of its path [1/m]
    :param goal_curves: Reeds–Shepp :class:`~.ompl_adapter.CurveSpace` per turning radius of
        the goal manoeuvres (:data:`GOAL_RADII` × ρ_min)
    :param goal_tries: most goal-manoeuvre candidates per pass (0: no such phase)
    :param tol_xy: neighbourhood radius of a manoeuvre's cusp sub-goal [m] (``h_xy``)
    :param tol_theta: neighbourhood yaw half-width of a cusp sub-goal [rad] (``h_theta``)
    :cvar BATCH: candidates tried at a time
    :cvar REPAIR_SKIP: how many later sub-goals a re-simulation may skip where one is not
        reached again (:meth:`_resimulate`)
    """

    BATCH = 2
    REPAIR_SKIP = 2

    def __init__(self, locals_: list, is_free: Callable[[float, float, float], bool], curve, *,
                 speed: float, penalty: float, rest_speed: float, tries: int,
                 min_saving: float, max_length: float, step: float, cells: int,
                 cells_per_m: float, goal_curves: tuple = (), goal_tries: int = 0,
                 tol_xy: float = 0.5, tol_theta: float = 0.35):
        self.locals, self.is_free, self.curve = list(locals_), is_free, curve
        self.speed, self.penalty, self.rest_speed = speed, penalty, rest_speed
        self.tries, self.min_saving, self.max_length, self.step = \
            tries, min_saving, max_length, step
        self.cells, self.cells_per_m = cells, cells_per_m
        self.goal_curves, self.goal_tries = tuple(goal_curves), int(goal_tries)
        self.tol_xy, self.tol_theta = tol_xy, tol_theta

    # -- geometry --------------------------------------------------------------------------
    def _dubins(self, q0, q1, direction: int) -> tuple[float, np.ndarray | None]:
        """Shortest Dubins path from q0 to q1 driven in ``direction``, and its samples.

        :return: (length [m], samples (n, 3) with the headings of the rover, or None when the
            path is longer than ``max_length`` or a footprint along it is not free)
        """
        flip = 0.0 if direction > 0 else math.pi
        a = (float(q0[0]), float(q0[1]), float(q0[2]) + flip)
        b = (float(q1[0]), float(q1[1]), float(q1[2]) + flip)
        length = self.curve.length(a, b)
        if length > self.max_length:
            return length, None
        path = self.curve.sample(a, b, self.step)
        path[:, 2] -= flip
        if not all(self.is_free(float(p[0]), float(p[1]), float(p[2])) for p in path):
            return length, None
        return length, path

    def _budget(self, length: float) -> int:
        """Cell expansions for a local search along a path of ``length`` [m]:
        ``cells_per_m`` per metre, at least the search's budget per sub-goal."""
        return max(self.cells, int(math.ceil(self.cells_per_m * length)))

    def _target(self, prev: int, sg: SubGoal, direction: int,
                canonical: np.ndarray) -> SubGoal:
        """Sub-goal ``sg`` driven to in ``direction`` along ``canonical`` after a link driven
        in direction ``prev`` (0: from rest at the start): its pose and tolerances; at rest
        if ``direction`` reverses ``prev`` (or it is the goal), else at the nominal velocity
        of its own arc."""
        reversal = prev != 0 and direction != prev
        if sg.is_goal or reversal:
            v = omega = 0.0
        else:
            v = direction * self.speed
            omega = sg.turn * self.speed / self.curve.rho
        return replace(sg, direction=direction, v=v, omega=omega, canonical=canonical,
                       reversal=reversal and not sg.is_goal)

    def _drive(self, local, last: Link, sg: SubGoal, direction: int, length: float,
               path: np.ndarray, should_stop) -> Link | None:
        """One local search from the end of ``last`` to ``sg``, driven in ``direction``
        along the Dubins ``path`` of ``length`` [m]; None when the sub-goal is not reached."""
        target = self._target(last.subgoal.direction, sg, direction, path)
        res = local.connect(last.result.state, target, should_stop, self._budget(length))
        return None if res is None else Link(target, res)

    def _connect_dubins(self, local, last: Link, sg: SubGoal, should_stop) -> Link | None:
        """Drive from the end of ``last`` to ``sg`` along the shortest Dubins path in sg's
        direction; None when the path is not clear or the sub-goal is not reached."""
        length, path = self._dubins(last.result.pose, sg.q, sg.direction)
        if path is None:
            return None
        return self._drive(local, last, sg, sg.direction, length, path, should_stop)

    # -- the pass --------------------------------------------------------------------------
    def _candidates(self, links: list[Link], tried: set) -> list:
        """Shortcuts (estimated saving [m], i, j, direction, Dubins length [m], canonical)
        not tried yet, best first.  The goal may be driven to in either direction (it is
        reached at rest); any other sub-goal in its own."""
        n = len(links)
        # cost of the plan up to each link (length + reversals within it)
        prefix = [plan_cost(links[:k + 1], self.penalty, self.rest_speed) for k in range(n)]
        out = []
        for i in range(n - 2):
            pose = links[i].result.pose
            prev = links[i].subgoal.direction
            for j in range(i + 2, n):
                sg = links[j].subgoal
                for direction in ((1, -1) if sg.is_goal else (sg.direction,)):
                    if (id(links[i].result), id(sg), direction) in tried:
                        continue
                    length, path = self._dubins(pose, sg.q, direction)
                    if path is None:
                        continue
                    # an estimate: reversals at the joints of the new piece are not counted
                    extra = self.penalty if (prev != 0 and direction != prev) else 0.0
                    saving = prefix[j] - prefix[i] - (length + extra)
                    if saving >= self.min_saving:
                        out.append((saving, i, j, direction, length, path))
        # best saving first, in steps of min_saving (the savings are estimates: the joints
        # are not simulated yet); among equal ones the earliest start, then the shortcut
        # that replaces the most links
        unit = max(self.min_saving, 1e-9)
        out.sort(key=lambda c: (-math.floor(c[0] / unit + 1e-9), c[1], -c[2], -c[3]))
        return out

    def _goal_candidates(self, links: list[Link], tried: set) -> list:
        """Manoeuvres into the goal (estimated saving [m], i, index of the radius, length
        [m], pieces) not tried yet, best first: shortest Reeds–Shepp paths with at least
        one cusp, pieces as :func:`manoeuvre_pieces` gives them."""
        n = len(links)
        goal = links[-1].subgoal
        prefix = [plan_cost(links[:k + 1], self.penalty, self.rest_speed) for k in range(n)]
        out = []
        for i in range(n - 2):
            pose = tuple(float(a) for a in links[i].result.pose)
            prev = links[i].subgoal.direction
            for r, curve in enumerate(self.goal_curves):
                if (id(links[i].result), id(goal), ('rs', r)) in tried:
                    continue
                length = curve.length(pose, tuple(goal.q))
                if length > self.max_length:
                    continue
                path, pieces = manoeuvre_pieces(curve, pose, goal.q, self.step)
                if len(pieces) < 2:
                    # one piece is a Dubins path: the first phase's (at ρ_min) or a wider
                    # version of it (measured: on side_slope four such candidates at 1.3
                    # and 1.6 ρ_min failed, +1.6 M sim_steps, +55 % planning time)
                    continue
                if not all(self.is_free(float(p[0]), float(p[1]), float(p[2])) for p in path):
                    continue
                dirs = [prev] + [d for d, _ in pieces]
                reversals = sum(1 for a, b in zip(dirs[:-1], dirs[1:]) if a != 0 and a != b)
                saving = prefix[-1] - prefix[i] - (length + self.penalty * reversals)
                if saving >= self.min_saving:
                    out.append((saving, i, r, length, pieces))
        unit = max(self.min_saving, 1e-9)
        out.sort(key=lambda c: (-math.floor(c[0] / unit + 1e-9), c[1], c[2]))
        return out

    def _piece_target(self, prev: int, direction: int, path: np.ndarray,
                      goal: SubGoal | None) -> SubGoal:
        """Sub-goal at the end of one manoeuvre piece driven in ``direction`` after a piece
        or link driven in ``prev``: the goal itself for the last piece, else the piece's end
        pose (a cusp) with the lattice's neighbourhood.  Every piece ends at rest: the next
        one reverses from there.  Measured on fig6: with the cusp reached at the nominal
        speed, as a lattice sub-goal before a reversal is, and the yaw rate of the path's
        end, none of 8 candidates was driven; with the yaw rate of a ρ_min arc, one of the
        fourth pair; at rest, both of the second pair."""
        if goal is not None:
            return replace(goal, direction=direction, v=0.0, omega=0.0, canonical=path,
                           reversal=False)
        dtheta = math.remainder(float(path[-1, 2] - path[-2, 2]), math.tau)
        turn = 0 if abs(dtheta) < 1e-9 else int(math.copysign(1.0, dtheta * direction))
        return SubGoal(np.array(path[-1], dtype=float), direction, turn, 0.0, 0.0, path,
                       self.tol_xy, self.tol_theta, reversal=prev != 0 and direction != prev)

    def _evaluate_manoeuvre(self, local, links: list[Link], candidate,
                            should_stop) -> list[Link] | None:
        """The plan with everything after link i replaced by the manoeuvre's pieces, each
        one local search from where the last ended; None where a piece is not reached."""
        _, i, _, _, pieces = candidate
        out = links[:i + 1]
        for k, (direction, path) in enumerate(pieces):
            if should_stop():
                return None
            last = out[-1]
            goal = links[-1].subgoal if k == len(pieces) - 1 else None
            target = self._piece_target(last.subgoal.direction, direction, path, goal)
            length = float(np.hypot(*np.diff(path[:, :2], axis=0).T).sum())
            res = local.connect(last.result.state, target, should_stop, self._budget(length))
            if res is None:
                return None
            out.append(Link(target, res))
        return out

    def _resimulate(self, local, links: list[Link], i: int, j: int, first: Link,
                    should_stop) -> list[Link] | None:
        """The plan with links i+1..j replaced by ``first`` and every later link simulated
        again from its new start state.

        A later sub-goal that its own local search no longer reaches from the new state is
        tried once more along a Dubins path from where the rover is, and failing that the
        next :attr:`REPAIR_SKIP` sub-goals the same way (the new state may already be past
        it, or turned away from its arc).

        :return: the new plan, or None when some later sub-goal is not reached
        """
        out = links[:i + 1] + [first]
        k = j + 1
        while k < len(links):
            if should_stop():
                return None
            res = local.connect(out[-1].result.state, links[k].subgoal, should_stop)
            if res is not None:
                out.append(Link(links[k].subgoal, res))
                k += 1
                continue
            for m in range(k, min(k + self.REPAIR_SKIP + 1, len(links))):
                link = self._connect_dubins(local, out[-1], links[m].subgoal, should_stop)
                if link is not None:
                    out.append(link)
                    k = m + 1
                    break
            else:
                return None
        return out

    def _evaluate(self, local, links: list[Link], candidate, should_stop) -> list[Link] | None:
        """The whole plan with one shortcut in it, or None where it fails (runs on a worker
        thread with its own local planner)."""
        _, i, j, direction, length, path = candidate
        first = self._drive(local, links[i], links[j].subgoal, direction, length, path,
                            should_stop)
        if first is None:
            return None
        return self._resimulate(local, links, i, j, first, should_stop)

    def shorten(self, links: list[Link],
                should_stop: Callable[[], Any]) -> tuple[list[Link], ShortcutReport]:
        """Shorten a complete plan (its last link reaches the goal).

        :param links: the plan, link 0 the start
        :param should_stop: returns a truthy reason when the caller must stop (polled from
            this thread only)
        :return: the shortened plan (``links`` itself when no shortcut was taken) and a
            report of the pass (its tries and shortcuts count both phases)
        """
        cost = plan_cost(links, self.penalty, self.rest_speed)
        report = ShortcutReport(cost_before=cost, cost_after=cost)
        if (self.tries <= 0 and self.goal_tries <= 0) or len(links) < 3:
            return links, report
        tried: set = set()
        keep = []           # what the ids in ``tried`` name stays alive, so ids stay unique
        free = queue.SimpleQueue()
        for local in self.locals:
            free.put(local)
        stopped = []                 # the stop reason: set by this thread, read by workers

        def halt() -> bool:
            return bool(stopped)

        def run(evaluate, plan, candidate):
            local = free.get()
            try:
                return evaluate(local, plan, candidate, halt)
            finally:
                free.put(local)

        def batch_best(pool, evaluate, plan, batch, cost):
            """Evaluate one batch; the cheapest new plan cheaper than ``cost``, or None
            (also None, with ``report.stopped`` set, when the caller's stop came)."""
            futures = [pool.submit(run, evaluate, plan, c) for c in batch]
            while futures_wait(futures, timeout=POLL_S).not_done:
                if not stopped:
                    reason = should_stop()
                    if reason:
                        stopped.append(reason)
            if stopped:
                report.stopped = stopped[0]
                return None
            best = None
            for f in futures:
                new = f.result()
                if new is not None:
                    new_cost = plan_cost(new, self.penalty, self.rest_speed)
                    if new_cost < cost - 1e-9 and (best is None or new_cost < best[0]):
                        best = (new_cost, new)
            return best

        with ThreadPoolExecutor(max_workers=min(len(self.locals), self.BATCH)) as pool:
            while report.tries < self.tries:
                reason = should_stop()
                if reason:
                    report.stopped = reason
                    break
                batch = self._candidates(links, tried)[:min(self.BATCH,
                                                            self.tries - report.tries)]
                if not batch:
                    break
                for c in batch:
                    tried.add((id(links[c[1]].result), id(links[c[2]].subgoal), c[3]))
                    keep.append((links[c[1]].result, links[c[2]].subgoal))
                report.tries += len(batch)
                best = batch_best(pool, self._evaluate, links, batch, cost)
                if report.stopped:
                    break
                if best is None:
                    # the two best-ranked candidates left failed: the rest promise less
                    # (measured: every shortcut taken on the built-ins and the suite came
                    # from a batch whose predecessors all succeeded)
                    break
                cost, links = best
                report.taken += 1
                report.cost_after = cost
            goal_tries = 0
            while goal_tries < self.goal_tries and not report.stopped:
                reason = should_stop()
                if reason:
                    report.stopped = reason
                    break
                batch = self._goal_candidates(links, tried)[:min(self.BATCH,
                                                                 self.goal_tries - goal_tries)]
                if not batch:
                    break
                goal = links[-1].subgoal
                for c in batch:
                    tried.add((id(links[c[1]].result), id(goal), ('rs', c[2])))
                    keep.append((links[c[1]].result, goal))
                goal_tries += len(batch)
                report.tries += len(batch)
                best = batch_best(pool, self._evaluate_manoeuvre, links, batch, cost)
                if best is not None:
                    cost, links = best
                    report.taken += 1
                    report.cost_after = cost
        return links, report
