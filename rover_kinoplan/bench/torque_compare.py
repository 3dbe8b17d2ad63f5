"""Side-by-side planner runs of two checkouts: planning time, sim_steps, torque smoothness.

``python -m rover_kinoplan.bench.torque_compare --base DIR [--runs N] [SCENARIO ...]`` plans
each scenario with the checkout at DIR (e.g. a ``git worktree`` of main) and with this one,
alternating, each run in a fresh subprocess with that checkout's package and numba cache
first on the path, and prints one JSON line per run: which tree, scenario, status,
``planning_time_s``, ``sim_steps`` and :func:`rover_kinoplan.results.torque_smoothness` of
the planned trajectory (computed here, so both trees are measured with the same code).
Why: planning times on a shared machine drift by tens of percent from one hour to the next;
only runs made side by side compare.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile

import numpy as np

from rover_kinoplan.results import torque_smoothness

_RUN = r'''
import json, sys
import numpy as np
from rover_kinoplan.scenario import load_scenario
from rover_kinoplan.planning import Budget, Planner
sc = load_scenario(sys.argv[1])
res = Planner(sc.terrain, sc.config).plan(sc.start, sc.goal, Budget.from_config(sc.config.planner))
np.save(sys.argv[2], res.trajectory)
print(json.dumps({'status': res.status.value, 'planning_time_s': res.stats.planning_time_s,
                  'sim_steps': res.stats.sim_steps,
                  'trajectory_duration_s': res.duration_s}))
'''

HERE = pathlib.Path(__file__).resolve().parents[2]


def plan_with(tree: pathlib.Path, scenario: str) -> dict:
    """Plan one scenario with the package of another checkout.

    :param tree: repository root whose ``rover_kinoplan`` is imported
    :param scenario: built-in scenario name
    :return: status, planning_time_s [s], sim_steps, trajectory_duration_s [s] and the
        torque smoothness of the planned trajectory
    """
    env = dict(os.environ, PYTHONPATH=str(tree), NUMBA_CACHE_DIR=str(tree / '.numba_cache'))
    with tempfile.TemporaryDirectory() as tmp:
        npy = pathlib.Path(tmp) / 'traj.npy'
        out = subprocess.run([sys.executable, '-c', _RUN, scenario, str(npy)], cwd=tree,
                             env=env, capture_output=True, text=True, timeout=1800)
        if out.returncode != 0:
            raise RuntimeError(f'{tree}: {scenario}: {out.stderr.strip()[-400:]}')
        row = json.loads(out.stdout.strip().splitlines()[-1])
        row.update(torque_smoothness(np.load(npy)))
    return row


def main(argv=None) -> int:
    """Command line (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--base', required=True, type=pathlib.Path, help='baseline checkout')
    ap.add_argument('--runs', type=int, default=1, help='runs per tree and scenario')
    ap.add_argument('--only', choices=('base', 'new'), default=None,
                    help='run one tree only')
    ap.add_argument('scenarios', nargs='*',
                    default=['fig5_slippery', 'fig6_large_slippery', 'fig7_obstacles'])
    a = ap.parse_args(argv)
    trees = [('base', a.base.resolve()), ('new', HERE)]
    if a.only:
        trees = [t for t in trees if t[0] == a.only]
    for sc in a.scenarios:
        for k in range(a.runs):
            for label, tree in trees:
                row = {'tree': label, 'scenario': sc, 'run': k, **plan_with(tree, sc)}
                print(json.dumps(row), flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
