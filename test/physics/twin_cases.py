"""The MuJoCo cross-check cases, run with our physics and with the twin
(rover_kinoplan/bench/mujoco_twin.py), plus the closed forms and the figures.

Cases (default rover, planar ground z = tan(α)·x from :func:`physics_helpers.incline`, uphill
+x; the twin's plane is tilted by the same α through gravity):

| case | α | μ (ours: μ_s = μ_k) | wheels | seconds |
|---|---|---|---|---|
| ``flat`` | 0° | 0.8 | u = 2 N·m each | 5 |
| ``climb`` | 10° | 0.8 | u = 7 N·m each | 5 |
| ``slide`` | 25° | 0.3 | braked | 2 |

Both simulators start settled at rest (ours: :func:`rover_kinoplan.physics.init`, the twin:
:func:`~rover_kinoplan.bench.mujoco_twin.build_twin`). Series per control tick: ``t`` [s],
``x`` = displacement of C_A (body box centre) along the slope since the start [m] (ours:
Δx_world / cos α), ``speed`` = C_A speed along the slope [m/s] (ours: the log's ``v``, along
the body x axis); negative downhill.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from rover_kinoplan.config import PhysicsConfig, RoverConfig
from rover_kinoplan.physics import build_model, init, rollout
from rover_kinoplan.types import Pose2D
from test.physics.physics_helpers import incline

#: name -> (incline [deg], mu, torque per wheel [N·m], seconds, braked)
CASES = {'flat': (0.0, 0.8, 2.0, 5.0, False),
         'climb': (10.0, 0.8, 7.0, 5.0, False),
         'slide': (25.0, 0.3, 0.0, 2.0, True)}
#: our terrain per case: (size x, size y) [m] and the start (x, y) [m]; room for the run
#: (and, for the slide, the ~1.7 m it slides while settling braked for 1.5 s)
_GROUND = {'flat': ((10.5, 3.0), (1.5, 1.5)),
           'climb': ((8.5, 3.0), (1.5, 1.5)),
           'slide': ((10.0, 3.0), (8.5, 1.5))}
TITLES = {'flat': 'flat drive, u = 2 N·m per wheel',
          'climb': '10° climb, u = 7 N·m per wheel',
          'slide': 'braked slide, μ = 0.3 on 25°'}


def closed_form(name: str, rover: RoverConfig | None = None,
                physics: PhysicsConfig | None = None) -> float:
    """Acceleration along the slope [m/s²] of the rigid rover: rolling without slip,
    a = (2 n_a u / R − M g sin α) / (M + 2 n_a I_y / R²), or braked Coulomb sliding,
    a = −g (sin α − μ cos α)."""
    rv = rover or RoverConfig()
    g = (physics or PhysicsConfig()).gravity
    alpha, mu, u, _, braked = CASES[name]
    a = math.radians(alpha)
    if braked:
        return -g * (math.sin(a) - mu * math.cos(a))
    nw, R, M = 2 * rv.n_axles, rv.wheel_radius, rv.total_mass
    return (nw * u / R - M * g * math.sin(a)) / (M + nw * rv.wheel_inertia / R ** 2)


def run_ours(name: str, res: float, model=None) -> dict:
    """The case with our physics on a planar grid of resolution ``res`` [m].

    :return: dict ``t``, ``x``, ``speed`` (per tick plus the start), ``steps``
    """
    model = model or build_model()
    alpha, mu, u, seconds, braked = CASES[name]
    size, (x0, y0) = _GROUND[name]
    packed = incline(alpha, size=size, res=res, mu_s=mu, mu_k=mu)
    s = init(model, packed, Pose2D(x0, y0, 0.0))
    ticks = int(round(seconds / model.physics.control_dt))
    U = np.full((ticks, model.n_wheels), 0.0 if braked else u)
    r = rollout(model, packed, s, U, check=False, stop=False, brake=braked)
    log = r.log
    return {'t': log[:, 0], 'x': (log[:, 1] - log[0, 1]) / math.cos(math.radians(alpha)),
            'speed': log[:, 7], 'steps': ticks * model.steps_per_tick}


@functools.lru_cache(maxsize=None)
def _twin(name: str):
    from rover_kinoplan.bench import mujoco_twin as tw
    alpha, mu, u, seconds, braked = CASES[name]
    model, data = tw.build_twin(incline_deg=alpha, mu=mu)
    return tw.simulate(model, data, u, seconds, braked=braked)


def run_twin(name: str) -> dict:
    """The case with the MuJoCo twin (computed once per process; the grid does not matter).

    :return: dict ``t``, ``x``, ``speed``, ``steps`` (copies)
    """
    r = _twin(name)
    return {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in r.items()}


def plot(name: str, res: float, ours: dict, twin: dict, path) -> None:
    """Speed and distance vs time: ours, MuJoCo and the closed form, saved to ``path``."""
    import matplotlib.pyplot as plt
    a = closed_form(name)
    fig, (ax_v, ax_x) = plt.subplots(1, 2, figsize=(10, 3.8))
    t = twin['t']
    for ax, key, cf, label in ((ax_v, 'speed', a * t, 'speed along the slope [m/s]'),
                               (ax_x, 'x', 0.5 * a * t * t, 'distance along the slope [m]')):
        ax.plot(ours['t'], ours[key], label=f'ours (grid {res:g} m)')
        ax.plot(t, twin[key], '--', label='MuJoCo twin')
        ax.plot(t, cf, 'k:', lw=1.0, label='closed form (rigid)')
        ax.set_xlabel('t [s]')
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f'{TITLES[name]}: ours vs MuJoCo (grid {res:g} m)')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
