"""Helpers of the physics tests: terrains built with ``build_terrain``, plot folder, statics."""

import math

import numpy as np

from rover_kinoplan.physics import pack_terrain
from rover_kinoplan.terrain import build_terrain

G = 9.81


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
