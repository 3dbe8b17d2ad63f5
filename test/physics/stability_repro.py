"""Reproduce the silent NaN of stiff chassis/contact parameters (docs/DESIGN.md §4 Integration).

Builds the default rover with one stiffness/damping parameter of ``PhysicsConfig`` at the top
of its declared range (and the values named in the issue), bypassing the stable-step check
(``build_model(..., check_step=False)``), settles it on flat ground (``init``) and drives it
3 s (``rollout(..., check=False)``: 1 s at rest, 2 s at 2 N·m per wheel); reports whether the
rigid-body state stayed finite and bounded, the estimate's step demand δt / h_lim of the
worst joint (:mod:`rover_kinoplan.config.stability`; h_lim the semi-implicit Euler limit,
ω·δt for an undamped spring is twice that) and whether the config check rejects it.
With ``--critical`` it also bisects the value at which each parameter diverges.

    NUMBA_CACHE_DIR=.numba_cache python -m test.physics.stability_repro [--critical]
"""

from __future__ import annotations

import argparse
import dataclasses
import math

import numpy as np

from rover_kinoplan.config import PhysicsConfig, RoverConfig
from rover_kinoplan.config.schema import fields_of
from rover_kinoplan.config.stability import check_stable_step, joint_estimates
from rover_kinoplan.errors import ConfigError, KinoplanError
from rover_kinoplan.physics import build_model, init, rollout
from rover_kinoplan.physics import layout as L
from rover_kinoplan.types import Pose2D
from test.physics.physics_helpers import incline

#: the stiffness / damping parameters of PhysicsConfig
SPRING_PARAMS = tuple(f.name for f in fields_of(PhysicsConfig)
                      if 'stiffness' in f.name or 'damping' in f.name)

#: the values named in the issue, one at a time and together
ISSUE_CASES = ({'roll_stiffness': 1.5e5}, {'pitch_stiffness': 1e5},
               {'pivot_stiffness_v': 2e5},
               {'roll_stiffness': 1.5e5, 'pitch_stiffness': 1e5, 'pivot_stiffness_v': 2e5})


def top_of_range(name: str) -> float:
    """The upper bound of a PhysicsConfig field."""
    return {f.name: f.metadata['hi'] for f in fields_of(PhysicsConfig)}[name]


def physics_with(overrides: dict, dt: float = 1e-3) -> PhysicsConfig:
    """The default physics with ``overrides`` at step ``dt`` (10 ms control tick)."""
    return dataclasses.replace(PhysicsConfig(), dt=dt, control_dt=0.01, **overrides)


def simulate(physics: PhysicsConfig, packed=None, *, seconds: float = 3.0,
             torque: float = 2.0):
    """Settle and drive the default rover; the stable-step check is bypassed.

    :return: (finite and bounded, the rollout, the final state)
    """
    model = build_model(RoverConfig(), physics, check_step=False)
    packed = packed if packed is not None else incline(0.0)
    try:
        state = init(model, packed, Pose2D(4.0, 4.0, 0.0))
    except KinoplanError:
        return False, None, None        # the settling diverged (init reports it)
    ticks = int(round(seconds / physics.control_dt))
    u = np.zeros((ticks, model.n_wheels))
    u[ticks // 3:] = torque
    r = rollout(model, packed, state, u, check=False, stop=False)
    body = state.xs[L.S_BODY:L.S_AXLE + L.RB * model.n_axles]
    v = state.xs[L.S_BODY + L.RB_V:L.S_BODY + L.RB_V + 3]
    ok = bool(np.all(np.isfinite(body))) and float(np.max(np.abs(v))) < 10.0
    return ok, r, state


def demand(physics: PhysicsConfig):
    """The worst joint estimate: (δt / h_lim, joint name)."""
    e = max(joint_estimates(RoverConfig(), physics), key=lambda e: e.dt / e.dt_limit)
    return e.dt / e.dt_limit, e.joint


def rejected(physics: PhysicsConfig) -> bool:
    """True when the stable-step check rejects ``physics`` with the default rover."""
    try:
        check_stable_step(RoverConfig(), physics)
    except ConfigError:
        return True
    return False


def largest_accepted(name: str, physics: PhysicsConfig) -> float:
    """Largest value of ``name`` (at most its declared top) that the check accepts."""
    lo, hi = getattr(physics, name), top_of_range(name)
    if not rejected(dataclasses.replace(physics, **{name: hi})):
        return hi
    lo = max(lo, 1e-9)
    for _ in range(60):
        mid = math.sqrt(lo * hi)
        if rejected(dataclasses.replace(physics, **{name: mid})):
            hi = mid
        else:
            lo = mid
    return lo


def edge_config(physics: PhysicsConfig | None = None) -> PhysicsConfig:
    """Every stiffness, then every damping, raised in turn to the largest value the check
    accepts with the others: a worst case of the accepted combinations."""
    ph = physics or PhysicsConfig()
    for name in sorted(SPRING_PARAMS, key=lambda n: 'damping' in n):
        ph = dataclasses.replace(ph, **{name: largest_accepted(name, ph)})
    return ph


def critical(name: str, packed, dt: float = 1e-3) -> float | None:
    """Bisect the value of ``name`` at which the simulation diverges (None: never)."""
    lo, hi = max(getattr(PhysicsConfig(), name), 1.0), top_of_range(name)
    if simulate(physics_with({name: hi}, dt), packed)[0]:
        return None
    for _ in range(12):
        mid = math.sqrt(lo * hi)
        if simulate(physics_with({name: mid}, dt), packed)[0]:
            lo = mid
        else:
            hi = mid
    return hi


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--dt', type=float, default=1e-3)
    ap.add_argument('--critical', action='store_true', help='bisect each divergence value')
    args = ap.parse_args(argv)
    packed = incline(0.0)
    cases = [{name: top_of_range(name)} for name in SPRING_PARAMS] + list(ISSUE_CASES)
    print(f'dt = {args.dt} s, default rover, flat ground (incline(0), 0.05 m grid)')
    print(f'| {"case":56s} | blows up | dt/h_lim | rejected | worst joint |')
    print('|---|---|---|---|---|')
    for ov in cases:
        ph = physics_with(ov, args.dt)
        ok = simulate(ph, packed)[0]
        q, joint = demand(ph)
        label = ', '.join(f'{k} = {v:g}' for k, v in ov.items())
        print(f'| {label:56s} | {"no" if ok else "YES":8s} | {q:8.3f} | '
              f'{"yes" if rejected(ph) else "no":8s} | {joint} |', flush=True)
    edge = edge_config(physics_with({}, args.dt))
    ok = simulate(edge, packed)[0]
    print(f'every parameter at its largest accepted value together: blows up '
          f'{"no" if ok else "YES"}')
    if args.critical:
        print('| parameter | diverges at | estimate dt/h_lim there |')
        print('|---|---|---|')
        for name in SPRING_PARAMS:
            c = critical(name, packed, args.dt)
            q = demand(physics_with({name: c}, args.dt))[0] if c else math.nan
            print(f'| {name} | {"never (top of range finite)" if c is None else f"{c:.4g}"} '
                  f'| {q:.3f} |', flush=True)


if __name__ == '__main__':
    main()
