"""One benchmark task: the arrays and poses of an ordinary scenario, and how it was made.

A :class:`Task` holds what a scenario file would hold (elevation, region labels and classes,
obstacles, parameter overrides, start, goal) plus what the generator knows about it: whether
it is feasible by construction and why, and, for feasible tasks, the route along which the
construction kept a corridor clear (the tests check that property on the arrays).
:meth:`Task.scenario` builds the terrain exactly as :func:`~rover_kinoplan.scenario.load_scenario`
would from the same file, and :meth:`Task.write` writes that file (YAML + ``.npy``), so
``rover-kinoplan plan DIR/ID.yaml`` runs the task.
"""

from __future__ import annotations

import pathlib
from dataclasses import dataclass, field

import numpy as np
import yaml

from rover_kinoplan.types import Pose2D

#: friction of label 0 (the ordinary ground), as in the built-in scenarios
DEFAULT_GROUND = {'mu_static': 0.8, 'mu_kinetic': 0.6}


@dataclass(frozen=True, eq=False)
class Task:
    """A generated planning task.

    :param id: unique name, ``FAMILY-NN``
    :param family: generator family (see :data:`rover_kinoplan.bench.suite.FAMILIES`)
    :param feasible: True when a feasible trajectory exists by construction, False when none
        exists (provably)
    :param reason: one sentence: how the construction makes it feasible, or why it is not
    :param elevation: heights (ny, nx) [m], sample [0, 0] at the world origin
    :param resolution: grid spacing [m]
    :param labels: region labels (ny, nx) uint8; 0 = :data:`DEFAULT_GROUND`
    :param classes: ``{label: region class mapping}`` as in a scenario file
    :param obstacles: obstacle mappings as in a scenario file
    :param start: start pose
    :param goal: goal pose
    :param route: construction route, array (k, 2) of (x, y) [m] from start to goal (empty
        (0, 2) for infeasible tasks)
    :param half_width: half width of the corridor kept along ``route`` [m]
    :param max_route_slope_deg: steepest terrain slope the construction allows inside the
        corridor [deg]
    :param planner: ``planner:`` overrides (never the budget: the suite sets that)
    :param physics: ``physics:`` overrides
    """

    id: str
    family: str
    feasible: bool
    reason: str
    elevation: np.ndarray
    resolution: float
    labels: np.ndarray
    classes: dict
    obstacles: tuple
    start: Pose2D
    goal: Pose2D
    route: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    half_width: float = 0.0
    max_route_slope_deg: float = 90.0
    planner: dict = field(default_factory=dict)
    physics: dict = field(default_factory=dict)

    @property
    def shape(self) -> tuple[int, int]:
        """Grid shape (ny, nx)."""
        return tuple(self.elevation.shape)

    def sections(self, extra_planner: dict | None = None) -> dict:
        """Configuration sections of the task (``rover``/``planner``/``physics``/``terrain``).

        :param extra_planner: planner keys added on top (e.g. ``threads``)
        """
        planner = dict(self.planner, **(extra_planner or {}))
        out = {'terrain': {}}
        if planner:
            out['planner'] = planner
        if self.physics:
            out['physics'] = dict(self.physics)
        return out

    def scenario(self, extra_planner: dict | None = None):
        """The task as a :class:`~rover_kinoplan.scenario.Scenario` (terrain built here).

        :param extra_planner: planner keys added on top of the task's own
        :return: the scenario
        """
        from rover_kinoplan.config import KinoplanConfig
        from rover_kinoplan.scenario import Scenario
        from rover_kinoplan.terrain import build_terrain

        config = KinoplanConfig.from_dict(self.sections(extra_planner))
        terrain = build_terrain(self.elevation, self.resolution, (0.0, 0.0),
                                labels=self.labels, classes=self.classes,
                                default=dict(DEFAULT_GROUND), obstacles=list(self.obstacles),
                                config=config.terrain)
        return Scenario(self.id, self.reason, terrain, config, self.start, self.goal,
                        pathlib.Path(f'{self.id}.yaml'))

    def write(self, out: pathlib.Path) -> pathlib.Path:
        """Write the task as a scenario file ``out/ID.yaml`` with its two ``.npy`` arrays.

        :param out: target directory (created)
        :return: path of the YAML file
        """
        out = pathlib.Path(out)
        out.mkdir(parents=True, exist_ok=True)
        np.save(out / f'{self.id}_elevation.npy', self.elevation.astype(np.float64))
        np.save(out / f'{self.id}_regions.npy', self.labels.astype(np.uint8))
        doc = {'version': 1, 'name': self.id,
               'description': f'{"feasible" if self.feasible else "infeasible"}: {self.reason}',
               'terrain': {'elevation': f'{self.id}_elevation.npy',
                           'resolution': float(self.resolution), 'origin': [0.0, 0.0],
                           'regions': {'labels': f'{self.id}_regions.npy',
                                       'default': dict(DEFAULT_GROUND),
                                       'classes': {int(k): v for k, v in self.classes.items()}}}}
        if self.obstacles:
            doc['obstacles'] = [dict(o) for o in self.obstacles]
        for key, val in self.sections().items():
            if key != 'terrain':
                doc[key] = val
        doc['start'], doc['goal'] = (p.as_dict() for p in (self.start, self.goal))
        path = out / f'{self.id}.yaml'
        path.write_text('# Written by `rover-kinoplan bench suite --write`; regenerated from '
                        'a fixed seed by rover_kinoplan.bench.suite.\n'
                        + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None,
                                         width=100))
        return path
