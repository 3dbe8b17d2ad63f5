"""The ``rover-kinoplan`` command line (docs/DESIGN.md §6).

Each sub-command lives in its own module of this package exposing
``register(subparsers)``; that function adds its parser and sets ``func(args) -> int``.
Errors raised on purpose (:class:`~rover_kinoplan.errors.KinoplanError`) become one line on
stderr and exit code 1.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from rover_kinoplan import __version__
from rover_kinoplan.errors import KinoplanError

#: sub-command modules, in the order ``--help`` lists them
COMMAND_MODULES = ('scenarios', 'show', 'simulate', 'plan', 'replay', 'verify', 'bench')

EXIT_OK, EXIT_BAD_INPUT, EXIT_NO_PLAN = 0, 1, 2


def build_parser() -> argparse.ArgumentParser:
    """Create the argument parser with every sub-command registered."""
    parser = argparse.ArgumentParser(
        prog='rover-kinoplan',
        description='Kinodynamic planning for all-terrain wheeled rovers (two-level planner '
                    'with physics simulation).')
    parser.add_argument('--version', action='version', version=f'%(prog)s {__version__}')
    sub = parser.add_subparsers(dest='command', metavar='COMMAND')
    sub.required = True
    for name in COMMAND_MODULES:
        modname = f'rover_kinoplan.cli.{name}'
        try:
            mod = importlib.import_module(modname)
        except ModuleNotFoundError as exc:
            if exc.name == modname:   # sub-command not built yet (development only)
                continue
            raise
        mod.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line.

    :param argv: arguments without the program name (default: ``sys.argv[1:]``)
    :return: process exit code (0 ok, 1 bad input, 2 no plan found)
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except KinoplanError as exc:
        print(f'rover-kinoplan {args.command}: error: {exc.message}', file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f'rover-kinoplan {args.command}: interrupted', file=sys.stderr)
        return 130
