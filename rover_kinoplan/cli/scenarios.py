"""``rover-kinoplan scenarios``: list the built-in scenarios, one line each."""

from __future__ import annotations

import argparse

from rover_kinoplan.scenario import builtin_names, describe


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``scenarios`` sub-command."""
    p = sub.add_parser('scenarios', help='list the built-in scenarios',
                       description='One line per built-in scenario: name, size, description.')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print ``name  size  description`` for every built-in."""
    names = builtin_names()
    width = max((len(n) for n in names), default=0)
    for name in names:
        d = describe(name)
        sx, sy = d['size_m']
        ny, nx = d['shape']
        print(f'{name:<{width}}  {sx:g} x {sy:g} m ({nx} x {ny} @ {d["resolution"]:g} m)  '
              f'{d["description"]}')
    return 0
