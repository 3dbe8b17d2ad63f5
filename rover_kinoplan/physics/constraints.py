"""Constraint evaluation of DESIGN §5 from Python: :func:`check` and :class:`Violation`.

The compiled evaluation itself is :func:`.constraints_kernel.eval_constraints`, called after
every step by the rollout kernel; this module wraps it for one-off checks and names the codes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rover_kinoplan.errors import KinoplanError
from rover_kinoplan.physics.constraints_kernel import check_state
from rover_kinoplan.physics.layout import N_VIOLATIONS, VIOLATION_NAMES

NAMES = VIOLATION_NAMES


@dataclass(frozen=True)
class Violation:
    """The first violation of one constraint.

    :param name: constraint name (one of :data:`NAMES`)
    :param t: simulated time of the violating step [s]
    :param value: measured value (units of the constraint: m, rad, s, m/s, rad/s or N·m)
    :param limit: the bound it exceeded
    """

    name: str
    t: float
    value: float
    limit: float

    def as_dict(self) -> dict:
        """JSON-ready dict."""
        return {'name': self.name, 't': self.t, 'value': self.value, 'limit': self.limit}

    def __str__(self) -> str:
        return f'{self.name} violated at t={self.t:.3f} s: value {self.value:.4g}, ' \
               f'limit {self.limit:.4g}'


def violations_from(viol: np.ndarray) -> dict[str, Violation]:
    """``{name: Violation}`` of the constraints with a recorded first violation."""
    return {NAMES[c]: Violation(NAMES[c], float(viol[c, 0]), float(viol[c, 1]),
                                float(viol[c, 2]))
            for c in range(N_VIOLATIONS) if viol[c, 0] >= 0.0}


def first_violation(viol: np.ndarray) -> Violation | None:
    """The earliest recorded violation (ties: evaluation order), or None."""
    found = violations_from(viol)
    if not found:
        return None
    return min(found.values(), key=lambda v: (v.t, NAMES.index(v.name)))


def check(model, terrain_arrays, state, torques) -> Violation | None:
    """Evaluate every constraint on ``state`` with wheel torques ``torques``.

    The contact grace counters of the state are read, not advanced.

    :param model: :class:`~.model.RoverModel`
    :param terrain_arrays: :class:`~.world.TerrainArrays`
    :param state: :class:`~.state.RoverState`
    :param torques: (2·n_a,) wheel torques [N·m]
    :return: the first violated constraint in evaluation order, or None
    """
    u = np.ascontiguousarray(torques, dtype=np.float64).reshape(-1)
    if u.shape != (model.n_wheels,):
        raise KinoplanError(f'torques: expected {model.n_wheels} values, got {u.size}')
    ta = terrain_arrays
    viol = np.zeros((N_VIOLATIONS, 3))
    xi = state.xi.copy()
    code = check_state(model.P, ta.tp, ta.sph, ta.sphi, ta.obs, ta.obs_fine, state.xs, xi, u,
                       viol)
    if code < 0:
        return None
    return Violation(NAMES[code], float(viol[code, 0]), float(viol[code, 1]),
                     float(viol[code, 2]))
