"""``verify.png``: the Monte-Carlo ensemble of a plan driven closed-loop.

Top: the terrain with the planned path and every trial's driven path, coloured by outcome.
Bottom: the cross-track error against the plan over time: median and 5–95 % band over the
trials, and its worst trial (the axis is scaled to the band).
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from rover_kinoplan.plotting.terrain import draw_pose, draw_terrain

#: colour of each outcome
OUTCOME_COLORS = {'success': '#2ca02c', 'hard_violation': '#d62728',
                  'goal_missed': '#ff7f0e', 'crashed': '#7f7f7f'}


def verify_figure(scenario, traj: np.ndarray, report: dict, traces: list) -> Figure:
    """The figure of one ``verify`` run (``report``: verify.json; ``traces``: per trial
    ``{'t', 'x', 'y', 'cross_track'}`` or None for a crashed trial)."""
    fig = Figure(figsize=(10, 9), dpi=110)
    ax, ax2 = fig.subplots(2, 1, gridspec_kw={'height_ratios': [2.2, 1]})
    draw_terrain(ax, scenario.terrain)
    ax.plot(traj[:, 1], traj[:, 2], color='white', lw=1.2, ls='--', zorder=7, label='plan')
    seen = set()
    for rec, tr in zip(report['trials'], traces):
        if tr is None:
            continue
        o = rec['outcome']
        ax.plot(tr['x'], tr['y'], color=OUTCOME_COLORS[o], lw=0.8, alpha=0.7, zorder=6,
                label=o.replace('_', ' ') if o not in seen else None)
        seen.add(o)
    draw_pose(ax, scenario.start, label='start')
    draw_pose(ax, scenario.goal, color='yellow', label='goal')
    s = report['summary']
    ax.set_title(f'{report["scenario"]}: {s["trials"]} trials, success '
                 f'{100 * (s["success_rate"] or 0):.0f} %, hard violation '
                 f'{100 * (s["hard_violation_rate"] or 0):.0f} %, crashed {s["crashed"]}')
    ax.legend(loc='upper right', fontsize=8)
    runs = [tr for tr in traces if tr is not None]
    if runs:
        n = min(len(tr['t']) for tr in runs)
        t = runs[0]['t'][:n]
        ct = np.array([np.abs(tr['cross_track'][:n]) for tr in runs])
        with np.errstate(invalid='ignore'):
            lo, med, hi = np.nanpercentile(ct, [5, 50, 95], axis=0)
        ax2.fill_between(t, lo, hi, color='tab:blue', alpha=0.3, label='5–95 % of trials')
        ax2.plot(t, med, color='tab:blue', label='median')
        peaks = np.nanmax(ct, axis=1)
        worst = int(np.nanargmax(peaks))
        ax2.plot(t, ct[worst], color='tab:red', lw=0.8,
                 label=f'worst trial (peak {peaks[worst]:.3g} m)')
        # the band sets the scale; a diverged trial would flatten it to nothing
        top = float(np.nanmax(hi)) if np.isfinite(np.nanmax(hi)) else 0.0
        ax2.set_ylim(0.0, max(0.05, 1.5 * top))
    ax2.set_xlabel('t [s]')
    ax2.set_ylabel('|cross-track error| [m]')
    ax2.grid(alpha=0.3)
    ax2.legend(loc='upper left', fontsize=8)
    fig.tight_layout()
    return fig


def save_verify_png(path, scenario, traj, report, traces) -> None:
    """Write ``verify.png``."""
    verify_figure(scenario, traj, report, traces).savefig(path)
