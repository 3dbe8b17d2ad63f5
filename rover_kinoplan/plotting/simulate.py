"""Picture of an open-loop simulation (``rover-kinoplan simulate``): ``simulate.png``.

Left: the path of C_A over the terrain (drawn with :mod:`rover_kinoplan.plotting.terrain`),
start and final poses, the place of the first constraint violation.  Right, over time: forward
speed v and yaw rate ω, body roll and pitch with their bounds, the wheel torques.
"""

from __future__ import annotations

import numpy as np

from rover_kinoplan.plotting.terrain import draw_pose, draw_terrain
from rover_kinoplan.types import WHEEL_NAMES, Pose2D


def simulate_figure(terrain, log: np.ndarray, *, rover=None, violation=None,
                    title: str = 'simulate'):
    """Build the figure.

    :param terrain: :class:`~rover_kinoplan.terrain.Terrain`
    :param log: (n, 15) rows in ``TRAJECTORY_COLUMNS`` order
    :param rover: :class:`~rover_kinoplan.config.RoverConfig` for the bounds (optional)
    :param violation: first :class:`~rover_kinoplan.physics.Violation`, or None
    :param title: figure title
    :return: matplotlib Figure
    """
    import matplotlib.pyplot as plt
    fig = plt.figure(figsize=(13, 6.5))
    gs = fig.add_gridspec(3, 2, width_ratios=(1.15, 1.0))
    ax = fig.add_subplot(gs[:, 0])
    draw_terrain(ax, terrain, covers=False)
    t, x, y = log[:, 0], log[:, 1], log[:, 2]
    ax.plot(x, y, color='tab:cyan', lw=1.6, label='path of C_A', zorder=7)
    draw_pose(ax, Pose2D(x[0], y[0], log[0, 4]), color='white', label='start')
    draw_pose(ax, Pose2D(x[-1], y[-1], log[-1, 4]), color='tab:cyan', label='end')
    if violation is not None:
        k = int(np.clip(np.searchsorted(t, violation.t), 0, len(t) - 1))
        ax.plot(x[k], y[k], 'rx', ms=10, mew=2, zorder=9,
                label=f'{violation.name} violated, t={violation.t:.2f} s')
    pad = 2.5
    ax.set_xlim(min(x.min(), x[0]) - pad, max(x.max(), x[0]) + pad)
    ax.set_ylim(min(y.min(), y[0]) - pad, max(y.max(), y[0]) + pad)
    ax.legend(loc='lower left', fontsize=7, framealpha=0.8)
    ax.set_title(title)
    a1 = fig.add_subplot(gs[0, 1])
    a1.plot(t, log[:, 7], label='v [m/s]')
    a1.plot(t, log[:, 8], label='omega [rad/s]')
    if rover is not None:
        a1.axhline(rover.v_max, color='tab:blue', ls=':', lw=0.8)
        a1.axhline(-rover.v_max, color='tab:blue', ls=':', lw=0.8)
    a1.legend(fontsize=7)
    a1.grid(alpha=0.3)
    a2 = fig.add_subplot(gs[1, 1], sharex=a1)
    a2.plot(t, np.degrees(log[:, 5]), label='roll [deg]')
    a2.plot(t, np.degrees(log[:, 6]), label='pitch [deg]')
    if rover is not None:
        for b in (rover.roll_max, -rover.roll_max):
            a2.axhline(np.degrees(b), color='tab:blue', ls=':', lw=0.8)
    a2.legend(fontsize=7)
    a2.grid(alpha=0.3)
    a3 = fig.add_subplot(gs[2, 1], sharex=a1)
    for k in range(log.shape[1] - 9):
        a3.step(t, log[:, 9 + k], where='post', lw=0.9, label=f'u_{WHEEL_NAMES[k]}')
    a3.set_ylabel('torque [N*m]')
    a3.set_xlabel('t [s]')
    a3.legend(fontsize=7, ncol=3)
    a3.grid(alpha=0.3)
    if violation is not None:
        for a in (a1, a2, a3):
            a.axvline(violation.t, color='r', lw=0.8)
    fig.tight_layout()
    return fig


def save_simulate_png(path, terrain, log, **kw) -> None:
    """Render :func:`simulate_figure` to ``path`` (PNG)."""
    import matplotlib.pyplot as plt
    fig = simulate_figure(terrain, log, **kw)
    fig.savefig(path, dpi=100)
    plt.close(fig)
