"""Low planning level (paper §4.2): best-first search over 5D cells (x, y, θ, v, ω).

From the full state reached at the parent, :class:`PhysicsLocalPlanner` searches a regular
grid CL of cells of (x, y, θ, v, ω) restricted to a local domain around the canonical path of
the high level.  The open list is ordered by the length of the shortest CSC path from a cell's
reached sub-state to the sub-goal; every cell is visited once.  Expanding a cell (paper
Fig. 4, :func:`rover_kinoplan.planning.motion.simulate_motion`) evaluates the admissible
accelerations (4)–(8) at its contact state, picks a few nominal accelerations among the
extremes from the CSC type and the lateral slip, and for each simulates the rover with the
physics kernels under inverse-dynamics torques until an end condition holds; a newly reached
cell joins the tree.  The search ends when V(q_i) is reached with the desired velocity or
the cell budget / the cells are exhausted.
"""

from __future__ import annotations

import heapq
import math

import numpy as np

from rover_kinoplan.planning import motion
from rover_kinoplan.planning.high_level import LocalResult, SubGoal

#: nominal (v̇, ω̇) choices as fractions of the admissible extremes: (sign v̇, sign ω̇)
_CHOICES = tuple((a, b) for a in (1, 0, -1) for b in (1, 0, -1))


def state_row(state, t0: float = 0.0) -> np.ndarray:
    """One trajectory row (15,) of a state at rest-free torques: t, pose, v, ω, zero torques.

    :param state: a :class:`~rover_kinoplan.physics.RoverState`
    :param t0: time subtracted from the state's clock [s]
    :return: row in ``TRAJECTORY_COLUMNS`` order
    """
    x, y, z, yaw, roll, pitch = state.pose()
    row = np.zeros(15)
    row[:9] = (state.t - t0, x, y, z, yaw, roll, pitch, state.v, state.omega)
    return row


class BranchState:
    """What the local planner hands up to the high level: the rover state and the state of
    its controller (both continue in the next sub-goal's local search).

    :param rover: the :class:`~rover_kinoplan.physics.RoverState`
    :param controller: the controller state along the branch, array (2 n_w + 2,) in the
        layout of :func:`~rover_kinoplan.planning.motion.initial_filter`: low-passed terrain
        torque T_y per wheel [N·m] (n_w), the integrals of the speed [m] and yaw-rate [rad]
        errors of the PI law (2), the last torque per wheel [N·m] (n_w, for the slew limit)
    """

    __slots__ = ('rover', 'controller')

    def __init__(self, rover, controller):
        self.rover, self.controller = rover, controller


class _Cell:
    """A reached cell of the local tree: its state, the segment that reached it, parent."""

    __slots__ = ('state', 'controller', 'rows', 'parent', 'aligned', 'key')

    def __init__(self, state, controller, rows, parent, aligned, key):
        self.state, self.controller, self.rows, self.parent, self.aligned, self.key = \
            state, controller, rows, parent, aligned, key


class PhysicsLocalPlanner:
    """Local planner driving the physics core (implements ``high_level.LocalPlanner``).

    :param model: rover model (``physics.build_model``)
    :param packed: packed terrain arrays (``physics.pack_terrain``)
    :param config: all parameters
    :param free: the planar free space (for the local-domain test)
    """

    def __init__(self, model, packed, config, free):
        self.model, self.packed, self.config = model, packed, config
        rv, ph, pc = config.rover, config.physics, config.planner
        self.rho = rv.rho_min
        self.cell = np.array([pc.cell_xy, pc.cell_xy, pc.cell_theta, pc.cell_v, pc.cell_omega])
        self.spt = ph.steps_per_tick
        # n_fs = ceil(5 δx / (V_max δt)) physics steps, in whole control ticks
        n_fs = math.ceil(5.0 * pc.cell_xy / (rv.v_max * ph.dt))
        self.max_ticks = max(1, math.ceil(n_fs / self.spt))
        self.budget = pc.cells_per_subgoal
        self.n_acc = pc.n_accelerations
        self.params = motion.motion_params(config)
        self.cells_expanded = 0
        self.sim_steps = 0
        self._rows = np.zeros((self.max_ticks, 15))

    def work(self) -> tuple[int, int]:
        """Running totals (cells expanded, physics steps simulated) of this planner."""
        return self.cells_expanded, self.sim_steps

    def _key(self, s) -> tuple:
        return motion.cell_key(self.params, self.model, s)

    def _priority(self, s, g: np.ndarray) -> float:
        length = motion.closeness_of(self.params, s, g)
        pc = self.config.planner
        # velocity mismatch as a distance: how far the rover drives while correcting it at
        # the nominal acceleration — keeps cells that also match the desired velocity
        v_cost = abs(s.v - g[motion.G_V]) * max(abs(s.v), abs(g[motion.G_V])) / pc.accel_max
        # yaw-rate mismatch the same way: the heading still turned while correcting it at the
        # nominal yaw acceleration, as the arc ρ_min·Δθ — a cell that matches the speed but
        # still turns would otherwise win, and carry its turn into the next sub-goal
        w_cost = self.params[motion.M_RHO] * abs(s.omega - g[motion.G_W]) * \
            max(abs(s.omega), abs(g[motion.G_W])) / pc.yaw_accel_max
        return length + v_cost + w_cost

    def connect(self, state, sg: SubGoal, should_stop,
                budget: int | None = None) -> LocalResult | None:
        """Search a feasible trajectory from ``state`` into V(sg.q) with sg's velocity.

        :param state: :class:`BranchState` (or a bare RoverState) at the parent (not modified)
        :param sg: the sub-goal
        :param should_stop: returns True when the planner must stop (polled per motion)
        :param budget: cell expansions allowed (default ``planner.cells_per_subgoal``; the
            shortcut pass gives a longer path a larger budget)
        :return: the reached result, or None (not reachable / stopped)
        """
        budget = self.budget if budget is None else int(budget)
        if isinstance(state, BranchState):
            state, controller0 = state.rover, state.controller
        else:
            controller0 = motion.initial_filter(self.model, state)
        aligned0 = state.v * sg.direction > self.config.planner.rest_speed
        root = _Cell(state, controller0, None, None, aligned0, self._key(state))
        visited = {root.key}
        counter = 1
        goal = np.array([sg.q[0], sg.q[1], sg.q[2], sg.v, sg.omega, sg.tol_xy, sg.tol_theta,
                         1.0 if sg.is_goal else 0.0, float(sg.direction)])
        canon = np.ascontiguousarray(sg.canonical[:, :2], dtype=np.float64)
        if state.v * sg.direction < -self.config.planner.rest_speed:
            # a backup manoeuvre first brakes: extend the canonical path by the braking
            # distance (with margin) along the current motion so braking stays in the domain
            x, y, _, yaw, _, _ = state.pose()
            brake = 1.5 * state.v ** 2 / (2.0 * self.config.planner.accel_max) + 0.1
            sgn = math.copysign(1.0, state.v)
            ahead = np.array([[x + sgn * brake * math.cos(yaw), y + sgn * brake * math.sin(yaw)]])
            canon = np.ascontiguousarray(np.vstack([ahead, canon]))
        heap = [(self._priority(state, goal), 0, root)]
        expansions = 0
        while heap and expansions < budget:
            _, _, cell = heapq.heappop(heap)
            expansions += 1
            self.cells_expanded += 1
            accs = motion.nominal_accelerations(self.params, self.model, cell.state, goal,
                                                self.n_acc)
            for k in range(accs.shape[0]):
                if should_stop():
                    return None
                s = cell.state.copy()
                ctrl = cell.controller.copy()
                # the 4th value says which end condition stopped a failed motion (WHY_*):
                # nothing here needs it
                code, ticks, aligned, _ = motion.simulate_motion(
                    self.params, self.model, self.packed, s, ctrl, accs[k, 0], accs[k, 1], goal,
                    canon, cell.aligned, self.max_ticks, self._rows)
                self.sim_steps += ticks * self.spt
                if code == motion.END_FAIL or ticks == 0:
                    continue
                rows = self._rows[:ticks].copy()
                if code == motion.END_REACHED:
                    return self._result(_Cell(s, ctrl, rows, cell, aligned, None))
                key = self._key(s)
                if key in visited:
                    continue
                visited.add(key)
                heapq.heappush(heap, (self._priority(s, goal), counter,
                                      _Cell(s, ctrl, rows, cell, aligned, key)))
                counter += 1
        return None

    def _result(self, leaf: _Cell) -> LocalResult:
        parts = []
        c = leaf
        while c.parent is not None:
            parts.append(c.rows)
            c = c.parent
        seg = np.concatenate(parts[::-1], axis=0)
        x, y, _, yaw, _, _ = leaf.state.pose()
        prev = np.array(c.state.pose()[:2])
        pts = np.vstack([prev[None, :], seg[:, 1:3]])
        length = float(np.hypot(*np.diff(pts, axis=0).T).sum())
        return LocalResult(BranchState(leaf.state, leaf.controller), np.array([x, y, yaw]),
                           float(leaf.state.v), float(leaf.state.omega), seg, length)
