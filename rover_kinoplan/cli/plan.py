"""``rover-kinoplan plan SCENARIO --out DIR [--time-limit S]`` (docs/DESIGN.md §6).

Writes ``DIR/result.json``, ``DIR/trajectory.csv`` and ``DIR/plan.png``.  The numba kernels are
compiled (first run, ~30 s) or loaded before the planning clock starts; that time is
``compile_time_s`` in ``result.json``, not part of ``planning_time_s``.  Exit 0 on success,
2 when no plan was found (no valid path, time limit, canceled), 1 on bad input (one line on
stderr).  Progress lines (sub-goals processed, elapsed time) go to stderr.  ``--seed N`` of
the published command line is still accepted (hidden from ``--help``); planning is
deterministic, so it has no effect and says so on stderr.
"""

from __future__ import annotations

import argparse
import dataclasses
import pathlib
import sys

from rover_kinoplan.errors import KinoplanError
from rover_kinoplan.types import PlannerStatus

#: statuses that mean "the request itself is bad" (exit 1)
BAD_INPUT = (PlannerStatus.INVALID_START, PlannerStatus.INVALID_GOAL,
             PlannerStatus.START_OUTSIDE_MAP, PlannerStatus.GOAL_OUTSIDE_MAP,
             PlannerStatus.INVALID_REQUEST)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``plan`` sub-command."""
    p = sub.add_parser('plan', help='plan a feasible trajectory and wheel torques',
                       description='Two-level kinodynamic planner (paper §4) on a scenario; '
                                   'writes result.json, trajectory.csv and plan.png.')
    p.add_argument('scenario', help='scenario file or built-in name (see `scenarios`)')
    p.add_argument('--out', type=pathlib.Path, required=True, help='output directory')
    p.add_argument('--time-limit', type=float, default=None,
                   help='wall-clock planning budget [s] (default: planner.time_limit)')
    # kept for the published command line; there is nothing to seed
    p.add_argument('--seed', type=int, default=None, help=argparse.SUPPRESS)
    p.add_argument('--no-png', action='store_true', help='skip plan.png')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Plan, write the three files, return the exit code."""
    from rover_kinoplan.cli.kernels import KernelClock
    from rover_kinoplan.config.tracking import tracking_law
    from rover_kinoplan.planning.budget import Budget
    from rover_kinoplan.planning.planner import Planner
    from rover_kinoplan.planning.warmup import warm_up
    from rover_kinoplan.results import write_result_json, write_trajectory_csv
    from rover_kinoplan.scenario import load_scenario

    if args.time_limit is not None and not args.time_limit > 0:
        raise KinoplanError(f'--time-limit must be positive, got {args.time_limit:g}')
    if args.seed is not None:
        print('rover-kinoplan plan: --seed has no effect (planning is deterministic)',
              file=sys.stderr)
    sc = load_scenario(args.scenario)
    budget = Budget.from_config(sc.config.planner)
    if args.time_limit is not None:
        budget = dataclasses.replace(budget, time_limit_s=float(args.time_limit))
    out = pathlib.Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise KinoplanError(f'cannot create output directory {str(out)!r}: {exc.strerror}') \
            from None

    def progress(info: dict) -> None:
        print(f'plan {sc.name}: {info["elapsed_s"]:6.1f} s, sub-goals processed '
              f'{info["subgoals_processed"]}, not reached {info["subgoals_not_reached"]}, '
              f'best cost-to-go {info["best_cost_to_go_m"]:.1f} m', file=sys.stderr, flush=True)

    # compiling is not planning: fill or load the kernel cache before the budget's clock runs
    with KernelClock('plan', watch=True) as kernels:
        warm_up()
    planner = Planner(sc.terrain, sc.config)
    res = planner.plan(sc.start, sc.goal, budget, progress=progress)
    pc = sc.config.planner
    obj = write_result_json(out / 'result.json', res, pc.goal_tolerance_xy,
                            pc.goal_tolerance_theta, tracking_law(sc.config),
                            compile_time_s=kernels.elapsed)
    write_trajectory_csv(out / 'trajectory.csv', res.trajectory)
    if not args.no_png:
        from rover_kinoplan.plotting.plan import save_plan_png
        save_plan_png(out / 'plan.png', sc, res)
    st = res.stats
    print(f'plan {sc.name}: {res.status.value} in {st.planning_time_s:.2f} s — sub-goals '
          f'processed {st.subgoals_processed}, on path {st.subgoals_on_path}, not reached '
          f'{st.subgoals_not_reached}; t_f {obj["trajectory_duration_s"]:.2f} s, '
          f'{obj["path_length_m"]:.2f} m; kernels {"compiled" if kernels.noticed else "loaded"} '
          f'in {kernels.elapsed:.1f} s before planning', file=sys.stderr)
    if res.success:
        return 0
    if res.status in BAD_INPUT:
        print(f'rover-kinoplan plan: error: {res.message}', file=sys.stderr)
        return 1
    return 2
