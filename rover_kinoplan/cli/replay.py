"""``rover-kinoplan replay SCENARIO TRAJECTORY.csv [--dt-scale K] [--closed-loop | --window S]``.

The ``replay`` command of docs/DESIGN.md §6, with two extensions.

Re-simulates the planned torques open-loop from the settled start with the physics core
(physics step × K, same control tick) and prints one JSON object: ``goal_reached``,
``final_pose_error {xy, theta}``, ``violations`` (plus the mode, the final pose and speed).
Exit 0 iff no constraint was violated and the goal neighbourhood was reached.

``--closed-loop`` (an extension) drives the trajectory with the planner's control law tracking
its poses and velocities instead of applying its torques
(:mod:`rover_kinoplan.replay.closed_loop`).

``--window S`` (an extension) replays at the planned step and re-simulates every S-second
window at the ``--dt-scale`` step from the state the planned-step replay has at the window's
start (:mod:`rover_kinoplan.replay.windowed`); the JSON then has ``windows`` (count, start
times of the violating ones, worst value/limit, worst drift) and ``reference_violations``.
Exit 0 iff no window and no step of the planned-step replay violates a constraint and the last
window ends in V(q_goal).
"""

from __future__ import annotations

import argparse
import json
import pathlib


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``replay`` sub-command."""
    p = sub.add_parser('replay', help='re-simulate a planned trajectory open-loop',
                       description='Apply the torques of trajectory.csv open-loop from the '
                                   'settled start and check the constraints and the goal.')
    p.add_argument('scenario', help='scenario file or built-in name')
    p.add_argument('trajectory', type=pathlib.Path, help='trajectory.csv written by `plan`')
    p.add_argument('--dt-scale', type=float, default=1.0,
                   help='multiply the physics step by K (e.g. 0.5 halves it)')
    p.add_argument('--closed-loop', action='store_true',
                   help='track the trajectory with the planner\'s controller instead of '
                        'applying its torques open-loop')
    p.add_argument('--window', type=float, default=None, metavar='S',
                   help='replay at the planned step and re-simulate every S-second window at '
                        'the --dt-scale step from the state the planned-step replay has at '
                        'its start (checks the torques at the finer step without the drift '
                        'of a whole open-loop replay)')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Replay and print the JSON report; return 0 iff feasible and the goal is reached."""
    from rover_kinoplan.cli.kernels import KernelClock
    from rover_kinoplan.replay import replay
    from rover_kinoplan.results import read_trajectory_csv
    from rover_kinoplan.scenario import load_scenario

    sc = load_scenario(args.scenario)
    traj = read_trajectory_csv(args.trajectory)
    with KernelClock('replay'):           # the notice on a cold kernel cache
        rep = replay(sc, traj, dt_scale=args.dt_scale, closed_loop=args.closed_loop,
                     window_s=args.window)
    print(json.dumps(rep))
    ok = rep['goal_reached'] and not rep['violations'] and not rep.get('reference_violations')
    return 0 if ok else 1
