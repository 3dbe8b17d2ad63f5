"""Golden plans of the six built-in scenarios: what a bit-identical restructuring must keep.

Each built-in is planned with the planner API and a generous time budget (the search is
deterministic, so the budget only has to be large enough never to be reached on a loaded
machine).  What is compared: the status, the ``result.json`` search statistics, the number
of trajectory rows and a SHA-256 of the trajectory's float64 bytes (row-major, the exact
values ``trajectory.csv`` writes with ``repr``).

Regenerate ``builtins.json`` only in a commit that says why the plans changed::

    .venv/bin/python -m test.golden.plans --write
"""

from __future__ import annotations

import argparse
import hashlib
import json
import pathlib
import sys

import numpy as np

#: the committed checksums
GOLDEN_FILE = pathlib.Path(__file__).with_name('builtins.json')
#: planning budget of a golden plan [s]; far above the 1-6 s the built-ins take
TIME_LIMIT_S = 900.0


def trajectory_sha256(traj: np.ndarray) -> str:
    """SHA-256 hex digest of a trajectory's float64 values (row-major).

    :param traj: array (n, 15)
    :return: 64 hex characters
    """
    return hashlib.sha256(np.ascontiguousarray(traj, dtype='<f8').tobytes()).hexdigest()


def plan_record(name: str) -> dict:
    """Plan one built-in and return what the golden file keeps of it.

    :param name: built-in scenario name
    :return: ``{'status', 'stats', 'rows', 'trajectory_sha256'}``
    """
    from rover_kinoplan.planning import Budget, Planner
    from rover_kinoplan.scenario import load_scenario

    sc = load_scenario(name)
    budget = Budget(TIME_LIMIT_S, sc.config.planner.max_iterations)
    res = Planner(sc.terrain, sc.config).plan(sc.start, sc.goal, budget)
    return {'status': res.status.value, 'stats': res.stats.as_dict(),
            'rows': int(len(res.trajectory)),
            'trajectory_sha256': trajectory_sha256(res.trajectory)}


def main(argv=None) -> int:
    """Print (or with ``--write`` store) the golden records of every built-in."""
    from rover_kinoplan.scenario import builtin_names

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--write', action='store_true', help=f'write {GOLDEN_FILE.name}')
    args = ap.parse_args(argv)
    records = {}
    for name in builtin_names():
        records[name] = plan_record(name)
        print(name, json.dumps(records[name]), file=sys.stderr, flush=True)
    text = json.dumps(records, indent=2, sort_keys=True) + '\n'
    if args.write:
        GOLDEN_FILE.write_text(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == '__main__':
    sys.exit(main())
