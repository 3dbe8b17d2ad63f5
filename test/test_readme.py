"""Every command of the README's "Command line" section works as written (issue 15, item 17).

The command lines are read from the README's code block (not copied here) and run from the
repository root through ``<repo>/.venv/bin/rover-kinoplan``, the executable the README names,
which ``make venv`` (and so ``make demo`` / ``make test``) installs. Optional groups
``[a]`` / ``[a | b]`` are expanded (each group left out, or each alternative put in) and
``a|b`` alternatives become one run each. Deviations from the text, all visible in the test ids:

- output paths (``--out X``, and ``out/...`` arguments) go into a temporary folder instead of
  the checkout;
- ``plan ... [--time-limit 10]`` runs with ``--time-limit 60`` when the group is put in (the
  README's 10 s also runs, as the default when the group is left out), so that a loaded machine
  does not turn it into a timeout;
- ``bench physics|planner|replay [--json]`` runs with ``--help`` (each benchmark takes minutes);
- ``verify``'s optional groups are put in one at a time (not all their combinations: 16 runs
  of 50 trials, half of them sweeps, take most of an hour on 2 cores), and every run draws
  ``--trials 4`` (the README's 50 is what ``--trials 50`` and the default mean, checked by
  test/cli/test_verify.py; a sweep keeps its own 4 trials per point);
- ``replay --dt-scale 0.5`` open loop may exit 1: the README says it reaches the goal only on
  sand_crossing; it must still print its JSON report.

In a worktree whose .venv is shared with another checkout the venv's editable install may
point at that checkout; then ``PYTHONPATH`` is set to this repository so its code runs.
"""

from __future__ import annotations

import itertools
import json
import os
import pathlib
import re
import shlex
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
EXE = ROOT / '.venv' / 'bin' / 'rover-kinoplan'
PREFIX = '.venv/bin/rover-kinoplan'
pytestmark = pytest.mark.timeout(600)


def readme_commands() -> list[str]:
    """The ``.venv/bin/rover-kinoplan`` lines of the README's "Command line" code block,
    without their comments."""
    text = (ROOT / 'README.md').read_text()
    section = re.search(r'^## Command line\n(.*?)(?=^## )', text, re.M | re.S).group(1)
    block = re.search(r'```bash\n(.*?)```', section, re.S).group(1)
    lines = [ln.split('  #')[0].strip() for ln in block.splitlines()]
    return [ln for ln in lines if ln.startswith(PREFIX + ' ')]


def expand(line: str) -> list[list[str]]:
    """Concrete argument lists (without the program) of one README command line."""
    rest = line[len(PREFIX):].strip()
    groups = re.findall(r'\[([^\]]*)\]', rest)
    base = re.sub(r'\s*\[[^\]]*\]', '', rest).split()
    choices = [[[]] + [alt.split() for alt in g.split('|')] for g in groups]
    if base[0] == 'verify':          # one group at a time (the module docstring)
        picks = [[[]] * len(groups)] + [
            [alt if j == i else [] for j in range(len(groups))]
            for i, c in enumerate(choices) for alt in c[1:]]
    else:
        picks = itertools.product(*choices)
    out = []
    for pick in picks:
        args = base + [a for p in pick for a in p]
        alts = [i for i, a in enumerate(args) if '|' in a]
        if alts:
            i = alts[0]
            for alt in args[i].split('|'):
                out.append(args[:i] + [alt] + args[i + 1:])
        else:
            out.append(args)
    return out


def cases() -> list[list[str]]:
    return [args for line in readme_commands() for args in expand(line)]


def _runnable(args: list[str], tmp: pathlib.Path) -> list[str]:
    """The deviations of the module docstring."""
    args = list(args)
    for i, a in enumerate(args):
        if i and args[i - 1] == '--out' or a.startswith('out/'):
            args[i] = str(tmp / a)
    if args[0] == 'plan' and '--time-limit' in args:
        args[args.index('--time-limit') + 1] = '60'
    if args[0] == 'bench':
        args = args + ['--help']
    if args[0] == 'verify':
        if '--trials' in args:
            args[args.index('--trials') + 1] = '4'
        else:
            args += ['--trials', '4']
    return args


@pytest.fixture(scope='module')
def env():
    assert EXE.is_file() and os.access(EXE, os.X_OK), \
        f'{EXE} missing: `make venv` must install the package into .venv (README)'
    e = dict(os.environ, MPLBACKEND='Agg')
    where = subprocess.run([str(EXE.parent / 'python'), '-c',
                            'import rover_kinoplan; print(rover_kinoplan.__file__)'],
                           capture_output=True, text=True, cwd='/', timeout=120)
    assert where.returncode == 0, where.stderr
    if not pathlib.Path(where.stdout.strip()).resolve().is_relative_to(ROOT):
        e['PYTHONPATH'] = str(ROOT)       # a venv shared with another checkout
    return e


@pytest.fixture(scope='module')
def tmp(tmp_path_factory):
    return tmp_path_factory.mktemp('readme')


def _run(args, env, tmp):
    cmd = [str(EXE)] + _runnable(args, tmp)
    return cmd, subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True,
                               timeout=580)


@pytest.fixture(scope='module')
def planned(env, tmp):
    """The README's plan lines, run before any replay of their trajectory."""
    return [_run(args, env, tmp) for args in cases() if args[0] == 'plan']


def test_the_readme_shows_every_sub_command():
    from rover_kinoplan.cli import COMMAND_MODULES
    assert {args[0] for args in cases()} == set(COMMAND_MODULES)
    assert all(line.startswith(PREFIX) for line in readme_commands())


def test_plan_lines(planned, tmp):
    assert planned
    for cmd, p in planned:
        assert p.returncode == 0, (cmd, p.stderr[-2000:])
        out = pathlib.Path(cmd[cmd.index('--out') + 1])
        res = json.loads((out / 'result.json').read_text())
        assert res['status'] == 'SUCCESS', res
        assert (out / 'trajectory.csv').is_file() and (out / 'plan.png').is_file()


@pytest.mark.parametrize('args', [a for a in cases() if a[0] != 'plan'],
                         ids=lambda a: ' '.join(a))
def test_readme_command(args, env, tmp, planned):
    cmd, p = _run(args, env, tmp)
    ok = (0, 1) if args[0] == 'replay' and '--dt-scale' in args and \
        '--closed-loop' not in args else (0,)
    if args[0] == 'verify':
        ok = (0, 3)         # 3: it ran, and not every trial succeeded (the README's table)
    assert p.returncode in ok, (cmd, p.returncode, p.stdout[-2000:], p.stderr[-2000:])
    if args[0] == 'scenarios':
        assert 'fig5_slippery' in p.stdout
    elif args[0] == 'show' and '--out' in args:
        assert pathlib.Path(cmd[cmd.index('--out') + 1]).stat().st_size > 10_000
    elif args[0] == 'replay':
        rep = json.loads(p.stdout)
        assert 'goal_reached' in rep and 'violations' in rep
    elif args[0] == 'simulate':
        out = pathlib.Path(cmd[cmd.index('--out') + 1])
        assert (out / 'trajectory.csv').is_file()
        assert json.loads(p.stdout.splitlines()[-1])['scenario'] == 'fig5_slippery'
    elif args[0] == 'bench':
        assert p.stdout.startswith('usage: rover-kinoplan bench')
    elif args[0] == 'verify':
        out = pathlib.Path(cmd[cmd.index('verify') + 2])
        rep = json.loads((out / 'verify.json').read_text())
        assert rep['summary']['trials'] == 4, rep['summary']
        assert (out / 'verify.png').is_file()
        if '--sweep' in args:
            assert 'sweep' in rep, list(rep)


def test_readme_python_m_form_is_the_same_program(env):
    """``.venv/bin/python -m rover_kinoplan ...`` (the README's other spelling)."""
    p = subprocess.run([str(EXE.parent / 'python'), '-m', 'rover_kinoplan', '--version'],
                       cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)
    q = subprocess.run([str(EXE), '--version'], cwd=ROOT, env=env, capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == q.returncode == 0 and p.stdout == q.stdout
