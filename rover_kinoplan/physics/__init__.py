"""Physics core (docs/DESIGN.md §4): hybrid rover model on the terrain surface, compiled.

Static model separate from the per-step state: :func:`build_model` → :class:`RoverModel`,
:func:`pack_terrain` → :class:`PackedTerrain`, :func:`init` → :class:`RoverState`, then
:func:`step` / :func:`rollout`.  One module per effect: :mod:`.rigid` (rigid bodies),
:mod:`.chassis` (passive joints), :mod:`.contact` (wheel contact + Coulomb friction),
:mod:`.obstacle_contact` (wheels and body against
obstacles), :mod:`.constraints`; the compiled step is :mod:`.timestep` (argument conventions
documented there) and the control tick every simulation runs is :mod:`.tick`.
"""

from rover_kinoplan.physics.api import (Rollout, init, place, rebase, rollout, step,
                                        zero_velocities)
from rover_kinoplan.physics.constraints import Violation, check
from rover_kinoplan.physics.model import RoverModel, build_model
from rover_kinoplan.physics.state import RoverState
from rover_kinoplan.physics.world import KernelTerrain, PackedTerrain, pack_terrain

__all__ = ['build_model', 'RoverModel', 'pack_terrain', 'PackedTerrain', 'KernelTerrain',
           'init', 'place',
           'step', 'rollout', 'Rollout', 'RoverState', 'Violation', 'check',
           'zero_velocities', 'rebase']
