"""``rover-kinoplan verify SCENARIO PLAN_DIR [--trials 50] [--seed 0] [--jobs N] [--sweep]``.

Monte-Carlo closed-loop execution of a plan (docs/DESIGN.md §6.2,
:mod:`rover_kinoplan.replay.verify`): each trial drives PLAN_DIR's trajectory with the
tracking law of its ``result.json`` in a perturbed world. Writes ``PLAN_DIR/verify.json`` and
``PLAN_DIR/verify.png``; prints the summary as one JSON object. Progress on stderr: a bar on a
terminal, one line per trial otherwise. Exit 0 when every trial succeeded, 3 when some did
not (the files are written either way), 1 on bad input (one line on stderr).
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time

from rover_kinoplan.errors import KinoplanError

#: exit code when the run completed but not every trial succeeded
EXIT_NOT_ALL = 3


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``verify`` sub-command."""
    p = sub.add_parser('verify', help='Monte-Carlo closed-loop check of a plan under model '
                                      'error',
                       description='Drive the plan of PLAN_DIR with the tracking law it '
                                   'shipped with in perturbed worlds; write verify.json and '
                                   'verify.png into PLAN_DIR.')
    p.add_argument('scenario', help='scenario file or built-in name the plan was made in')
    p.add_argument('plan_dir', type=pathlib.Path,
                   help='directory with result.json and trajectory.csv (`plan --out`)')
    p.add_argument('--trials', type=int, default=50, help='number of trials (50)')
    p.add_argument('--seed', type=int, default=0, help='seed of the trial draws (0)')
    p.add_argument('--jobs', type=int, default=None,
                   help='parallel processes (default: all cores); results do not depend on it')
    p.add_argument('--sweep', action='store_true',
                   help='also find, axis by axis, the largest perturbation that still succeeds')
    p.add_argument('--no-png', action='store_true', help='skip verify.png')
    p.set_defaults(func=run)


class _Progress:
    """Progress of the trials on stderr: a bar on a terminal, a line per trial otherwise.

    The points of ``--sweep`` come after the ``total`` trials; how many there are depends
    on the bisection, so they are counted on their own, without a total.

    :param total: the number of trials (without the sweep's)
    """

    def __init__(self, total: int):
        self.total, self.done, self.t0 = total, 0, time.monotonic()
        self.tty = sys.stderr.isatty()

    def __call__(self, rec: dict) -> None:
        self.done += 1
        el = time.monotonic() - self.t0
        extra = f' ({rec["error"]})' if rec['outcome'] == 'crashed' else ''
        if self.done > self.total:
            n = self.done - self.total
            if self.tty:
                print(f'\rverify sweep: {n} trials {el:5.1f} s', end='', file=sys.stderr,
                      flush=True)
            else:
                print(f'verify: sweep trial {rec["index"]} {rec["outcome"]}{extra} '
                      f'[{n}, {el:.1f} s]', file=sys.stderr, flush=True)
        elif self.tty:
            w = 30
            k = min(w, w * self.done // max(1, self.total))
            end = '\n' if self.done == self.total else ''
            print(f'\rverify [{"#" * k}{"." * (w - k)}] {self.done}/{self.total} '
                  f'{el:5.1f} s', end=end, file=sys.stderr, flush=True)
        else:
            print(f'verify: trial {rec["index"]} {rec["outcome"]}{extra} '
                  f'[{self.done}/{self.total}, {el:.1f} s]', file=sys.stderr, flush=True)

    def close(self) -> None:
        """End the sweep's terminal line, if one was written."""
        if self.tty and self.done > self.total:
            print(file=sys.stderr, flush=True)


def run(args: argparse.Namespace) -> int:
    """Verify, write the files, print the summary; return the exit code."""
    from rover_kinoplan.replay.verify import verify
    from rover_kinoplan.scenario import load_scenario

    if args.trials < 1:
        raise KinoplanError(f'--trials must be at least 1, got {args.trials}')
    if args.jobs is not None and args.jobs < 1:
        raise KinoplanError(f'--jobs must be at least 1, got {args.jobs}')
    sc = load_scenario(args.scenario)
    t0 = time.monotonic()
    progress = _Progress(args.trials)
    rep = verify(sc, args.plan_dir, scenario_arg=args.scenario, trials=args.trials,
                 seed=args.seed, jobs=args.jobs, do_sweep=args.sweep, progress=progress)
    progress.close()
    traces = rep.pop('_traces')
    rep['wall_time_s'] = time.monotonic() - t0
    out = pathlib.Path(args.plan_dir)
    (out / 'verify.json').write_text(json.dumps(rep, indent=1) + '\n')
    if not args.no_png:
        from rover_kinoplan.plotting.verify import save_verify_png
        from rover_kinoplan.results import read_trajectory_csv
        save_verify_png(out / 'verify.png', sc, read_trajectory_csv(out / 'trajectory.csv'),
                        rep, traces)
    summary = {'scenario': sc.name, **rep['summary'], 'wall_time_s': rep['wall_time_s']}
    if 'sweep' in rep:
        summary['sweep'] = {k: v['bound'] for k, v in rep['sweep']['axes'].items()}
    print(json.dumps(summary))
    return 0 if rep['summary']['outcomes']['success'] == rep['summary']['trials'] \
        else EXIT_NOT_ALL
