"""The per-step kernels are compiled without numba's reference counting (``_nrt=False``).

With it, every array handed to an inlined helper costs a pair of atomic updates and a step
runs about twice as slowly (see :mod:`rover_kinoplan.physics.timestep`).  The speed itself is
measured by ``rover-kinoplan bench physics``; this guards the option, and that the kernels
still compile and step with it."""

import numpy as np
import pytest

from rover_kinoplan.physics import init, pack_terrain
from rover_kinoplan.physics.constraints import eval_constraints, slip_accumulate
from rover_kinoplan.physics.timestep import step_core, step_kernel
from rover_kinoplan.terrain import build_terrain
from rover_kinoplan.types import Pose2D


@pytest.mark.parametrize('kernel', [step_core, eval_constraints, slip_accumulate],
                         ids=lambda k: k.__name__)
def test_per_step_kernels_skip_reference_counting(kernel):
    assert kernel.targetoptions.get('_nrt') is False


def test_a_step_without_reference_counting_still_steps(model):
    packed = pack_terrain(build_terrain(np.zeros((41, 41)), 0.1))
    s = init(model, packed, Pose2D(2.0, 2.0, 0.0), settle_time=0.01)
    t0 = s.t
    step_kernel(model.P, packed.arrays, s.xs, s.xi, np.full(model.n_wheels, 5.0))
    assert s.t == pytest.approx(t0 + model.physics.dt)
