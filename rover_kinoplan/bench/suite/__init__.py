"""A benchmark suite beyond the six built-ins: 42 generated tasks in 9 families (issue 14).

Each family is a generator ``f(index) -> Task`` seeded from a fixed number, so a task is the
same array bit for bit on every run, and nothing large is kept in git.  Every feasible task
is feasible by construction (its generator docstring says how, and test/bench/test_suite.py
checks the property on the arrays); every infeasible one is provably so (the reason is in
:mod:`.infeasible`).  :meth:`Task.scenario` makes an ordinary
:class:`~rover_kinoplan.scenario.Scenario`; :mod:`.runner` plans and replays them
(``rover-kinoplan bench suite``).
"""

from __future__ import annotations

from rover_kinoplan.bench.suite.ground import low_friction, mu0_strips, sand, side_slopes
from rover_kinoplan.bench.suite.infeasible import infeasible
from rover_kinoplan.bench.suite.natural import boulders, craters, fractal
from rover_kinoplan.bench.suite.passages import passages
from rover_kinoplan.bench.suite.task import Task
from rover_kinoplan.errors import KinoplanError

#: family name → (generator, number of tasks), in the order the suite runs them
FAMILIES = {
    'craters': (craters, 4),
    'boulders': (boulders, 4),
    'low_friction': (low_friction, 4),
    'mu0_strips': (mu0_strips, 4),
    'side_slopes': (side_slopes, 4),
    'sand': (sand, 4),
    'passages': (passages, 4),
    'fractal': (fractal, 5),
    'infeasible': (infeasible, 9),
}


def task_ids(families=None) -> list[str]:
    """Ids of the tasks of some families (all by default), in suite order.

    :param families: family names, or None for all
    :return: ids ``FAMILY-NN``
    :raises KinoplanError: on an unknown family name (one line listing the known ones)
    """
    names = list(FAMILIES) if not families else list(families)
    for name in names:
        if name not in FAMILIES:
            raise KinoplanError(f'unknown family {name!r} (families: {", ".join(FAMILIES)})')
    return [f'{name}-{k:02d}' for name in names for k in range(FAMILIES[name][1])]


def make(task_id: str) -> Task:
    """Generate one task from its id.

    :param task_id: ``FAMILY-NN``
    :return: the task
    :raises KinoplanError: on an unknown id
    """
    family, _, num = task_id.rpartition('-')
    if family not in FAMILIES or not num.isdigit() or int(num) >= FAMILIES[family][1]:
        raise KinoplanError(f'unknown task {task_id!r}')
    return FAMILIES[family][0](int(num))


__all__ = ['FAMILIES', 'Task', 'make', 'task_ids']
