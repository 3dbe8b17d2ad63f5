"""The MuJoCo twin (rover_kinoplan/bench/mujoco_twin.py) against closed forms.

It is the reference of test/physics/test_mujoco_crosscheck.py, so it is validated on its
own first: rigid rover, rolling without slip (I_y θ̈ = u − R f per wheel, a = R θ̈) or braked
Coulomb sliding. Tolerances: 3 % on accelerations, speeds and distances; < 1 mm of creep.
"""

import math
import sys

import numpy as np
import pytest

from rover_kinoplan.bench import mujoco_twin as tw
from rover_kinoplan.config import PhysicsConfig, RoverConfig
from rover_kinoplan.errors import KinoplanError

G = PhysicsConfig().gravity


def _closed_form(u, incline_deg, *, braked=False, mu=0.0, rover=None):
    """Acceleration along +x (uphill) [m/s²] of the rigid rover."""
    rv = rover or RoverConfig()
    a = math.radians(incline_deg)
    if braked:
        return -G * (math.sin(a) - mu * math.cos(a))
    nw, R, M = 2 * rv.n_axles, rv.wheel_radius, rv.total_mass
    return (nw * u / R - M * G * math.sin(a)) / (M + nw * rv.wheel_inertia / R ** 2)


def _fit(r):
    return float(np.polyfit(r['t'], r['speed'], 1)[0])


def _check(name, r, a, T, rel=0.03):
    v, x, af = r['speed'][-1], r['x'][-1], _fit(r)
    print(f'twin {name}: a_fit = {af:.4f} vs {a:.4f} m/s^2 ({100 * (af / a - 1):+.2f} %), '
          f'v({T:g} s) = {v:.4f} vs {a * T:.4f} m/s ({100 * (v / (a * T) - 1):+.2f} %), '
          f'x = {x:.4f} vs {a * T * T / 2:.4f} m ({100 * (x / (a * T * T / 2) - 1):+.2f} %), '
          f'{r["steps"]} steps')
    assert r['steps'] == round(T / PhysicsConfig().dt)
    assert af == pytest.approx(a, rel=rel)
    assert v == pytest.approx(a * T, rel=rel)
    assert x == pytest.approx(a * T * T / 2, rel=rel)


def test_mass_properties_match_our_model():
    """Total mass, centre of mass and wheel positions are those of build_model's rover."""
    from rover_kinoplan.physics import build_model
    m = build_model()
    rv = m.rover
    mp = tw.mass_properties(rv)
    assert mp['total_mass'] == pytest.approx(rv.total_mass, rel=1e-12)
    assert mp['body_mass'] + 2 * rv.n_axles * mp['wheel_mass'] == \
        pytest.approx(rv.total_mass, rel=1e-12)
    assert np.allclose(mp['axle_x'], m.axle_x) and mp['axle_z'] == pytest.approx(m.axle_z)
    # ours: body at C_A, axles at axle_z
    assert mp['com'] == pytest.approx([0.0, 0.0, rv.n_axles * rv.axle_mass * m.axle_z
                                       / rv.total_mass])
    model, data = tw.build_twin()
    import mujoco
    assert model.body_subtreemass[1] == pytest.approx(rv.total_mass, rel=1e-9)
    com = data.subtree_com[1] - data.xpos[1]          # world frame = body frame at rest here
    assert com == pytest.approx(mp['com'], abs=1e-3)
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f'spin_{w}')
           for w in tw.wheel_names(rv.n_axles)]
    # hinge-axis inertia of each wheel is exactly I_y (armature 0)
    for j in ids:
        b = model.jnt_bodyid[j]
        assert model.body_inertia[b][1] == pytest.approx(rv.wheel_inertia, rel=1e-12)
        assert model.dof_armature[model.jnt_dofadr[j]] == 0.0


def test_static_penetration_is_about_a_millimetre():
    model, data = tw.build_twin()
    pen = tw.penetration(model, data)
    print(f'twin static penetration on flat ground: {pen * 1000:.3f} mm, {data.ncon} contacts')
    assert 0.3e-3 < pen < 2e-3
    assert data.ncon == 2 * 2 * RoverConfig().n_axles         # two rim points per wheel
    assert np.abs(data.qvel).max() == 0.0 and data.time == 0.0


def test_flat_drive_accelerates_at_the_rolling_closed_form():
    model, data = tw.build_twin(incline_deg=0.0, mu=0.8)
    _check('flat u=2 N*m 5 s', tw.simulate(model, data, 2.0, 5.0), _closed_form(2.0, 0.0), 5.0)


def test_climb_10_deg_accelerates_at_the_rolling_closed_form():
    model, data = tw.build_twin(incline_deg=10.0, mu=0.8)
    _check('10 deg climb u=7 N*m 5 s', tw.simulate(model, data, 7.0, 5.0),
           _closed_form(7.0, 10.0), 5.0)


def test_braked_slide_at_25_deg_mu_0_3():
    model, data = tw.build_twin(incline_deg=25.0, mu=0.3)
    _check('braked slide mu=0.3 25 deg 2 s', tw.simulate(model, data, 0.0, 2.0, braked=True),
           _closed_form(0.0, 25.0, braked=True, mu=0.3), 2.0)


def test_braked_rover_holds_on_10_deg_mu_0_8():
    model, data = tw.build_twin(incline_deg=10.0, mu=0.8)
    r = tw.simulate(model, data, 5.0, 2.0, braked=True)      # torque ignored while braked
    moved = float(np.abs(r['x']).max())
    print(f'twin braked on 10 deg, mu=0.8: moved at most {moved * 1000:.4f} mm in 2 s')
    assert moved < 1e-3


def test_torque_profile_and_validation():
    model, data = tw.build_twin()
    U = np.zeros((3, 6))
    U[1] = 1.0
    r = tw.simulate(model, data, U, 0.05, record=True)      # 5 ticks, the last row held
    assert r['steps'] == 50 and r['t'].shape == (6,) and r['t'][-1] == pytest.approx(0.05)
    assert r['speed'][-1] > 0.0
    with pytest.raises(KinoplanError):
        tw.simulate(model, data, np.zeros(4), 0.01)
    with pytest.raises(KinoplanError):
        tw.simulate(model, data, np.zeros((2, 5)), 0.01)


def test_missing_mujoco_is_a_kinoplan_error(monkeypatch):
    monkeypatch.setitem(sys.modules, 'mujoco', None)         # import mujoco -> ImportError
    with pytest.raises(KinoplanError, match='mujoco'):
        tw.build_twin()
