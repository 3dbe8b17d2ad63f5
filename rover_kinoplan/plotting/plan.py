"""``plan.png``: the planned trajectory and the search, in the layout of the paper's figures.

Top: the terrain (slippery regions dark, obstacles with their disc covers) with the wheel
traces of the final trajectory.  Bottom left: the sub-goals processed by the local planner
(reached ones and the ones not reached); bottom right: the configurations reached.  Last
row: v, ω and the six wheel torques over time.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from rover_kinoplan.plotting.terrain import draw_pose, draw_terrain
from rover_kinoplan.types import WHEEL_NAMES, Pose2D


def wheel_traces(traj: np.ndarray, axle_x, half_track: float) -> np.ndarray:
    """Planar wheel-centre traces of a trajectory.

    :param traj: trajectory rows (n, 15) (``TRAJECTORY_COLUMNS``)
    :param axle_x: body-frame x of each axle [m], front first (n_a,)
    :param half_track: half the track d/2 [m]
    :return: array (2·n_a, n, 2) of wheel (x, y) in wheel order FL, FR, ML, MR, ...
    """
    x, y, yaw = traj[:, 1], traj[:, 2], traj[:, 4]
    c, s = np.cos(yaw), np.sin(yaw)
    out = []
    for ax_x in axle_x:
        for side in (1.0, -1.0):      # left (+y body) first
            out.append(np.stack([x + ax_x * c - side * half_track * s,
                                 y + ax_x * s + side * half_track * c], axis=1))
    return np.array(out)


def _arrows(ax, q: np.ndarray, color: str, label: str, size: float = 0.5) -> None:
    if len(q) == 0:
        return
    ax.quiver(q[:, 0], q[:, 1], np.cos(q[:, 2]), np.sin(q[:, 2]), color=color, angles='xy',
              scale_units='xy', scale=1.0 / size, width=0.004, zorder=6, label=label)


def plan_figure(scenario, result, *, axle_x=None, half_track: float | None = None,
                title: str | None = None) -> Figure:
    """Make the plan picture.

    :param scenario: the :class:`~rover_kinoplan.scenario.Scenario` planned in
    :param result: the :class:`~rover_kinoplan.types.PlanResult`
    :param axle_x: body-frame x of the axles [m] (default from the scenario's rover)
    :param half_track: d/2 [m] (default from the scenario's rover)
    :param title: figure title (default: name, status, Table 1 numbers)
    :return: the matplotlib Figure
    """
    rv = scenario.config.rover
    if axle_x is None:
        axle_x = [((rv.n_axles - 1) / 2.0 - a) * rv.axle_spacing for a in range(rv.n_axles)]
    if half_track is None:
        half_track = 0.5 * rv.track
    traj = result.trajectory
    tree = result.tree or {}
    fig = Figure(figsize=(12.0, 13.0), dpi=90)
    gs = fig.add_gridspec(3, 2, height_ratios=[2.2, 1.4, 1.0])
    top = fig.add_subplot(gs[0, :])
    draw_terrain(top, scenario.terrain)
    if len(traj) > 1:
        for k, tr in enumerate(wheel_traces(traj, axle_x, half_track)):
            top.plot(tr[:, 0], tr[:, 1], color='tab:red' if k % 2 else 'tab:orange',
                     linewidth=0.8, zorder=5)
        step = max(1, len(traj) // 12)
        for r in traj[::step]:
            draw_pose(top, Pose2D(r[1], r[2], r[4]), color='cyan', arrow=0.0, zorder=5)
    draw_pose(top, scenario.start, color='white', label='start')
    draw_pose(top, scenario.goal, color='yellow', label='goal')
    st = result.stats
    if title is None:
        title = (f'{scenario.name}: {result.status.value} — sub-goals processed '
                 f'{st.subgoals_processed}, on path {st.subgoals_on_path}, not reached '
                 f'{st.subgoals_not_reached}, {st.planning_time_s:.1f} s; '
                 f't_f = {result.duration_s:.1f} s, {result.path_length_m:.1f} m')
    top.set_title(title, fontsize=10)
    left = fig.add_subplot(gs[1, 0])
    draw_terrain(left, scenario.terrain, legend=False, contours=None)
    sub = tree.get('subgoals', np.zeros((0, 3)))
    unr = tree.get('unreached', np.zeros((0, 3)))
    _arrows(left, np.asarray(sub), 'cyan', 'processed sub-goals')
    _arrows(left, np.asarray(unr), 'red', 'not reached')
    left.set_title('sub-goals processed by the local planner', fontsize=9)
    left.legend(loc='upper right', fontsize=7)
    right = fig.add_subplot(gs[1, 1])
    draw_terrain(right, scenario.terrain, legend=False, contours=None)
    _arrows(right, np.asarray(tree.get('reached', np.zeros((0, 3)))), 'lime',
            'reached configurations')
    right.set_title('configurations reached', fontsize=9)
    right.legend(loc='upper right', fontsize=7)
    bottom = fig.add_subplot(gs[2, :])
    if len(traj):
        t = traj[:, 0]
        bottom.plot(t, traj[:, 7], color='k', label='v [m/s]')
        bottom.plot(t, traj[:, 8], color='tab:blue', label='ω [rad/s]')
        twin = bottom.twinx()
        for k, name in enumerate(WHEEL_NAMES[:traj.shape[1] - 9]):
            twin.plot(t, traj[:, 9 + k], linewidth=0.6, label=f'u_{name}')
        twin.set_ylabel('wheel torque [N·m]')
        twin.legend(loc='upper right', fontsize=7, ncol=6)
        bottom.legend(loc='upper left', fontsize=7)
    bottom.set_xlabel('t [s]')
    bottom.set_ylabel('v, ω')
    bottom.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def save_plan_png(path, scenario, result, **kw) -> None:
    """Render :func:`plan_figure` to a PNG file."""
    fig = plan_figure(scenario, result, **kw)
    fig.savefig(path)


def baseline_figure(scenario, baseline: dict, planned=None) -> Figure:
    """Kinematic baseline vs planned trajectory on the terrain.

    :param scenario: the scenario
    :param baseline: the dict of :func:`rover_kinoplan.replay.baseline.drive_baseline`
    :param planned: planned trajectory rows (n, 15), or None
    :return: the Figure
    """
    fig = Figure(figsize=(8.0, 8.0), dpi=90)
    ax = fig.add_subplot(1, 1, 1)
    draw_terrain(ax, scenario.terrain)
    p = baseline['path']
    ax.plot(p[:, 0], p[:, 1], '--', color='white', linewidth=1.2, label='Reeds–Shepp route')
    log = baseline['log']
    if len(log):
        ax.plot(log[:, 1], log[:, 2], color='magenta', linewidth=1.6,
                label='baseline driven (physics)')
    for v in baseline['violations']:
        if len(log):
            k = min(len(log) - 1, int(np.searchsorted(log[:, 0], v['t'])))
            ax.plot(log[k, 1], log[k, 2], 'x', color='red', markersize=9)
            ax.annotate(v['name'], (log[k, 1], log[k, 2]), xytext=(4, 4),
                        textcoords='offset points', color='red', fontsize=8)
    if planned is not None and len(planned):
        ax.plot(planned[:, 1], planned[:, 2], color='cyan', linewidth=1.6,
                label='planned (kinodynamic)')
    draw_pose(ax, scenario.start, color='white', label='start')
    draw_pose(ax, scenario.goal, color='yellow', label='goal')
    names = ', '.join(sorted({v['name'] for v in baseline['violations']})) or 'none'
    ax.set_title(f'{scenario.name}: kinematic baseline — goal reached '
                 f'{baseline["goal_reached"]}, violations: {names}', fontsize=9)
    ax.legend(loc='lower right', fontsize=7)
    fig.tight_layout()
    return fig
