"""The ``rover_kinoplan`` node: wiring between ROS interfaces and the planner facade.

Callback groups (all on one MultiThreadedExecutor):

- ``~/get_plan`` — reentrant group: one request plans (holding the planning lock), any
  concurrent one is answered BUSY (252) at once instead of waiting in the queue;
- ``~/cancel`` — its own group, so it runs while a plan blocks its thread;
- ``~/execute`` and the joint_states subscription — a trajectory group: ``~/execute``
  publishes the last plan's wheel trajectory (stamped now) at any time, even during a plan;
- ``~/terrain`` / ``~/traversability`` — a map group: maps are decoded and the terrain model
  built there, then swapped in by reference (a running plan keeps its snapshot);
- timers (``~/progress``, ``/diagnostics``) — their own group.

Readiness: with ``node.precompile`` the planner kernels are compiled (or loaded from the numba
cache) in a background thread while the executor already spins, ``/diagnostics`` says
``compiling kernels`` (WARN), and ``~/get_plan`` is advertised only once they are ready, so a
client's ``wait_for_service`` returns when a request can be served.  Without it the service is
advertised at once and the first request compiles them before its planning clock starts.

Every callback is guarded: an exception never escapes into the executor.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import os
import signal
import threading
import time
import traceback

import rclpy
import rclpy.logging
from diagnostic_msgs.msg import KeyValue
from nav_msgs.msg import Path
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from rover_kinoplan.config import KinoplanConfig
from rover_kinoplan.config.tracking import tracking_law
from rover_kinoplan.errors import ErrorCode, KinoplanError
from rover_kinoplan.planning.budget import Budget, planner_key
from rover_kinoplan.planning.warmup import warm_up
from rover_kinoplan.planning.wheel_motion import wheel_motion
from rover_kinoplan.results import plan_margins
from rover_kinoplan.ros import conversions as cv
from rover_kinoplan.ros import interfaces, params
from rover_kinoplan.ros.answers import AnswerRepeater
from rover_kinoplan.ros.requests import parse_request, stamp_text
from rover_kinoplan.ros.terrain_source import TerrainSource
from rover_kinoplan.types import PlannerStatus

NODE_NAME = 'rover_kinoplan'


def default_planner_factory(terrain, config: KinoplanConfig):
    """The product planner: :class:`rover_kinoplan.planning.Planner`."""
    from rover_kinoplan.planning import Planner
    return Planner(terrain, config)


class PlannerNode(Node):
    """Plans on request; see the module docstring and ``msg_config/interfaces.yaml``.

    :param planner_factory: ``factory(terrain, config) -> planner`` with the facade's
        ``plan(start, goal, budget, *, cancel, progress, goal_tolerance_xy)`` (the node
        passes ``budget`` by keyword); default :func:`default_planner_factory`
    :param kwargs: passed to :class:`rclpy.node.Node` (``context``, ``cli_args``,
        ``parameter_overrides``, ...)
    :raises ConfigError: on a bad parameter value (the message names the parameter)
    """

    def __init__(self, *, planner_factory=None, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        try:
            self._config = params.declare(self)
            self._ifaces = interfaces.load(self._config)
        except BaseException:
            self.destroy_node()       # no half-made node left with a rosout publisher
            raise
        self._factory = planner_factory or default_planner_factory
        # kernels: 'compiling' (precompile thread running), 'ready', 'on first request'
        # (node.precompile false), 'not used' (a test double planner)
        self._ready_lock = threading.Lock()
        self._srv_plan = None
        self._answers = None            # AnswerRepeater of ~/get_plan (rover_kinoplan.ros.answers)
        self._compile_s = 0.0                     # last kernel compile / load time [s]
        self._request_compile: dict = {}          # request id -> compile time it waited [s]
        if planner_factory is not None:
            self._kernels = 'not used'
        elif self._config.node.precompile:
            self._kernels = 'compiling'
        else:
            self._kernels = 'on first request'
        self._ids = itertools.count(1)
        self._plan_lock = threading.Lock()
        self._stats_lock = threading.Lock()
        self._cancel = threading.Event()
        self._closing = False
        self._running = None            # (request_id, t0 monotonic) of the plan in progress
        self._progress_info: dict | None = None   # None: no planner running
        self._planner_cache = (None, None, None)
        self._stats = {'busy_count': 0, 'plans_served': 0, 'last_error_code': -1,
                       'last_message': 'no request yet', 'requests': 0}
        self.terrain = TerrainSource(lambda: self._config, self._log)
        self._create_interfaces()
        params.install_callbacks(self, lambda: self._config, self._set_config,
                                 snapshot=self.terrain.peek)
        self.terrain.start_default()
        if self._kernels == 'compiling':
            threading.Thread(target=self._precompile, daemon=True,
                             name='precompile').start()
        else:
            self._advertise_get_plan()

    # -- set-up -------------------------------------------------------------------------------
    def _create_interfaces(self) -> None:
        srv, pub, sub = (self._ifaces.services, self._ifaces.publishers,
                         self._ifaces.subscriptions)
        self._plan_group = ReentrantCallbackGroup()
        self._cancel_group = MutuallyExclusiveCallbackGroup()
        self._map_group = MutuallyExclusiveCallbackGroup()
        self._timer_group = MutuallyExclusiveCallbackGroup()
        self._pubs = {k: self.create_publisher(e.msg_type, e.name, e.qos) for k, e in pub.items()}
        # ~/get_plan: created by _advertise_get_plan once the kernels are ready; from the
        # precompile thread through this guard condition, so it is made on the executor
        self._ready_gc = self.create_guard_condition(self._guard(self._advertise_get_plan),
                                                     callback_group=self._timer_group)
        self._create_trajectory_interfaces()
        e = sub['terrain']
        self._sub_terrain = self.create_subscription(
            e.msg_type, e.name, self._guard(self.terrain.on_cloud), e.qos,
            callback_group=self._map_group)
        e = sub['traversability']
        self._sub_trav = self.create_subscription(
            e.msg_type, e.name, self._guard(self.terrain.on_traversability), e.qos,
            callback_group=self._map_group)
        self._kp_timers = {}
        self._make_timers()

    def _create_trajectory_interfaces(self) -> None:
        """``~/execute`` and the joint_states subscription (the wheel trajectory's inputs)."""
        self._traj_lock = threading.Lock()
        self._last_plan = None          # what ~/execute publishes (see _store_plan)
        self._no_plan_reason = 'no plan yet'
        self._joint_angles: dict[str, float] = {}     # latest joint_states positions [rad]
        self._traj_group = MutuallyExclusiveCallbackGroup()
        self._joint_group = MutuallyExclusiveCallbackGroup()
        e = self._ifaces.services['execute']
        self._srv_execute = self.create_service(e.msg_type, e.name, self._on_execute,
                                                qos_profile=e.qos,
                                                callback_group=self._traj_group)
        e = self._ifaces.subscriptions['joint_states']
        self._sub_joints = self.create_subscription(
            e.msg_type, e.name, self._guard(self._on_joint_states), e.qos,
            callback_group=self._joint_group)

    # -- readiness ----------------------------------------------------------------------------
    def _precompile(self) -> None:
        """Background thread: compile or load the planner kernels, then advertise get_plan."""
        try:
            self._log('info', 'compiling planner kernels (slow only on the first start after '
                              'an install; ~/get_plan is advertised when they are ready; '
                              'node.precompile:=false skips this)')
            t0 = time.perf_counter()
            warm_up(self._config)
            self._compile_s = time.perf_counter() - t0
            with self._ready_lock:
                if self._closing:
                    return
                self._kernels = 'ready'
                self._log('info', f'planner kernels ready in {self._compile_s:.1f} s')
        except Exception as exc:     # serve anyway: the first request compiles (or fails)
            with self._ready_lock:
                if self._closing:
                    return
                self._kernels = 'on first request'
                self._log('error', f'kernel warm-up failed ({type(exc).__name__}: {exc}); the '
                                   'first request compiles them')
        try:
            self._ready_gc.trigger()
        except Exception:            # node destroyed meanwhile
            pass

    def _advertise_get_plan(self) -> None:
        """Create ``~/get_plan`` and ``~/cancel`` (once); the node is ready from then on."""
        with self._ready_lock:
            if self._srv_plan is not None or self._closing:
                return
            e = self._ifaces.services['get_plan']
            self._srv_plan = self.create_service(e.msg_type, e.name, self._on_get_plan,
                                                 qos_profile=e.qos,
                                                 callback_group=self._plan_group)
            # answers to clients that appeared just now are sent again: Fast DDS may drop
            # the first ones silently (issue 15 item 11, rover_kinoplan/ros/answers.py)
            self._answers = AnswerRepeater(self._srv_plan, self._get_plan_clients,
                                           lambda text: self._log('warn', f'~/get_plan: {text}'))
            # ~/cancel after ~/get_plan, on purpose: the executor takes ready services in the
            # order they were created, so a request and a cancel that arrive together are
            # handled request first and the cancel finds it running (issue 15 item 12)
            c = self._ifaces.services['cancel']
            self._srv_cancel = self.create_service(c.msg_type, c.name, self._on_cancel,
                                                   qos_profile=c.qos,
                                                   callback_group=self._cancel_group)
            n = self._config.node
            self._log('info', f'ready: {e.name} (frame {n.global_frame!r}, default scenario '
                              f'{n.default_scenario!r})')

    def _get_plan_clients(self) -> tuple[list, list]:
        """GIDs of the ~/get_plan clients' (response readers, request writers) in the graph.

        The DDS topics of a service are ``rr<name>Reply`` and ``rq<name>Request``
        (rmw_fastrtps' and rmw_cyclonedds' mangling), hence ``no_mangle``.
        """
        name = self._srv_plan.service_name
        readers = self.get_subscriptions_info_by_topic(f'rr{name}Reply', no_mangle=True)
        writers = self.get_publishers_info_by_topic(f'rq{name}Request', no_mangle=True)
        return ([bytes(i.endpoint_gid) for i in readers],
                [bytes(i.endpoint_gid) for i in writers])

    @property
    def ready(self) -> bool:
        """Whether ``~/get_plan`` is advertised (kernels compiled, unless on first request)."""
        return self._srv_plan is not None

    def _ensure_kernels(self, rid: int) -> None:
        """With ``node.precompile`` false: compile the kernels before the first request's
        planning clock starts (its ``compile_time_s`` says how long); later a no-op."""
        if self._kernels != 'on first request':
            return
        self._log('info', f'request {rid}: compiling planner kernels before planning '
                          '(node.precompile is false)')
        t0 = time.perf_counter()
        warm_up(self._config)
        self._compile_s = time.perf_counter() - t0
        self._request_compile[rid] = self._compile_s
        self._kernels = 'ready'
        self._log('info', f'planner kernels ready in {self._compile_s:.1f} s')

    def _make_timers(self) -> None:
        for t in self._kp_timers.values():
            self.destroy_timer(t)
        n = self._config.node
        self._kp_timers = {
            'progress': self.create_timer(1.0 / n.progress_rate,
                                          self._guard(self._on_progress_tick),
                                          callback_group=self._timer_group),
            'diagnostics': self.create_timer(n.diagnostics_period,
                                             self._guard(self._on_diagnostics_tick),
                                             callback_group=self._timer_group)}

    def _set_config(self, new: KinoplanConfig) -> None:
        old, self._config = self._config, new
        if (old.node.progress_rate, old.node.diagnostics_period) != \
                (new.node.progress_rate, new.node.diagnostics_period):
            self._make_timers()
        if old.node.default_scenario != new.node.default_scenario:
            self.terrain.start_default()

    @property
    def config(self) -> KinoplanConfig:
        """The current (validated) configuration."""
        return self._config

    @property
    def interfaces(self) -> interfaces.Interfaces:
        """The loaded interface contract."""
        return self._ifaces

    def _log(self, level: str, text: str) -> None:
        # one call site per severity: rclpy refuses a call site whose severity changes
        try:
            if level == 'error':
                self.get_logger().error(text)
            elif level == 'warn':
                self.get_logger().warning(text)
            else:
                self.get_logger().info(text)
        except Exception:     # logging after shutdown must not raise into a callback
            pass

    def _guard(self, fn):
        """Wrap a subscription/timer callback so nothing escapes into the executor."""
        def run(*args):
            try:
                fn(*args)
            except Exception as exc:
                if not self._closing:
                    self._log('error', f'{fn.__name__}: {type(exc).__name__}: {exc}\n'
                                       f'{traceback.format_exc()}')
        run.__name__ = fn.__name__
        return run

    def _publish(self, key: str, msg) -> None:
        try:
            self._pubs[key].publish(msg)
        except Exception as exc:      # e.g. context shut down by SIGINT during a plan
            if not self._closing:
                self._log('error', f'publishing {key} failed: {exc}')

    # -- planning -----------------------------------------------------------------------------
    def _on_get_plan(self, request, response):
        rid = next(self._ids)
        t0 = time.monotonic()
        frame = self._config.node.global_frame
        response.plan = Path()
        response.plan.header.frame_id = frame
        goal_stamp = ''
        try:
            goal_stamp = stamp_text(request.goal.header.stamp)
            response.plan.header.stamp = self.get_clock().now().to_msg()
            # everything that needs no terrain is checked here, before any lock: a bad request
            # is answered at once whatever the node is doing
            req = parse_request(request, frame, self._config.node.quaternion_tolerance)
            if self._closing:
                raise KinoplanError('node is shutting down', ErrorCode.CANCELED)
            if not self._plan_lock.acquire(blocking=False):
                with self._stats_lock:
                    self._stats['busy_count'] += 1
                running = self._running[0] if self._running else '?'
                raise KinoplanError(f'busy: request {running} is being planned; one plan at a '
                                    'time, try again later', ErrorCode.BUSY)
            try:
                # running from here on, before the terrain snapshot and the planner set-up:
                # a ~/cancel that arrives now applies to this request
                self._cancel.clear()
                self._progress_info = None       # no ~/progress until the planner runs
                self._running = (rid, t0)
                self._plan(rid, t0, req, response)
            finally:
                self._running = None
                self._plan_lock.release()
        except KinoplanError as exc:
            self._report(rid, t0, int(exc.code), exc.message, goal_stamp=goal_stamp)
        except Exception as exc:      # internal error: answer 200 and keep serving
            self._log('error', f'get_plan request {rid}: {traceback.format_exc()}')
            self._report(rid, t0, int(ErrorCode.UNKNOWN),
                         f'internal error: {type(exc).__name__}: {exc}', goal_stamp=goal_stamp)
        return response

    def _planner(self, snap, config):
        """Reuse the planner while the terrain and what the planner depends on are unchanged
        (saves set-up); a new time limit or iteration bound alone keeps it, since budgets
        come with each ``plan`` call (:func:`~rover_kinoplan.planning.budget.planner_key`)."""
        terrain, key, planner = self._planner_cache
        new_key = planner_key(config)
        if terrain is not snap.terrain or key != new_key:
            planner = self._factory(snap.terrain, config)
            self._planner_cache = (snap.terrain, new_key, planner)
        return planner

    @staticmethod
    def _relaxed_goal(planner, req):
        """nav_msgs/GetPlan's ``tolerance``: how far [m] an obstructed goal may move in x and y.

        When the goal's footprint is occupied and ``tolerance`` > 0, the goal becomes the
        nearest free pose within the tolerance (same heading, :meth:`Planner.relax_goal`);
        otherwise it stays (and an obstructed goal is answered 206 by the planner).  The goal
        radius the plan must reach is always ``planner.goal_tolerance_xy``.

        :return: (goal to plan to, distance it moved [m], 0 when unchanged)
        """
        relax = getattr(planner, 'relax_goal', None)
        if req.tolerance <= 0.0 or relax is None:
            return req.goal, 0.0
        check = planner.validate(req.start, req.goal)
        if check is None or check[0] is not PlannerStatus.INVALID_GOAL:
            return req.goal, 0.0
        q = relax(req.goal, req.tolerance)
        if q is None:
            return req.goal, 0.0
        return q, math.hypot(q.x - req.goal.x, q.y - req.goal.y)

    def _plan(self, rid: int, t0: float, req, response) -> None:
        # a new plan supersedes the last one: ~/execute never sends a trajectory for an
        # earlier goal once another has been asked for
        self._store_plan(None, f'request {rid} replaced the last plan and has none (still '
                               'planning, or it failed: see ~/plan_result)')
        snap = self.terrain.current(cancel=self._cancel.is_set)
        config = snap.planning_config(self._config, params.explicit(self))
        planner = self._planner(snap, config)
        self._ensure_kernels(rid)    # compiling is not planning: before the budget's clock
        if self._cancel.is_set():    # cancelled during the snapshot or the set-up
            self._report(rid, t0, int(ErrorCode.CANCELED),
                         'cancelled on request (before planning started)',
                         goal_stamp=req.goal_stamp, snap=snap)
            return
        self._progress_info = {}
        goal, moved = self._relaxed_goal(planner, req)
        result = planner.plan(req.start, goal, budget=Budget.from_config(config.planner),
                              cancel=self._cancel.is_set, progress=self._on_progress)
        if moved and result.success:
            result = dataclasses.replace(result, message=(
                f'goal obstructed: planned to ({goal.x:.3f}, {goal.y:.3f}), {moved:.3f} m '
                f'away, within the request tolerance {req.tolerance:g} m'))
        # the planner's own clock; node_time_s (in plan_result) adds set-up and messaging
        planning_time = result.stats.planning_time_s or (time.monotonic() - t0)
        code, message = int(result.error_code), result.message
        if result.success and not len(result.trajectory):
            code, message = int(ErrorCode.UNKNOWN), 'planner returned an empty trajectory'
        if code == 0:
            frame = config.node.global_frame
            start = self.get_clock().now().to_msg()
            path = cv.trajectory_to_path(result.trajectory, frame=frame, start=start,
                                         height=snap.terrain.grid.height)
            response.plan = path
            self._publish('plan', path)
            # model, terrain and start: ~/execute re-runs the plan for the simulated wheel spin
            self._store_plan({'rid': rid, 'trajectory': result.trajectory,
                              'rover': config.rover, 'snap': snap,
                              'model': getattr(planner, 'model', None),
                              'packed': getattr(planner, 'packed', None),
                              'start': req.start}, '')
            if self._config.node.execute_on_plan:
                self._execute()
        else:
            self._store_plan(None, f'the last request ({rid}) failed with error_code {code}')
        if result.tree:
            self._publish('search_tree', self._markers(result, snap, config))
        self._report(rid, t0, code, message or result.message, goal_stamp=req.goal_stamp,
                     result=result, planning_time=planning_time, snap=snap,
                     extra=self._execution_values(config, result) if code == 0 else None)

    @staticmethod
    def _execution_values(config, result) -> dict:
        """What mission software needs to decide whether to execute a plan (issue 13 item 5).

        ``margin_roll`` … ``margin_torque``: the plan's own peak / bound
        (:func:`~rover_kinoplan.results.plan_margins`); ``clearance_margin_m``: the
        clearance the search model added to every obstacle; ``tracking_law``: the feedback
        law the torques were planned with, as the JSON object of ``result.json``.  With
        ``planner.robust_trials`` > 0 the planner's own perturbed-world check ran
        (:func:`rover_kinoplan.planning.robustness.check`): ``robust_trials``,
        ``robust_trials_run``, ``robust_success_rate``, ``robust_hard_violation_rate``,
        ``robust_slip_peak_ratio_max``, ``robust_cross_track_max_m``, ``robust_seed`` (a
        value that does not exist is the empty string).
        """
        values = {f'margin_{k}': round(v, 6)
                  for k, v in plan_margins(config, result.trajectory).items()}
        values['clearance_margin_m'] = float(config.planner.clearance_margin)
        values['tracking_law'] = json.dumps(tracking_law(config), sort_keys=True)
        rob = result.robustness
        if rob is not None:
            for key in ('trials', 'trials_run', 'success_rate', 'hard_violation_rate',
                        'slip_peak_ratio_max', 'cross_track_max_m', 'seed'):
                v = rob.get(key)
                values[f'robust_{key}'] = '' if v is None else v
        return values

    def _markers(self, result, snap, config):
        g = snap.terrain.grid
        return cv.tree_to_markers(result.tree, frame=config.node.global_frame,
                                  stamp=self.get_clock().now().to_msg(), height=g.height,
                                  regions=snap.terrain.regions, resolution=g.resolution,
                                  origin=g.origin,
                                  region_limit=self._config.node.tree_marker_limit)

    def _report(self, rid, t0, code, message, *, goal_stamp='', result=None,
                planning_time=None, snap=None, extra=None) -> None:
        """Publish ~/plan_result for one request and update the counters.

        :param extra: further ``{key: value}`` pairs for the plan_result (successes only)
        """
        with self._stats_lock:
            self._stats['requests'] += 1
            if code != int(ErrorCode.BUSY):
                self._stats['last_error_code'] = code
                self._stats['last_message'] = message or 'success'
            if code == 0:
                self._stats['plans_served'] += 1
        fin = result.final_pose if result is not None else None
        goal = result.goal if result is not None else None
        reached = code == 0 and fin is not None and goal is not None
        ptime = planning_time if planning_time is not None else time.monotonic() - t0
        duration = result.duration_s if result is not None else 0.0
        length = result.path_length_m if result is not None else 0.0
        status = cv.plan_result_status(
            code, message, planning_time_s=ptime,
            stats=result.stats if result is not None else None,
            terrain_stamp=snap.stamp if snap else '', terrain_source=snap.source if snap else '',
            request_id=rid, goal_stamp=goal_stamp,
            status=result.status.value if result is not None else '',
            trajectory_duration_s=duration, path_length_m=length,
            goal_reached=reached, node_time_s=time.monotonic() - t0)
        status.values.append(KeyValue(key='compile_time_s',
                                      value=repr(float(self._request_compile.pop(rid, 0.0)))))
        for key, value in (extra or {}).items():
            status.values.append(KeyValue(key=key, value=value if isinstance(value, str)
                                          else repr(value)))
        self._publish('plan_result', status)
        # every result, failures included, at INFO (the answer itself carries no reason)
        self._log('info', f'request {rid} (goal stamp {goal_stamp or "?"}): error_code {code}, '
                          f'planning time {ptime:.3f} s, trajectory {duration:.2f} s, '
                          f'{length:.2f} m: {message or "success"}')

    # -- trajectory -----------------------------------------------------------------------------
    def _store_plan(self, plan: dict | None, reason: str) -> None:
        with self._traj_lock:
            self._last_plan, self._no_plan_reason = plan, reason

    def _on_joint_states(self, msg) -> None:
        """Keep the latest position of every named joint (joint_states may hold any joints)."""
        pos = list(msg.position)
        update = {n: float(p) for n, p in zip(msg.name, pos) if math.isfinite(p)}
        if update:
            with self._traj_lock:
                self._joint_angles.update(update)

    def _execute(self) -> tuple[bool, str]:
        """Publish the last plan's wheel trajectory stamped now.

        :return: (published, message)
        """
        with self._traj_lock:
            plan, reason = self._last_plan, self._no_plan_reason
            angles = dict(self._joint_angles)
        if plan is None:
            return False, f'no plan to execute: {reason}'
        current = self.terrain.peek()
        if current is not plan['snap']:
            return False, (f'the plan of request {plan["rid"]} was made on terrain '
                           f'{plan["snap"].source} {plan["snap"].stamp}; the terrain changed '
                           'since: plan again')
        n = self._config.node
        names = n.joint_names(self._config.rover.n_axles)
        q0, missing = cv.start_angles(names, angles)
        simulated = self._simulated_wheels(plan)
        stamp = self.get_clock().now().to_msg()
        self._publish('wheel_trajectory', cv.trajectory_to_joint_trajectory(
            plan['trajectory'], plan['rover'], joint_names=names, start_positions=q0,
            stamp=stamp, simulated=simulated))
        note = ''
        if n.trajectory_effort:
            try:
                self._publish('wheel_effort_trajectory', cv.trajectory_to_effort_trajectory(
                    plan['trajectory'], joint_names=names, stamp=stamp))
            except ValueError as exc:
                note = f'; no ~/wheel_effort_trajectory: {exc}'
                self._log('warn', f'request {plan["rid"]}: {note[2:]}')
        if missing:
            note += (f'; positions start at 0 for {", ".join(missing)} (never seen on '
                     f'{n.joint_states_topic})')
        msg = (f'published the trajectory of request {plan["rid"]} '
               f'({float(plan["trajectory"][-1, 0]):.2f} s) stamped '
               f'{stamp.sec}.{stamp.nanosec:09d}{note}')
        self._log('info', msg)
        return True, msg

    @staticmethod
    def _simulated_wheels(plan: dict):
        """The plan's simulated wheel angles and spin rates, computed once per plan.

        The plan is re-run in the planner's own model from its start (deterministic: the
        same run); about 2 µs per physics step, so well under a second for a 3-minute plan.

        :return: (angles (n, 6), rates (n, 6)), or None when the plan has no wheel model
        """
        if 'wheels' not in plan:
            if plan.get('model') is None:
                plan['wheels'] = None
            else:
                angles, rates, _ = wheel_motion(plan['model'], plan['packed'], plan['start'],
                                                plan['trajectory'])
                plan['wheels'] = (angles, rates)
        return plan['wheels']

    def _on_execute(self, request, response):
        try:
            response.success, response.message = self._execute()
        except Exception as exc:
            self._log('error', f'execute: {traceback.format_exc()}')
            response.success, response.message = False, f'internal error: {exc}'
        return response

    def _on_progress(self, info: dict) -> None:
        """Planner progress callback (planning thread): keep the latest numbers."""
        self._progress_info = dict(info)

    def _on_progress_tick(self) -> None:
        running, info = self._running, self._progress_info
        if running is None or info is None:
            return
        info = dict(info)
        info['elapsed_s'] = time.monotonic() - running[1]
        self._publish('progress', cv.progress_status(info, running[0]))

    def _on_cancel(self, request, response):
        try:
            running = self._running
            if running is None:
                response.success, response.message = False, 'no plan is running'
            else:
                # a request counts as running from the moment it holds the planning lock
                # (before its terrain snapshot and planner set-up), so a cancel sent right
                # after the request reaches it; it then ends with 253
                self._cancel.set()
                response.success = True
                response.message = f'cancelling request {running[0]}'
        except Exception as exc:
            response.success, response.message = False, f'internal error: {exc}'
        return response

    # -- diagnostics --------------------------------------------------------------------------
    def diagnostics_values(self) -> dict:
        """Numbers published on /diagnostics (terrain age, last result, busy, rejections)."""
        snap = self.terrain.peek()
        c = self.terrain.counters
        with self._stats_lock:
            values = dict(self._stats)
        values.update({
            'terrain_source': snap.source if snap else 'none',
            'terrain_stamp': snap.stamp if snap else '',
            'terrain_age_s': round(time.monotonic() - snap.received, 3) if snap else -1.0,
            'terrain_cells': int(snap.terrain.grid.elevation.size) if snap else 0,
            'busy': self._running is not None, 'maps_accepted': c.accepted,
            'rejected_maps': c.rejected, 'last_rejection': c.last_rejection,
            'last_ingest_s': round(c.last_ingest_s, 4),
            'kernels': self._kernels, 'compile_time_s': round(self._compile_s, 3),
            'answers_repeated': self._answers.repeated if self._answers is not None else 0,
            'get_plan_advertised': self.ready,
            # who is answering: a program that started the node checks it is its own child
            # (make demo), not another node left running on the same domain
            'pid': os.getpid()})
        return values

    def _on_diagnostics_tick(self) -> None:
        values = self.diagnostics_values()
        if not self.ready:
            ok, message = False, 'compiling kernels (~/get_plan is advertised when ready)'
        elif values['terrain_source'] == 'none':
            ok, message = False, 'no terrain yet'
        else:
            ok, message = True, 'ready'
        self._publish('diagnostics', cv.node_diagnostics(
            values, self.get_clock().now().to_msg(), ok=ok, message=message))

    # -- shutdown -----------------------------------------------------------------------------
    def destroy_node(self):
        """Stop the answer repeats (if :meth:`stop_planning` did not), then destroy."""
        answers = getattr(self, '_answers', None)
        if answers is not None:
            answers.close()
        return super().destroy_node()

    def stop_planning(self, timeout: float = 10.0) -> bool:
        """Cancel a running plan and wait for it to return (used on shutdown).

        :param timeout: longest wait [s]
        :return: True when no plan is running any more
        """
        with self._ready_lock:       # no get_plan advertised, nothing logged from now on
            self._closing = True
            answers = self._answers
        self._cancel.set()
        if answers is not None:      # no repeat may run into the destroyed service
            answers.close()
        if self._plan_lock.acquire(timeout=timeout):
            self._plan_lock.release()
            return True
        return False


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt


def main(args=None, *, planner_factory=None) -> int:
    """Entry point of ``planner_node`` (Jazzy idiom: try/spin, except, finally clean up).

    rclpy's own signal handlers are off: they shut the context down on SIGINT at once, so
    everything logged while the node winds down (the cancelled plan's result, ...) failed
    with "Failed to publish log message to rosout: publisher's context is invalid".  Here
    SIGINT (and SIGTERM) raise KeyboardInterrupt in the main thread instead, and the order is
    ours: cancel the plan, stop the executor, destroy the node (its rosout publisher), then
    shut the context down.

    :param args: command-line arguments for rclpy (default ``sys.argv``)
    :param planner_factory: planner factory for :class:`PlannerNode` (default: the real one)
    :return: exit code: 0 after a clean shutdown (SIGINT/SIGTERM at any moment included),
        1 on bad parameters (logged at ERROR)
    """
    node = executor = None
    rc = 0
    log = rclpy.logging.get_logger('planner_node')
    try:
        # SIGINT too, not only SIGTERM: a process started in the background by a shell
        # without job control inherits SIGINT as *ignored*, and Python then installs no
        # handler of its own, so without this line Ctrl-C / `kill -INT` (what launch and
        # tests send) would be silently ignored and the node would run on
        signal.signal(signal.SIGINT, _raise_interrupt)
        signal.signal(signal.SIGTERM, _raise_interrupt)
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
        node = PlannerNode(planner_factory=planner_factory)
        log = node.get_logger()
        executor = MultiThreadedExecutor(num_threads=node.config.node.executor_threads)
        executor.add_node(node)
        # the kernels compile in the node's precompile thread while this spins: /diagnostics
        # says "compiling kernels" and ~/get_plan appears once they are ready
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except KinoplanError as exc:
        log.error(f'error: {exc.message}')
        rc = 1
    finally:
        try:
            if node is not None:
                node.stop_planning()
            if executor is not None:
                executor.shutdown(timeout_sec=5.0)
            if node is not None:
                node.destroy_node()
            rclpy.try_shutdown()
        except KeyboardInterrupt:     # a second Ctrl-C while winding down: just leave
            pass
    return rc
