"""``rover-kinoplan bench physics|planner|replay [--json]`` (docs/DESIGN.md §7).

Each benchmark lives in :mod:`rover_kinoplan.bench` and yields one dict per case; this module
only prints them — one JSON object per line with ``--json``, else an aligned text table.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys

BENCHES = ('physics', 'planner', 'replay')


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``bench`` sub-command."""
    p = sub.add_parser('bench', help='run the physics, planner or replay-sensitivity benchmark',
                       description='Benchmarks of docs/DESIGN.md §7: medians of several runs.')
    p.add_argument('which', choices=BENCHES, help='which benchmark')
    p.add_argument('--json', action='store_true', help='one JSON object per case and line')
    p.add_argument('--runs', type=int, default=None,
                   help='repetitions per case (median reported; default per benchmark)')
    p.add_argument('--case', action='append', default=None,
                   help='only this case / scenario (repeatable)')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the chosen benchmark and print its rows."""
    bench = importlib.import_module(f'rover_kinoplan.bench.{args.which}')
    for row in bench.run(runs=args.runs, cases=args.case,
                         log=lambda msg: print(msg, file=sys.stderr, flush=True)):
        if args.json:
            print(json.dumps(row), flush=True)
        else:
            print('  '.join(f'{k}={_fmt(v)}' for k, v in row.items()), flush=True)
    return 0


def _fmt(v) -> str:
    return f'{v:.4g}' if isinstance(v, float) else str(v)
