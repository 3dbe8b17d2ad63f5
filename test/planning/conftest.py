"""Small terrains and scenarios for the planner tests (kept tiny for the test budget)."""

import numpy as np
import pytest
import yaml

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


@pytest.fixture(scope='session')
def tiny_scenario(tmp_path_factory):
    """A 9 m × 6 m flat scenario file: straight 3 m drive."""
    d = tmp_path_factory.mktemp('scn')
    np.save(d / 'elev.npy', np.zeros((60, 90)))
    spec = {'version': 1, 'name': 'tiny_flat',
            'terrain': {'elevation': 'elev.npy', 'resolution': 0.1, 'origin': [0.0, 0.0]},
            'start': {'x': 2.0, 'y': 3.0, 'theta': 0.0},
            'goal': {'x': 5.0, 'y': 3.0, 'theta': 0.0}}
    p = d / 'tiny_flat.yaml'
    p.write_text(yaml.safe_dump(spec))
    return p


@pytest.fixture(scope='session', autouse=True)
def compiled_planner():
    """Compile (or load) the planner kernels once, before any test with a time limit: a cold
    numba cache (a fresh clone, or any edit of a compiled module) would otherwise spend the
    first planning test's time limit on compiling."""
    from rover_kinoplan.planning.warmup import warm_up
    warm_up()
