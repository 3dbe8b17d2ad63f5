"""The planner facade (layer 3 of docs/ARCHITECTURE.md): validation, search, result assembly.

``Planner(terrain, config).plan(start, goal, budget, ...)`` validates the request first
(non-finite → INVALID_REQUEST, off the map → START/GOAL_OUTSIDE_MAP, footprint occupied →
INVALID_START/INVALID_GOAL), answers start == goal with a settled one-row trajectory, answers
a goal outside the start's free component (flood fill) or on a plane too steep to stand on
in any heading (:meth:`Planner.goal_plane_tilt`) or beyond frictionless ground that cannot
be crossed on momentum (:attr:`Planner.momentum`) with NO_VALID_PATH at once, and
otherwise runs the two-level search: the high-level A* (:mod:`.high_level`) with the
physics-based local planner (:mod:`.low_level`), and on success the shortcut pass
(:mod:`.shortcut`), which re-simulates the plan past needless detours and manoeuvres.  With
``planner.robust_trials`` > 0 the plan is then driven in that many perturbed worlds with its
tracking law (:mod:`.robustness`); while a trial fails, up to ``planner.robust_attempts`` − 1
further searches with tightened constraint margins may replace it.  The
time limit and the cancel callable are polled between sub-goals and between the simulated
motions of every cell expansion.

The budget (time limit, iteration bound) comes with each request (:class:`.budget.Budget`);
the planner never reads it from its configuration, so one planner serves any budget.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import os
import time
from typing import Callable

import numpy as np

from rover_kinoplan import physics
from rover_kinoplan.config import KinoplanConfig
from rover_kinoplan.planning.body_check import check_trajectory
from rover_kinoplan.planning.budget import Budget
from rover_kinoplan.planning.freespace import FreeSpace
from rover_kinoplan.planning.momentum import MomentumReach
from rover_kinoplan.planning.heuristic import CostToGo
from rover_kinoplan.planning.high_level import HighLevelSearch
from rover_kinoplan.planning import motion
from rover_kinoplan.physics.api import static_sinkage
from rover_kinoplan.physics.layout import P_CLEAR_MIN
from rover_kinoplan.planning.low_level import BranchState, PhysicsLocalPlanner, state_row
from rover_kinoplan.planning.progress import PlanProgress
from rover_kinoplan.planning.ompl_adapter import curve_space
from rover_kinoplan.planning.shortcut import GOAL_RADII, Link, ShortcutReport, Shortcutter
from rover_kinoplan.types import PlannerStatus, PlanResult, PlanStats, Pose2D

#: the tightest constraint margin a robustness attempt plans with [-] (the schema's lower bound)
_MIN_MARGIN = 0.1

_STOP_STATUS = {'timeout': PlannerStatus.TIMEOUT, 'canceled': PlannerStatus.CANCELED,
                'iterations': PlannerStatus.TIMEOUT, 'exhausted': PlannerStatus.NO_VALID_PATH}


class Planner:
    """Two-level kinodynamic planner on one terrain.

    :param terrain: the terrain (immutable; swap the planner to change it)
    :param config: all parameters (rover, physics, planner sections are used; not the
        budget fields of the planner section, see :func:`.budget.planner_key`)
    """

    def __init__(self, terrain, config: KinoplanConfig | None = None):
        self.terrain = terrain
        self.config = config or KinoplanConfig()
        self.model = physics.build_model(self.config.rover, self.config.physics)
        self.search_model = _search_model(self.config)
        self.packed = physics.pack_terrain(terrain, self.config.rover.wheel_radius)
        self.free = FreeSpace(terrain, self.config.rover)
        self._momentum: MomentumReach | None = None

    # -- validation ---------------------------------------------------------------------------
    def _footprint_ok(self, p: Pose2D) -> bool:
        c, s = math.cos(p.theta), math.sin(p.theta)
        r = self.free.radius
        return all(self.terrain.footprint_free(p.x + o * c, p.y + o * s, r)
                   for o in self.free.offsets)

    def _on_map(self, p: Pose2D) -> bool:
        return bool(self.terrain.grid.contains(p.x, p.y)) and bool(self.terrain.is_known(p.x, p.y))

    def _footprint_on_map(self, p: Pose2D) -> bool:
        """Whether the rover footprint at ``p`` lies on the known map: every footprint disc's
        centre and its four extreme points (± radius along x and y)."""
        c, s = math.cos(p.theta), math.sin(p.theta)
        r = self.free.radius
        for o in self.free.offsets:
            x, y = p.x + o * c, p.y + o * s
            for dx, dy in ((0.0, 0.0), (r, 0.0), (-r, 0.0), (0.0, r), (0.0, -r)):
                if not (bool(self.terrain.grid.contains(x + dx, y + dy))
                        and bool(self.terrain.is_known(x + dx, y + dy))):
                    return False
        return True

    def relax_goal(self, goal: Pose2D, tolerance: float) -> Pose2D | None:
        """The nearest goal within ``tolerance`` whose footprint is free (nav_msgs/GetPlan's
        tolerance: how far an obstructed goal may move in x and y; the heading is kept).

        Candidates lie on rings around the goal, one grid resolution apart (at most 64 rings:
        the search spans the tolerance, capped at 64 resolutions), 8 directions on the first
        ring and more on the outer ones, nearest first.

        :param goal: the requested goal
        :param tolerance: largest displacement [m], ≥ 0
        :return: ``goal`` itself when its footprint is free, the nearest free candidate, or
            None when there is none within the tolerance
        """
        if self._footprint_ok(goal):
            return goal
        step = self.terrain.grid.resolution
        rings = min(64, int(math.floor(tolerance / step)))
        for k in range(1, rings + 1):
            radius = k * step
            n = 8 * k
            for m in range(n):
                a = 2.0 * math.pi * m / n
                q = Pose2D(goal.x + radius * math.cos(a), goal.y + radius * math.sin(a),
                           goal.theta)
                if self._on_map(q) and self._footprint_ok(q):
                    return q
        return None

    def validate(self, start: Pose2D, goal: Pose2D) -> tuple[PlannerStatus, str] | None:
        """Check a request before any search.

        :param start: start pose
        :param goal: goal pose
        :return: (status, message) of the first problem found, or None when valid
        """
        for name, p in (('start', start), ('goal', goal)):
            if not isinstance(p, Pose2D) or not p.is_finite():
                return PlannerStatus.INVALID_REQUEST, f'{name} pose must be three finite numbers'
        if not self._on_map(start):
            return PlannerStatus.START_OUTSIDE_MAP, \
                f'start ({start.x:.2f}, {start.y:.2f}) is outside the known map'
        if not self._on_map(goal):
            return PlannerStatus.GOAL_OUTSIDE_MAP, \
                f'goal ({goal.x:.2f}, {goal.y:.2f}) is outside the known map'
        if not self._footprint_ok(start):
            if not self._footprint_on_map(start):
                return PlannerStatus.START_OUTSIDE_MAP, \
                    f'start ({start.x:.2f}, {start.y:.2f}): rover footprint leaves the known map'
            return PlannerStatus.INVALID_START, \
                f'start ({start.x:.2f}, {start.y:.2f}): rover footprint is occupied'
        if not self._footprint_ok(goal):
            if not self._footprint_on_map(goal):
                return PlannerStatus.GOAL_OUTSIDE_MAP, \
                    f'goal ({goal.x:.2f}, {goal.y:.2f}): rover footprint leaves the known map'
            return PlannerStatus.INVALID_GOAL, \
                f'goal ({goal.x:.2f}, {goal.y:.2f}): rover footprint is occupied'
        return None

    #: largest deviation from a plane [m] for which :meth:`goal_plane_tilt` trusts the plane
    PLANE_TOLERANCE = 0.005

    def max_rest_tilt(self) -> float:
        """Largest ground tilt at which the rover can stand in some heading [rad].

        At rest on a plane of tilt τ the body lies parallel to it, with cos τ = cos φ cos ψ
        (roll φ, pitch ψ); both within their bounds needs τ ≤ acos(cos φ_max cos ψ_max)
        (39.6° for 0.5 rad each).  A deviation ε of the ground from the plane
        (:attr:`PLANE_TOLERANCE`) can tilt the body by up to atan(2ε / L) more (L the
        wheelbase), which is added as a margin.
        """
        rv = self.config.rover
        return (math.acos(math.cos(rv.roll_max) * math.cos(rv.pitch_max))
                + math.atan(2.0 * self.PLANE_TOLERANCE / rv.length))

    def goal_plane_tilt(self, goal: Pose2D, tol_xy: float) -> float | None:
        """Tilt of the ground the rover must stand on to end within ``tol_xy`` of the goal,
        when that ground is a plane.

        Why: the goal is to be reached at rest, and on ground too steep to stand on in any
        heading no search can succeed — it would only run to its time limit exploring the
        slope below (suite tasks infeasible-03..05).  Only a plane is judged, because there
        the body tilt is known exactly; anything else (relief, unknown cells, obstacles
        nearby that the body could lean on) returns None and leaves the answer to the
        search.

        :param goal: the goal pose
        :param tol_xy: goal radius [m]
        :return: the plane's tilt [rad] over the disc of radius ``tol_xy`` + the rover's
            contact reach (half its diagonal over the wheel rims) around the goal, or None
            when that ground is not a plane within :attr:`PLANE_TOLERANCE`
        """
        rv = self.config.rover
        reach = math.hypot(0.5 * rv.length + rv.wheel_radius,
                           0.5 * (rv.track + rv.wheel_width))
        radius = tol_xy + reach
        # the window also covers a wheelbase around the disc, for the obstacle test
        outer = radius + rv.length
        grid = self.terrain.grid
        z = grid.elevation
        res = grid.resolution
        ny, nx = z.shape
        i0 = max(0, int(math.floor((goal.x - outer - grid.origin[0]) / res)))
        i1 = min(nx - 1, int(math.ceil((goal.x + outer - grid.origin[0]) / res)))
        j0 = max(0, int(math.floor((goal.y - outer - grid.origin[1]) / res)))
        j1 = min(ny - 1, int(math.ceil((goal.y + outer - grid.origin[1]) / res)))
        if i1 <= i0 or j1 <= j0:
            return None
        xs = grid.origin[0] + res * np.arange(i0, i1 + 1)
        ys = grid.origin[1] + res * np.arange(j0, j1 + 1)
        X, Y = np.meshgrid(xs, ys)
        Z = z[j0:j1 + 1, i0:i1 + 1]
        dist = np.hypot(X - goal.x, Y - goal.y)
        # an obstacle or a blocked cell near the goal could prop the body up: no proof
        if self.terrain.occupancy[j0:j1 + 1, i0:i1 + 1][dist <= outer].any():
            return None
        inside = dist <= radius
        if inside.sum() < 3 or not np.isfinite(Z[inside]).all():
            return None
        A = np.stack([X[inside] - goal.x, Y[inside] - goal.y, np.ones(int(inside.sum()))],
                     axis=1)
        coef, *_ = np.linalg.lstsq(A, Z[inside], rcond=None)
        if np.abs(A @ coef - Z[inside]).max() > self.PLANE_TOLERANCE:
            return None
        return math.atan(math.hypot(coef[0], coef[1]))

    @property
    def momentum(self) -> MomentumReach:
        """The energy-bounded flood fill over frictionless ground (:mod:`.momentum`), built
        on first use (a few ms; nothing at all on a map without μ = 0 ground)."""
        if self._momentum is None:
            moduli = np.asarray(self.terrain.regions.soil_modulus)
            soft = moduli[moduli > 0.0]
            soil = static_sinkage(self.model, float(soft.min())) if soft.size else 0.0
            self._momentum = MomentumReach(self.terrain, self.config.rover, self.config.physics,
                                           self.free, static_sinkage(self.model, 0.0),
                                           soil)
        return self._momentum

    # -- planning -----------------------------------------------------------------------------
    def plan(self, start: Pose2D, goal: Pose2D, budget: Budget, *,
             cancel: Callable[[], bool] | None = None,
             progress: Callable[[dict], None] | None = None,
             goal_tolerance_xy: float | None = None) -> PlanResult:
        """Plan a feasible trajectory and its wheel torques from start to goal.

        :param start: start pose (z, roll, pitch follow from settling)
        :param goal: goal pose, to be reached at rest within the goal tolerances
        :param budget: time limit and iteration bound of this search
            (``Budget.from_config(config.planner)`` for the configured defaults)
        :param cancel: returns True to stop the search (polled often)
        :param progress: called ≥ 2 Hz while searching, and once at its end, with
            ``elapsed_s``, ``subgoals_processed``, ``subgoals_not_reached``,
            ``best_cost_to_go_m`` (:class:`.progress.PlanProgress`)
        :param goal_tolerance_xy: goal radius [m] (default ``planner.goal_tolerance_xy``)
        :return: the result; only SUCCESS carries a complete trajectory to the goal
        """
        t0 = time.perf_counter()
        pc = self.config.planner
        limit = float(budget.time_limit_s)
        tol_xy = pc.goal_tolerance_xy if goal_tolerance_xy is None else float(goal_tolerance_xy)
        if not (math.isfinite(limit) and limit > 0.0):
            return _result(t0, goal, PlannerStatus.INVALID_REQUEST,
                           f'time limit must be > 0 s, got {limit}')
        problem = self.validate(start, goal)
        if problem is not None:
            return _result(t0, goal, *problem)
        state = physics.init(self.model, self.packed, start)
        t_start = float(state.t)
        if start.distance(goal) <= tol_xy and start.yaw_error(goal) <= pc.goal_tolerance_theta:
            return _result(t0, goal, PlannerStatus.SUCCESS, '', state_row(state, t_start)[None, :])
        if not self.free.connected((start.x, start.y), (goal.x, goal.y)):
            return _result(t0, goal, PlannerStatus.NO_VALID_PATH,
                           'goal is not connected to the start in the free space')
        tilt = self.goal_plane_tilt(goal, tol_xy)
        if tilt is not None and tilt > self.max_rest_tilt():
            return _result(t0, goal, PlannerStatus.NO_VALID_PATH,
                           f'the ground around the goal is a plane tilted {math.degrees(tilt):.1f}'
                           f' deg: at rest on it |roll| or |pitch| exceeds its bound in every '
                           f'heading (largest tilt {math.degrees(self.max_rest_tilt()):.1f} deg)')
        why = self.momentum.goal_unreachable(start, goal, tol_xy)
        if why is not None:
            return _result(t0, goal, PlannerStatus.NO_VALID_PATH, why)

        result = self._search(state, t_start, start, goal, budget, tol_xy, t0, cancel, progress)
        if result.success and pc.robust_trials > 0:
            result = self._robust(result, state, t_start, start, goal, budget, tol_xy, t0,
                                  cancel, progress)
        return result

    def _search(self, state, t_start: float, start: Pose2D, goal: Pose2D, budget: Budget,
                tol_xy: float, t0: float, cancel, progress) -> PlanResult:
        """One two-level search and its shortcut pass, within ``budget`` counted from t0.

        :param state: the settled start state (not modified)
        :param t_start: its time [s]
        """
        rs = curve_space(self.config.rover.rho_min)
        goal_q = np.array([goal.x, goal.y, goal.theta])
        watch = PlanProgress(t0, float(budget.time_limit_s), lambda pose: rs.length(pose, goal_q),
                             rs.length((start.x, start.y, start.theta),
                                       (goal.x, goal.y, goal.theta)),
                             cancel=cancel, progress=progress)
        local, *ahead = self._local_planners()
        out = self._high_level(local, tol_xy).search(
            BranchState(state.copy(), motion.initial_filter(self.model, state)),
            (start.x, start.y, start.theta), goal_q, should_stop=watch.should_stop,
            max_iterations=int(budget.max_iterations), on_processed=watch.on_processed,
            speculative=ahead)
        links = [Link(n.subgoal, n.result) for n in out.chain()]
        shortened, report = links, ShortcutReport()
        if out.goal_node is not None:
            shortened, report = self._shortcut(links, [local, *ahead], watch.should_stop)
        watch.report()
        result = self._assemble(out, links, shortened, report, t0, t_start, goal, budget)
        if result.success and self.config.planner.robust_trials > 0:
            result = self._check(result, start, goal, watch.should_stop, len(ahead) + 1, t0)
        return result

    def _robust(self, result: PlanResult, state, t_start: float, start: Pose2D, goal: Pose2D,
                budget: Budget, tol_xy: float, t0: float, cancel, progress) -> PlanResult:
        """Plan again with tighter constraint margins while the check finds the plan fragile.

        Attempt k (1 ≤ k < ``planner.robust_attempts``) searches with ``constraint_margin``
        − k·``robust_margin_step`` (slip, roll and pitch bounds all tightened), in what is
        left of the time limit, and is checked in the same perturbed worlds.  The passes stop
        at the first plan that succeeds in every trial, at the time limit or at a cancel; the
        plan with the most successful trials is returned (the earlier on a tie).  Its
        ``robustness`` says which margin it was planned with and how many plans were
        checked; ``sim_steps`` and ``cells_expanded`` count every attempt's work.
        """
        pc = self.config.planner
        best, tried = result, [result]
        for k in range(1, pc.robust_attempts):
            rob = best.robustness
            if rob['trials_run'] < rob['trials'] or rob['success'] == rob['trials']:
                break               # out of time, or nothing left to gain
            margin = pc.constraint_margin - k * pc.robust_margin_step
            if margin < _MIN_MARGIN or (cancel is not None and cancel()):
                break
            if time.perf_counter() - t0 >= float(budget.time_limit_s):
                break
            alt = self._variant(margin)._search(state, t_start, start, goal, budget, tol_xy,
                                                t0, cancel, progress)
            tried.append(alt)
            if alt.status is PlannerStatus.CANCELED:
                break
            if (alt.success and alt.robustness['trials_run'] == alt.robustness['trials']
                    and alt.robustness['success'] > rob['success']):
                best = alt
        k_best = next(k for k, r in enumerate(tried) if r is best)
        margin = round(pc.constraint_margin - k_best * pc.robust_margin_step, 9)
        best.robustness = dict(best.robustness, attempts=len(tried),
                               constraint_margin=float(margin))
        best.stats.sim_steps = sum(r.stats.sim_steps for r in tried)
        best.stats.cells_expanded = sum(r.stats.cells_expanded for r in tried)
        best.stats.planning_time_s = time.perf_counter() - t0
        if any(r.status is PlannerStatus.CANCELED for r in tried):
            best.status, best.message = PlannerStatus.CANCELED, 'planning was canceled'
        return best

    def _variant(self, margin: float) -> 'Planner':
        """This planner with another ``constraint_margin`` (terrain, models and free space
        shared; only the search model and the configuration differ)."""
        other = copy.copy(self)
        other.config = dataclasses.replace(
            self.config, planner=dataclasses.replace(self.config.planner,
                                                     constraint_margin=margin))
        other.search_model = _search_model(other.config)
        return other

    def _check(self, result: PlanResult, start: Pose2D, goal: Pose2D, should_stop,
               threads: int, t0: float) -> PlanResult:
        """The planner's own robustness check of a successful plan (:mod:`.robustness`):
        ``planner.robust_trials`` trials in perturbed worlds, driven with the plan's
        tracking law; the figures go with the result (``result.robustness``).

        The time limit skips the trials not yet started (the plan stays SUCCESS); a cancel
        answers CANCELED with the plan, as during the shortcut pass.  The check's time is
        part of the planning time.
        """
        from rover_kinoplan.config.tracking import law_vector, tracking_law
        from rover_kinoplan.planning import robustness
        world = robustness.World(self.terrain, self.config, start, goal)
        reasons = []

        def stop():
            why = should_stop()
            if why is not None:
                reasons.append(why)
            return why is not None

        result.robustness = robustness.check(
            world, result.trajectory, law_vector(tracking_law(self.config)),
            self.config.planner.robust_trials, threads=threads, should_stop=stop)
        result.stats.planning_time_s = time.perf_counter() - t0
        if 'canceled' in reasons:
            result.status, result.message = PlannerStatus.CANCELED, 'planning was canceled'
        return result

    def _shortcut(self, links: list[Link], planners: list[PhysicsLocalPlanner],
                  should_stop) -> tuple[list[Link], ShortcutReport]:
        """The shortcut pass over a plan that reaches the goal (:mod:`.shortcut`).

        :param links: the plan, link 0 the start
        :param planners: the search's local planners (one per thread)
        :param should_stop: the search's stop poll (time limit, cancel)
        :return: the shortened plan and the pass's report (with the ``work`` of all its
            local searches)
        """
        pc = self.config.planner
        before = np.sum([p.work() for p in planners], axis=0)
        cut = Shortcutter(
            planners, self.free.pose_free, curve_space(self.config.rover.rho_min, 'dubins'),
            speed=pc.nominal_speed, penalty=pc.reversal_penalty, rest_speed=pc.rest_speed,
            tries=pc.shortcut_tries, min_saving=pc.shortcut_min_saving,
            max_length=pc.shortcut_max_length, step=0.5 * pc.h_xy,
            cells=pc.cells_per_subgoal, cells_per_m=pc.shortcut_cells_per_m,
            goal_curves=[curve_space(f * self.config.rover.rho_min, 'reeds_shepp')
                         for f in GOAL_RADII],
            goal_tries=pc.shortcut_goal_tries, tol_xy=pc.h_xy, tol_theta=pc.h_theta)
        shortened, report = cut.shorten(links, should_stop)
        report.work = (np.sum([p.work() for p in planners], axis=0) - before).astype(np.int64)
        return shortened, report

    def _local_planners(self) -> list[PhysicsLocalPlanner]:
        """One local planner per search thread (``planner.threads``; 0 = min(2, CPU cores)).

        :return: the main one first, then those that search ahead on worker threads (all
            share the read-only packed terrain; every simulated motion makes its own scratch)
        """
        pc = self.config.planner
        threads = pc.threads if pc.threads > 0 else min(2, os.cpu_count() or 1)
        return [PhysicsLocalPlanner(self.search_model, self.packed, self.config, self.free)
                for _ in range(threads)]

    def _high_level(self, local: PhysicsLocalPlanner, tol_xy: float) -> HighLevelSearch:
        """The A* over sub-goals of one plan.

        :param local: the main local planner
        :param tol_xy: goal radius of this request [m]; the search aims for
            ``planner.goal_margin`` of it, and of the yaw tolerance
        """
        pc = self.config.planner
        return HighLevelSearch(
            local, self.free.pose_free,
            CostToGo(self.config.rover.rho_min, pc.heuristic_reversal_cost),
            rho=self.config.rover.rho_min, motion_length=pc.nominal_speed * pc.delta_t,
            speed=pc.nominal_speed, h_xy=pc.h_xy, h_theta=pc.h_theta,
            goal_tol_xy=tol_xy * pc.goal_margin,
            goal_tol_theta=pc.goal_tolerance_theta * pc.goal_margin,
            heuristic_weight=pc.heuristic_weight,
            goal_reach_factor=pc.goal_reach_factor, retries=pc.subgoal_retries,
            reversal_penalty=pc.reversal_penalty,
            fallback=pc.fallback, fallback_penalty=pc.fallback_penalty)

    def _assemble(self, out, links: list[Link], shortened: list[Link],
                  report: ShortcutReport, t0: float, t_start: float, goal: Pose2D,
                  budget: Budget) -> PlanResult:
        """The result of a search: its trajectory (to the goal, else to the best partial
        node), Table 1 counts and search tree, status and message from how it ended.

        :param out: the :class:`~.high_level.SearchOutcome`
        :param links: the search's plan (to the goal, else to the best partial node)
        :param shortened: the plan after the shortcut pass (``links`` when none ran)
        :param report: the pass's report
        :param t0: clock reading when the plan started [s]
        :param t_start: time of the start state [s] (the trajectory's clock starts at 0)
        :param goal: the goal pose
        :param budget: the search's budget (for the messages)
        """
        stats = PlanStats()
        stats.subgoals_processed = len(out.processed)
        stats.subgoals_not_reached = out.unreached
        # the work of the local searches whose results the search used: the same for any
        # thread count (searches done ahead and never needed are not counted); the shortcut
        # pass's work is all counted (its batches do not depend on the thread count)
        work = out.work + report.work
        stats.cells_expanded, stats.sim_steps = (int(v) for v in work)
        stats.shortcuts_tried, stats.shortcuts_taken = report.tries, report.taken
        traj = _trajectory(shortened, t_start)
        tree = _tree(out)
        stats.subgoals_on_path = len(shortened) - 1
        if out.goal_node is not None:
            # the true obstacle shapes (fcl) vouch for the disc-cover search's body poses
            hit = check_trajectory(self.terrain, self.model, traj)
            if hit is not None and shortened is not links:
                # a shortcut the disc cover let through: the search's own plan instead
                stats.shortcuts_taken = 0
                stats.subgoals_on_path = len(links) - 1
                traj = _trajectory(links, t_start)
                hit = check_trajectory(self.terrain, self.model, traj)
            if hit is not None:
                return _result(t0, goal, PlannerStatus.NO_VALID_PATH, hit.message, traj, tree,
                               stats)
            if report.stopped == 'canceled':
                # a cancel is obeyed even after the goal was found (the caller no longer
                # wants the answer); the plan found so far goes with it
                return _result(t0, goal, PlannerStatus.CANCELED, 'planning was canceled',
                               traj, tree, stats)
            return _result(t0, goal, PlannerStatus.SUCCESS, '', traj, tree, stats)
        reason = out.stop_reason or 'exhausted'
        msg = {'timeout': f'time limit of {float(budget.time_limit_s):g} s reached before the '
                          'goal',
               'canceled': 'planning was canceled',
               'iterations': f'iteration limit of {int(budget.max_iterations)} sub-goals '
                             'reached before the goal',
               'exhausted': 'every reachable sub-goal was explored without reaching the goal'
               }[reason]
        return _result(t0, goal, _STOP_STATUS[reason], msg, traj, tree, stats)


def _trajectory(links: list[Link], t_start: float) -> np.ndarray:
    """The trajectory rows of a plan, array (n, 15), its clock starting at 0.

    Segment rows hold the state at the start of each tick and the torques applied during it
    (the physics rollout log convention); the final state closes with zeros.

    :param links: the plan, link 0 the start
    :param t_start: time of the start state [s]
    """
    rows = [link.result.segment for link in links[1:]]
    rows.append(state_row(links[-1].result.state.rover)[None, :])
    traj = np.concatenate(rows, axis=0)
    traj[:, 0] -= t_start
    return traj


def _result(t0: float, goal: Pose2D, status: PlannerStatus, message: str = '',
            traj: np.ndarray | None = None, tree: dict | None = None,
            stats: PlanStats | None = None) -> PlanResult:
    """A result whose planning time runs from ``t0`` to now.

    :param t0: clock reading (``time.perf_counter``) when the plan started [s]
    :param goal: the goal pose
    :param status: the outcome
    :param message: one line saying why (empty on success)
    :param traj: trajectory rows, array (n, 15) (default: none)
    :param tree: search-tree snapshot (default: empty)
    :param stats: search statistics (default: all zero)
    """
    stats = PlanStats() if stats is None else stats
    stats.planning_time_s = time.perf_counter() - t0
    return PlanResult(status, message, traj if traj is not None else np.zeros((0, 15)), stats,
                      goal, tree or {})


def _search_model(config: KinoplanConfig):
    """The model the search simulates with: the same dynamics, tightened constraint bounds.

    Slip (tick mean, checked in :mod:`.motion` with the margin) and attitude bounds are
    scaled by ``planner.constraint_margin``, and the body must keep ``planner.clearance_margin``
    from terrain and obstacles (a node that ends grazing a wall leaves no motion out of it) (speed and yaw rate keep theirs: the reference
    profile already stays below them)
    (the bounds only enter the constraint checks, never the dynamics, so a planned
    trajectory is reproduced exactly by the true model).  Why: an open-loop replay with
    another physics step drifts slowly away from the plan; a trajectory planned right at a
    slip bound turns that drift into a violation (stick/slide switching), one planned with
    margin stays feasible.
    """
    k = config.planner.constraint_margin
    rv = config.rover
    rover = dataclasses.replace(rv, roll_max=rv.roll_max * k, pitch_max=rv.pitch_max * k)
    model = physics.build_model(rover, config.physics)
    P = model.P.copy()
    P[P_CLEAR_MIN] = config.planner.clearance_margin
    return dataclasses.replace(model, P=P)


def _tree(out) -> dict:
    """Search-tree snapshot: processed sub-goals, reached and unreached configurations."""
    def arr(rows):
        return np.array(rows, dtype=float).reshape(-1, 3)
    return {'subgoals': arr([n.subgoal.q for n in out.processed]),
            'reached': arr([n.result.pose for n in out.processed if n.result is not None]),
            'unreached': arr([n.subgoal.q for n in out.processed if n.result is None])}
