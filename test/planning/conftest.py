"""Small terrains and scenarios for the planner tests (kept tiny for the test budget)."""

import numpy as np
import pytest

from rover_kinoplan.config import KinoplanConfig
from rover_kinoplan.terrain import build_terrain


def flat(nx=90, ny=60, obstacles=()):
    """A flat rigid terrain, 0.1 m grid, nx × ny samples."""
    return build_terrain(np.zeros((ny, nx)), 0.1, obstacles=list(obstacles))


@pytest.fixture(scope='session')
def flat_terrain():
    return flat()


@pytest.fixture(scope='session')
def config():
    return KinoplanConfig()
