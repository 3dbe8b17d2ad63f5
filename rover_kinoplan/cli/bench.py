"""``rover-kinoplan bench physics|planner|replay|suite [--json]`` (docs/DESIGN.md §7).

``bench planner --large [--budget S] [--runs N]`` plans the 100 m × 100 m map of
:mod:`rover_kinoplan.bench.large` instead of the built-ins.

Each benchmark lives in :mod:`rover_kinoplan.bench` and yields one dict per case; this module
only prints them — one JSON object per line with ``--json``, else an aligned text table.
``bench suite`` (the generated tasks of :mod:`rover_kinoplan.bench.suite`) takes
``--family F`` (repeatable), ``--budget S``, ``--jobs N``, ``--set JSON`` (planner overrides
on top of every task's own, e.g. ``'{"torque_slew_rate": 20}'``: the suite as a check of a
variant's generality) and ``--write DIR``, shows a
progress bar on stderr when stderr is a terminal, and ends with a per-family summary (on
stdout, or on stderr with ``--json`` so that stdout holds exactly one line per task).
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import json
import os
import pathlib
import sys

from rover_kinoplan.errors import KinoplanError

BENCHES = ('physics', 'planner', 'replay', 'suite')
#: default planning budget of one suite task [s]
SUITE_BUDGET_S = 30.0


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``bench`` sub-command."""
    p = sub.add_parser('bench', help='run the physics, planner, replay-sensitivity or suite '
                                     'benchmark',
                       description='Benchmarks of docs/DESIGN.md §7: medians of several runs; '
                                   '`suite` plans the generated tasks of issue 14.')
    p.add_argument('which', choices=BENCHES, help='which benchmark')
    p.add_argument('--json', action='store_true', help='one JSON object per case and line')
    p.add_argument('--runs', type=int, default=None,
                   help='repetitions per case (median reported; default per benchmark)')
    p.add_argument('--case', action='append', default=None,
                   help='only this case / scenario (repeatable; suite: a task id)')
    p.add_argument('--family', action='append', default=None,
                   help='suite: only this family (repeatable; default all)')
    p.add_argument('--budget', type=float, default=None,
                   help=f'suite: planning time limit per task [s] (default {SUITE_BUDGET_S:g}); '
                        'planner --large: per run')
    p.add_argument('--jobs', type=int, default=None,
                   help='suite: tasks planned at once, one process each (default: all cores)')
    p.add_argument('--large', action='store_true',
                   help='planner: the 100 m x 100 m map at 0.1 m (1 M cells) and its 60 m route '
                        'instead of the built-ins (--budget: its planning time limit, default '
                        '60 s)')
    p.add_argument('--set', dest='planner_set', default=None, metavar='JSON',
                   help='suite: a JSON object of planner.* overrides applied on top of every '
                        "task's own, e.g. '{\"torque_slew_rate\": 20}' (validated like a "
                        'scenario file; --write writes them too)')
    p.add_argument('--write', type=pathlib.Path, default=None, metavar='DIR',
                   help='suite: write the selected tasks as scenario files into DIR and exit')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the chosen benchmark and print its rows."""
    if args.which == 'suite':
        return _suite(args)
    if args.large and args.which != 'planner':
        raise KinoplanError('--large applies to bench planner only')
    if args.planner_set is not None:
        raise KinoplanError('--set applies to bench suite only')
    if args.budget is not None and not args.budget > 0:
        raise KinoplanError(f'--budget must be positive, got {args.budget:g}')
    log = lambda msg: print(msg, file=sys.stderr, flush=True)  # noqa: E731
    if args.large:
        from rover_kinoplan.bench import large
        for row in large.run(runs=args.runs, log=log, budget=args.budget):
            _print(row, args.json)
        return 0
    bench = importlib.import_module(f'rover_kinoplan.bench.{args.which}')
    for row in bench.run(runs=args.runs, cases=args.case, log=log):
        _print(row, args.json)
    return 0


def _suite(args: argparse.Namespace) -> int:
    """``bench suite``: write, or plan and judge, the selected tasks."""
    from rover_kinoplan.bench.suite import make, task_ids
    from rover_kinoplan.bench.suite.runner import run_suite, summarize

    ids = task_ids(args.family)
    if args.case:
        unknown = sorted(set(args.case) - set(ids))
        if unknown:
            raise KinoplanError(f'unknown task {unknown[0]!r} (e.g. {ids[0]})')
        ids = [t for t in ids if t in set(args.case)]
    overrides = _planner_overrides(args.planner_set)
    if args.write is not None:
        for tid in ids:
            task = make(tid)
            if overrides:
                task = dataclasses.replace(task, planner={**task.planner, **overrides})
            print(task.write(args.write))
        return 0
    budget = SUITE_BUDGET_S if args.budget is None else args.budget
    if not budget > 0:
        raise KinoplanError(f'--budget must be positive, got {budget:g}')
    jobs = (os.cpu_count() or 1) if args.jobs is None else args.jobs
    if jobs < 1:
        raise KinoplanError(f'--jobs must be >= 1, got {jobs}')
    bar = _Bar(len(ids)) if sys.stderr.isatty() else None
    rows = []
    for row in run_suite(ids, budget, jobs,
                         on_done=bar.update if bar is not None else None,
                         planner=overrides):
        rows.append(row)
        if bar is not None:
            bar.clear()
        _print(row, args.json)
        if bar is not None:
            bar.draw()
    if bar is not None:
        bar.clear()
    out = sys.stderr if args.json else sys.stdout
    for fam in summarize(rows):
        print('  '.join(f'{k}={_fmt(v)}' for k, v in fam.items()), file=out, flush=True)
    return 0


def _planner_overrides(text: str | None) -> dict:
    """The ``--set`` planner overrides, validated by the config schema.

    :param text: a JSON object of ``planner.*`` keys and values, or None
    :return: the overrides (empty for None)
    :raises KinoplanError: not a JSON object, or a key or value the schema refuses (its
        message names ``planner.KEY``)
    """
    if text is None:
        return {}
    from rover_kinoplan.config import KinoplanConfig
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise KinoplanError(f'--set: not valid JSON ({exc.msg} at character {exc.pos})') \
            from None
    if not isinstance(data, dict):
        raise KinoplanError(f'--set: expected a JSON object of planner keys, got {text!r}')
    KinoplanConfig.from_dict({'planner': data})      # raises ConfigError naming the key
    return data


class _Bar:
    """A one-line progress bar on a terminal's stderr: ``[#####.....] 12/42 last-task``."""

    def __init__(self, total: int, width: int = 30):
        self.total, self.width, self.done, self.last = total, width, 0, ''
        self.draw()

    def update(self, row: dict, done: int, total: int) -> None:
        self.done, self.last = done, f'{row["task"]} {row["status"]}'

    def draw(self) -> None:
        fill = int(self.width * self.done / max(1, self.total))
        sys.stderr.write(f'\r[{"#" * fill}{"." * (self.width - fill)}] '
                         f'{self.done}/{self.total} {self.last}\x1b[K')
        sys.stderr.flush()

    def clear(self) -> None:
        sys.stderr.write('\r\x1b[K')
        sys.stderr.flush()


def _print(row: dict, as_json: bool) -> None:
    if as_json:
        print(json.dumps(row), flush=True)
    else:
        print('  '.join(f'{k}={_fmt(v)}' for k, v in row.items()), flush=True)


def _fmt(v) -> str:
    return f'{v:.4g}' if isinstance(v, float) else str(v)
