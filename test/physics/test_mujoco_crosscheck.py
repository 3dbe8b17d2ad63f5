"""Our physics against the MuJoCo twin (test/physics/twin_cases.py): final distance and
final speed within 5 % of MuJoCo's, on planar grids of 0.05 m and 0.1 m.

The twin is validated against the closed forms in test/bench/test_mujoco_twin.py. With
PHYSICS_PLOTS=1 each case saves docs/physics/mujoco_<case>_<res>.png.
"""

import pytest

from test.physics import twin_cases as tc
from test.physics.physics_helpers import plot_dir

REL = 0.05


@pytest.mark.parametrize('res', [0.05, 0.1])
@pytest.mark.parametrize('name', list(tc.CASES))
def test_ours_matches_mujoco(model, name, res):
    ours = tc.run_ours(name, res, model)
    twin = tc.run_twin(name)
    a = tc.closed_form(name)
    T = tc.CASES[name][3]
    assert ours['steps'] == twin['steps']
    xo, xm, vo, vm = ours['x'][-1], twin['x'][-1], ours['speed'][-1], twin['speed'][-1]
    print(f'crosscheck {name} grid {res:g} m, {T:g} s: distance ours {xo:.4f} m vs MuJoCo '
          f'{xm:.4f} m ({100 * (xo / xm - 1):+.2f} %), speed ours {vo:.4f} vs MuJoCo '
          f'{vm:.4f} m/s ({100 * (vo / vm - 1):+.2f} %); closed form {a * T * T / 2:.4f} m, '
          f'{a * T:.4f} m/s')
    d = plot_dir()
    if d is not None:
        tc.plot(name, res, ours, twin, d / f'mujoco_{name}_{res:g}.png')
    assert xo == pytest.approx(xm, rel=REL)
    assert vo == pytest.approx(vm, rel=REL)
