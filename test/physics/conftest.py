"""Physics test set-up: helper module on sys.path, shared model and flat terrain fixtures."""

import pathlib
import sys

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

from physics_helpers import incline  # noqa: E402
from rover_kinoplan.config import PhysicsConfig, RoverConfig  # noqa: E402
from rover_kinoplan.physics import build_model  # noqa: E402


@pytest.fixture(scope='session')
def model():
    """Default rover, default physics."""
    return build_model(RoverConfig(), PhysicsConfig())


@pytest.fixture(scope='session')
def flat():
    """Flat high-friction sticky ground, 8 m x 8 m, 0.025 m grid (sphere envelope gap 0.6 mm)."""
    return incline(0.0, mu_s=1.0, mu_k=0.9, res=0.025)
