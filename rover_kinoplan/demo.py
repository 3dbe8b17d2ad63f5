"""``make demo``: drive the *installed* planner node like mission software would.

Starts ``<prefix>/lib/rover_kinoplan/planner_node`` (what ``ros2 run rover_kinoplan
planner_node`` executes) with the installed params file, calls ``~/get_plan`` for the default
scenario's start and goal, receives the latched Path and JointTrajectory, writes
``OUT/result.json`` (docs/DESIGN.md §6.3) and ``OUT/plan.png``, prints a summary and stops the node
with SIGINT.  The node runs on a ROS_DOMAIN_ID no other process holds (``--domain-id`` to
choose one); before the request the demo checks that the node on that domain is its own child
(the ``pid`` on /diagnostics) and the only one, and fails with one line otherwise.
Exit code: 0 plan found, 2 no plan, 1 the demo itself failed.

Usage: ``python -m rover_kinoplan.demo --out out/demo --prefix out/prefix``
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import numpy as np
import yaml

from rover_kinoplan.config import PARAMS_FILE_NODE

PACKAGE = 'rover_kinoplan'


class DemoError(Exception):
    """The demo cannot run (missing install, node died, no answer)."""


def start_node(prefix: pathlib.Path, params: pathlib.Path, env: dict, log: pathlib.Path):
    """Start the installed executable as ``ros2 run`` would; return the Popen."""
    exe = prefix / 'lib' / PACKAGE / 'planner_node'
    if not exe.is_file():
        raise DemoError(f'{exe} not found: install the package into {prefix} first '
                        f'(pip install --prefix {prefix} .)')
    cmd = [str(exe)] if os.access(exe, os.X_OK) else [sys.executable, str(exe)]
    cmd += ['--ros-args', '--params-file', str(params)]
    return subprocess.Popen(cmd, env=env, stdout=log.open('w'), stderr=subprocess.STDOUT)


def stop_node(proc, timeout: float = 30.0) -> int:
    """SIGINT, then wait (the node's clean shutdown path); kill only if it hangs."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            raise DemoError(f'node did not stop within {timeout} s of SIGINT') from None
    return proc.returncode


def result_json(res: dict, goal) -> dict:
    """The docs/DESIGN.md §6 ``result.json`` object from the node's outputs."""
    from rover_kinoplan.ros.conversions import path_to_arrays
    v = res['result']
    arr = path_to_arrays(res['path']) if res['path'] is not None else np.zeros((0, 5))
    final = None
    if len(arr):
        final = {'x': float(arr[-1, 1]), 'y': float(arr[-1, 2]), 'theta': float(arr[-1, 4])}
    return {'status': v['status'], 'error_code': int(v['error_code']),
            'error_msg': v['message'], 'planning_time_s': float(v['planning_time_s']),
            'trajectory_duration_s': float(v['trajectory_duration_s']),
            'path_length_m': float(v['path_length_m']), 'goal_reached': bool(v['goal_reached']),
            'final_pose': final,
            'stats': {k: int(v[k]) for k in ('subgoals_processed', 'subgoals_on_path',
                                             'subgoals_not_reached', 'cells_expanded',
                                             'sim_steps')}}


def plot(scenario, res: dict, out: pathlib.Path) -> None:
    """``plan.png`` drawn by the planner's own picture code from what the node published.

    The trajectory is rebuilt from ~/plan + ~/wheel_trajectory + ~/wheel_effort_trajectory
    (published on ~/execute) and the search tree from
    ~/search_tree (:func:`~rover_kinoplan.ros.conversions.messages_to_trajectory`,
    :func:`~rover_kinoplan.ros.conversions.markers_to_tree`).
    """
    from rover_kinoplan.plotting.plan import save_plan_png
    from rover_kinoplan.ros.conversions import markers_to_tree, messages_to_trajectory
    from rover_kinoplan.types import PlannerStatus, PlanResult, PlanStats

    v = res['result']
    traj = np.zeros((0, 15))
    if res['path'] is not None:
        traj = messages_to_trajectory(res['path'], res['trajectory'], scenario.config.rover,
                                      res.get('effort'))
    tree = markers_to_tree(res['tree']) if res.get('tree') is not None else {}
    tree.pop('regions', None)
    stats = PlanStats(**{k: int(v[k]) for k in ('subgoals_processed', 'subgoals_on_path',
                                                'subgoals_not_reached', 'cells_expanded',
                                                'sim_steps')},
                      planning_time_s=float(v['planning_time_s']))
    try:
        status = PlannerStatus(v['status'])
    except ValueError:            # node-level outcomes (BUSY, NO_TERRAIN) have no planner status
        status = PlannerStatus.UNKNOWN
    result = PlanResult(status, v['message'], traj, stats, scenario.goal, tree)
    save_plan_png(out, scenario, result)


def run(out: pathlib.Path, prefix: pathlib.Path, timeout: float,
        time_limit: float | None = None, domain_id: int | None = None) -> int:
    """The demo; see the module docstring.

    :param out: output folder
    :param prefix: install prefix of the package
    :param timeout: longest wait for the answer [s]
    :param time_limit: planner budget [s] written into a copy of the params file (None: the
        installed default)
    :param domain_id: ROS_DOMAIN_ID for the node (None: one no other process holds).  Either
        way the answer is taken only from the node started here: the client waits for its
        /diagnostics (``pid``) and fails with :class:`DemoError` when another node is there
    :return: exit code
    """
    import contextlib

    from rover_kinoplan.ros.client import (NodeTimeout, WrongNode, free_domain_id, prefix_env,
                                           request_plan)
    from rover_kinoplan.scenario import load_scenario
    out.mkdir(parents=True, exist_ok=True)
    prefix = prefix.resolve()
    params = prefix / 'share' / PACKAGE / 'params' / f'{PACKAGE}.yaml'
    if not params.is_file():
        raise DemoError(f'{params} not found: install the package into {prefix} first')
    data = yaml.safe_load(params.read_text())
    name = data[PARAMS_FILE_NODE]['ros__parameters']['node']['default_scenario']
    if time_limit is not None:
        data[PARAMS_FILE_NODE]['ros__parameters']['planner']['time_limit'] = float(time_limit)
        params = out / 'params.yaml'
        params.write_text(yaml.safe_dump(data))
    scenario = load_scenario(name)
    chosen = (contextlib.nullcontext(domain_id) if domain_id is not None
              else free_domain_id())
    with chosen as domain:
        t0 = time.monotonic()
        proc = start_node(prefix, params, prefix_env(prefix, domain), out / 'node.log')
        alive = lambda: proc.poll() is None  # noqa: E731
        try:
            # node_pid: the executable is exec'd (shebang or sys.executable), so the node's
            # process id is the child's; a node left running on this domain by someone else
            # is refused instead of being believed
            res = request_plan(domain, scenario.start, scenario.goal, timeout, alive=alive,
                               node_pid=proc.pid)
        except NodeTimeout as exc:
            raise DemoError(f'{exc} (node log: {out / "node.log"})') from None
        except WrongNode as exc:
            raise DemoError(str(exc)) from None
        finally:
            rc = stop_node(proc)
        total = time.monotonic() - t0
    data = result_json(res, scenario.goal)
    (out / 'result.json').write_text(json.dumps(data, indent=2) + '\n')
    plot(scenario, res, out / 'plan.png')
    traj = res['trajectory']
    print(f'rover_kinoplan demo: scenario {scenario.name}, start {scenario.start.as_dict()}, '
          f'goal {scenario.goal.as_dict()}')
    print(f'  node: {prefix / "lib" / PACKAGE / "planner_node"} (stopped by SIGINT, exit code '
          f'{rc}; log {out / "node.log"})')
    print(f'  result: {data["status"]} (error_code {data["error_code"]}) '
          f'{data["error_msg"]}'.rstrip())
    print(f'  planning {data["planning_time_s"]:.2f} s (in the node '
          f'{res["result"]["node_time_s"]:.2f} s, service round trip '
          f'{res["elapsed_s"]:.2f} s), trajectory {data["trajectory_duration_s"]:.2f} s, '
          f'{data["path_length_m"]:.2f} m, {len(res["path"].poses) if res["path"] else 0} '
          f'poses, {len(traj.points) if traj else 0} wheel-trajectory points')
    print(f'  stats: {data["stats"]}')
    print(f'  wrote {out / "result.json"} and {out / "plan.png"} ({total:.1f} s in all)')
    if rc != 0:
        raise DemoError(f'node exited with code {rc} after SIGINT (see {out / "node.log"})')
    return 0 if data['error_code'] == 0 else 2


def main(argv=None) -> int:
    """Command line of the demo."""
    ap = argparse.ArgumentParser(prog='python -m rover_kinoplan.demo', description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--out', type=pathlib.Path, default=pathlib.Path('out/demo'))
    ap.add_argument('--prefix', type=pathlib.Path, default=pathlib.Path('out/prefix'))
    ap.add_argument('--timeout', type=float, default=600.0,
                    help='longest wait for the plan [s]')
    ap.add_argument('--time-limit', type=float, default=None,
                    help='planner budget [s] (default: planner.time_limit of the params file)')
    ap.add_argument('--domain-id', type=int, default=None,
                    help='ROS_DOMAIN_ID of the node (default: a free one)')
    args = ap.parse_args(argv)
    try:
        return run(args.out, args.prefix, args.timeout, args.time_limit, args.domain_id)
    except DemoError as exc:
        print(f'rover_kinoplan demo: error: {exc}', file=sys.stderr)
        return 1
    except Exception as exc:        # e.g. a ScenarioError: one line, not a traceback
        print(f'rover_kinoplan demo: error: {type(exc).__name__}: {exc}', file=sys.stderr)
        return 1


if __name__ == '__main__':
    sys.exit(main())
