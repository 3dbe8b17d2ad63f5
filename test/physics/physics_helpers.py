"""Helpers of the physics tests: terrains built with ``build_terrain``, plot folder, statics,
and the bit-for-bit comparisons of the exact shortcuts (pruning, sphere bounds)."""

import dataclasses
import math

import numpy as np

from rover_kinoplan.physics import init, pack_terrain, rollout
from rover_kinoplan.physics import layout as L
from rover_kinoplan.physics.rigid import rotation_matrix, set_quat_from_euler
from rover_kinoplan.terrain import build_terrain

G = 9.81


def with_arrays(packed, **arrays):
    """The packed terrain with some kernel arrays replaced (e.g. ``tp=...``).

    :param packed: :class:`~rover_kinoplan.physics.PackedTerrain`
    :return: a new packed terrain on the same terrain
    """
    return dataclasses.replace(packed, arrays=packed.arrays._replace(**arrays))


def incline(angle_deg, *, cross=False, size=(8.0, 8.0), res=0.05, mu_s=0.8, mu_k=None,
            sticky=True, deformable=None):
    """Planar incline z = tan(α)·x (or ·y for a cross slope) with one region class.

    :return: packed terrain arrays (``.terrain`` holds the Terrain)
    """
    nx, ny = int(size[0] / res) + 1, int(size[1] / res) + 1
    x = np.arange(nx) * res
    y = np.arange(ny) * res
    t = math.tan(math.radians(angle_deg))
    el = np.tile((y * t)[:, None], (1, nx)) if cross else np.tile(x * t, (ny, 1))
    cls = {'name': 'ground', 'mu_static': mu_s, 'mu_kinetic': mu_s if mu_k is None else mu_k,
           'sticky': sticky}
    if deformable is not None:
        cls['deformable'] = deformable
    ter = build_terrain(el, res, labels=np.ones((ny, nx), dtype=np.int32), classes={1: cls})
    return pack_terrain(ter)


def plot_dir():
    """docs/physics when PHYSICS_PLOTS=1 is set (the tests then save their figures), else None."""
    import os
    import pathlib
    if os.environ.get('PHYSICS_PLOTS') != '1':
        return None
    d = pathlib.Path(__file__).resolve().parents[2] / 'docs' / 'physics'
    d.mkdir(parents=True, exist_ok=True)
    return d


def com_height(model):
    """Height h_G of the rover's centre of mass above flat ground at the design attitude [m].

    Axle centres are R above the ground, the body centre R − axle_z above it.
    """
    rv = model.rover
    R = rv.wheel_radius
    zb = R - model.axle_z
    return (rv.body_mass * zb + rv.n_axles * rv.axle_mass * R) / rv.total_mass


def drive_both(model, packed, ref, u, start):
    """Drive torques ``u`` (ticks, n_w) from ``start`` on two packings of one terrain and
    assert that logs, final states and violations are the same bit for bit.

    :return: (final state, rollout) on ``packed``
    """
    runs = []
    for arrays in (packed, ref):
        s = init(model, arrays, start)
        runs.append((s, rollout(model, arrays, s, u, stop=False)))
    (sa, ra), (sb, rb) = runs
    assert np.array_equal(ra.log, rb.log)
    assert np.array_equal(sa.xs, sb.xs) and np.array_equal(sa.xi, sb.xi)
    assert {k: v.as_dict() for k, v in ra.violations.items()} == \
        {k: v.as_dict() for k, v in rb.violations.items()}
    return sa, ra


def random_body_states(model, packed, n, seed, lo, hi):
    """Body states over ``packed`` for clearance tests: positions uniform in the box ``lo``..``hi``
    (x, y) [m], heights from 0.1 m into the ground to 0.4 m above it, random yaw, roll and
    pitch within ±0.3 rad.

    :return: generator of (xs — the same array, overwritten each time —, body rotation (3, 3))
    """
    rng = np.random.default_rng(seed)
    half_z = model.P[L.P_BOX_HZ]
    grid = packed.terrain.grid
    xs = np.zeros(model.sizes['xs'])
    for _ in range(n):
        x, y = rng.uniform(lo, hi)
        h = grid.height(x, y)
        z = (float(h) if math.isfinite(h) else 2.0) + half_z + rng.uniform(-0.1, 0.4)
        xs[L.S_BODY:L.S_BODY + 3] = (x, y, z)
        set_quat_from_euler(xs, L.S_BODY, rng.uniform(-math.pi, math.pi),
                            *rng.uniform(-0.3, 0.3, 2))
        yield xs, rotation_matrix(xs[L.S_BODY + 3:L.S_BODY + 7])
