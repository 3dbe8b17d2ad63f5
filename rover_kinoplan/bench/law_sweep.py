"""Plan built-ins under planner overrides and say why the local motions ended.

``python -m rover_kinoplan.bench.law_sweep [--set JSON]... [--time-limit S] SCENARIO ...``
plans every scenario once per ``--set`` (a JSON object of ``planner.*`` overrides, e.g.
``'{"feedback_form": "rate", "terrain_torque_gain": 1.0}'``; none = the shipped
configuration) and prints one JSON line per plan: status, ``planning_time_s``,
``sim_steps``, the trajectory duration, the torque smoothness of the planned trajectory
(:func:`rover_kinoplan.results.torque_smoothness`) and ``motion_ends``: how many simulated
motions ended for which reason (:func:`rover_kinoplan.planning.motion.why_name`: a violated
constraint by name, e.g. ``slip_long``, or ``diverging``, ``straying``, ``domain``, …).

Why: a change of the local planner's control law shows up as a changed outcome of the search
long after the cause; the tally of motion ends says whether motions fail on slip, stray from
the canonical path or simply stop reaching new cells (issue 13 item 2, BENCHMARKS.md
"Wheel-torque smoothness").  Sub-goals searched ahead on worker threads count too, so the
tally varies a little between identical runs; sim_steps and the plan do not.
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import json
import sys

from rover_kinoplan.planning import Budget, Planner, motion
from rover_kinoplan.results import torque_smoothness
from rover_kinoplan.scenario import load_scenario


def plan_counted(name: str, overrides: dict, time_limit: float | None = None) -> dict:
    """Plan one built-in with planner overrides, counting why its local motions ended.

    :param name: built-in scenario name
    :param overrides: ``planner.*`` field values, e.g. ``{'terrain_torque_gain': 1.0}``
    :param time_limit: planning budget [s] (default: the scenario's ``planner.time_limit``)
    :return: ``scenario``, ``overrides``, ``status``, ``planning_time_s`` [s], ``sim_steps``,
        ``duration_s`` [s], ``torque_tv_max`` [N·m/s], ``lr_hf_corr_min`` [-],
        ``hf_share_max`` [-], ``lr_swing_rate_max`` [1/min] and ``motion_ends``
        ({reason: count})
    """
    sc = load_scenario(name)
    pc = dataclasses.replace(sc.config.planner, **overrides)
    if time_limit is not None:
        pc = dataclasses.replace(pc, time_limit=float(time_limit))
    config = dataclasses.replace(sc.config, planner=pc)
    ends: collections.Counter = collections.Counter()
    inner = motion.simulate_motion

    def counted(*args, **kwargs):
        out = inner(*args, **kwargs)
        ends[motion.why_name(int(out[3]))] += 1
        return out

    motion.simulate_motion = counted   # the local planner calls it through the module
    try:
        res = Planner(sc.terrain, config).plan(sc.start, sc.goal, Budget.from_config(pc))
    finally:
        motion.simulate_motion = inner
    ts = torque_smoothness(res.trajectory)
    return {'scenario': name, 'overrides': overrides, 'status': res.status.value,
            'planning_time_s': round(res.stats.planning_time_s, 2),
            'sim_steps': res.stats.sim_steps, 'duration_s': round(res.duration_s, 1),
            'torque_tv_max': round(ts['torque_tv_max'], 2),
            'lr_hf_corr_min': round(ts['lr_hf_corr_min'], 2),
            'hf_share_max': round(ts['hf_share_max'], 2),
            'lr_swing_rate_max': round(ts['lr_swing_rate_max'], 1),
            'motion_ends': dict(sorted(ends.items()))}


def main(argv=None) -> int:
    """Command line (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--set', action='append', type=json.loads, default=None, metavar='JSON',
                    help='planner overrides as a JSON object (repeatable; none = shipped)')
    ap.add_argument('--time-limit', type=float, default=None, help='planning budget [s]')
    ap.add_argument('scenarios', nargs='+')
    a = ap.parse_args(argv)
    for name in a.scenarios:
        for overrides in a.set or [{}]:
            print(json.dumps(plan_counted(name, overrides, a.time_limit)), flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
