"""The start of every replay: the scenario's model at a scaled physics step, settled at rest.

Open-loop, closed-loop and windowed replays all start from the same state the planner started
from: the rover settled at the scenario's start pose (``physics.init``), on the scenario's
terrain, with the physics step ``physics.dt × dt_scale``.
"""

from __future__ import annotations

import dataclasses
import math

from rover_kinoplan import physics
from rover_kinoplan.errors import KinoplanError


def replay_model(scenario, dt_scale: float = 1.0):
    """The scenario's rover model with the physics step ``physics.dt × dt_scale``.

    :param scenario: the scenario the trajectory was planned in
    :param dt_scale: physics step multiplier K, > 0, such that the tick is a whole number of
        steps
    :return: the ``RoverModel``
    :raises KinoplanError: on a bad ``dt_scale``
    """
    if not (math.isfinite(dt_scale) and dt_scale > 0.0):
        raise KinoplanError(f'--dt-scale must be positive, got {dt_scale!r}')
    cfg = scenario.config
    ph = dataclasses.replace(cfg.physics, dt=cfg.physics.dt * dt_scale)
    try:
        ph.validate()
    except KinoplanError as exc:
        raise KinoplanError(f'--dt-scale {dt_scale:g}: {exc.message}') from None
    return physics.build_model(cfg.rover, ph)


def settled_start(scenario, dt_scale: float = 1.0) -> tuple:
    """Model, packed terrain and settled start state for a replay at ``physics.dt × dt_scale``.

    :param scenario: the scenario the trajectory was planned in
    :param dt_scale: physics step multiplier K (see :func:`replay_model`)
    :return: (``RoverModel``, ``PackedTerrain``, ``RoverState``)
    :raises KinoplanError: on a bad ``dt_scale``
    """
    model = replay_model(scenario, dt_scale)
    packed = physics.pack_terrain(scenario.terrain, model.rover.wheel_radius)
    return model, packed, physics.init(model, packed, scenario.start)
