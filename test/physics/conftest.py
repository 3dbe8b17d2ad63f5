"""Shared terrains and models for the physics tests (all built with ``build_terrain``)."""

import math

import numpy as np
import pytest

from rover_kinoplan.config import PhysicsConfig, RoverConfig
from rover_kinoplan.physics import build_model, pack_terrain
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


@pytest.fixture(scope='session')
def model():
    """Default rover, default physics."""
    return build_model(RoverConfig(), PhysicsConfig())


@pytest.fixture(scope='session')
def flat():
    """Flat high-friction sticky ground, 8 m x 8 m."""
    return incline(0.0, mu_s=1.0, mu_k=0.9)
