"""Physics core (DESIGN §4): hybrid rover model on the sphere terrain, compiled.

Static model separate from the per-step state: :func:`build_model` → :class:`RoverModel`,
:func:`pack_terrain` → :class:`TerrainArrays`, :func:`init` → :class:`RoverState`, then
:func:`step` / :func:`rollout`.  One module per effect: :mod:`.rigid` (rigid bodies),
:mod:`.chassis` (passive joints), :mod:`.contact` (wheel contact + Coulomb friction),
:mod:`.soil` (deformable particles), :mod:`.obstacles`, :mod:`.constraints_kernel`; the
compiled step/rollout kernels are in :mod:`.kernels` (signatures documented there).
"""

from rover_kinoplan.physics.api import (Rollout, init, place, rebase, rollout, step,
                                        zero_velocities)
from rover_kinoplan.physics.constraints import Violation, check
from rover_kinoplan.physics.model import RoverModel, build_model
from rover_kinoplan.physics.state import RoverState
from rover_kinoplan.physics.world import TerrainArrays, pack_terrain

__all__ = ['build_model', 'RoverModel', 'pack_terrain', 'TerrainArrays', 'init', 'place',
           'step', 'rollout', 'Rollout', 'RoverState', 'Violation', 'check',
           'zero_velocities', 'rebase']
