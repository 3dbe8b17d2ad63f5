"""Physics test set-up: the shared model and flat terrain fixtures."""

import pytest

from rover_kinoplan.config import PhysicsConfig, RoverConfig
from rover_kinoplan.physics import build_model
from test.physics.physics_helpers import incline


@pytest.fixture(scope='session')
def model():
    """Default rover, default physics."""
    return build_model(RoverConfig(), PhysicsConfig())


@pytest.fixture(scope='session')
def flat():
    """Flat high-friction sticky ground, 8 m x 8 m, 0.025 m grid (sphere envelope gap 0.6 mm)."""
    return incline(0.0, mu_s=1.0, mu_k=0.9, res=0.025)
