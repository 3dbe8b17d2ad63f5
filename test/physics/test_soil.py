"""Validation (e): deformable soil, a Winkler bed of Kelvin–Voigt columns per unit area.

Static sinkage against the closed-form statics at four grids (the soil must mean the same at
any grid), the motion resistance that makes soil cost torque, and energy conservation of the
elastic bed."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from test.physics.energy import total_energy
from test.physics.physics_helpers import plot_dir
from rover_kinoplan.config import PhysicsConfig
from rover_kinoplan.physics import build_model, init, pack_terrain, place, rollout
from rover_kinoplan.physics import layout as L
from rover_kinoplan.terrain import build_terrain
from rover_kinoplan.types import Pose2D

SAND = dict(modulus=3.0e6, damping=8.0e4)       # the sand of the sand_crossing built-in
GRIDS = (0.025, 0.05, 0.1, 0.2)


def _soil_terrain(res, deformable, mu=0.8, sticky=True, size=(12.0, 4.0), patch=(1.5, 10.5)):
    """Flat ground at z = 0 with a deformable patch x ∈ ``patch`` [m] (default class outside)."""
    nx, ny = int(size[0] / res) + 1, int(size[1] / res) + 1
    lab = np.zeros((ny, nx), np.int32)
    lab[:, int(round(patch[0] / res)):int(round(patch[1] / res)) + 1] = 1
    ground = dict(name='ground', mu_static=mu, mu_kinetic=mu, sticky=sticky)
    sand = dict(ground, name='sand', deformable=deformable)
    return pack_terrain(build_terrain(np.zeros((ny, nx)), res, labels=lab, default=ground,
                                      classes={1: sand}))


def winkler_sinkage(W, R, b, ks):
    """Closed form: the sinkage δ [m] at which b·k_s·(R²·asin(a/R) − a·(R − δ)) = W, a =
    √(2Rδ − δ²) (the circular segment below a flat soil surface), by Brent's method."""
    def excess(d):
        a = math.sqrt(2 * R * d - d * d)
        return b * ks * (R * R * math.asin(a / R) - a * (R - d)) - W
    return brentq(excess, 1e-9, R, xtol=1e-12)


def test_e_static_sinkage_is_the_winkler_statics_at_every_grid():
    """(e) Settled on soil, every wheel sinks as the Winkler statics of its own load predict
    (±2 %: the kernel integrates the chord with a 6-point Gauss rule), and the sinkage is the
    same at the 0.025, 0.05, 0.1 and 0.2 m grids (within 1 %; the issue asks 10 % between
    0.05 and 0.1 m)."""
    model = build_model()
    R, b = model.rover.wheel_radius, model.rover.wheel_width
    mean = {}
    for res in GRIDS:
        packed = _soil_terrain(res, SAND)
        s = init(model, packed, Pose2D(6.0, 2.0, 0.0))
        N = s.normal_force
        sim = np.array([R - s.axle(w // 2)[2] for w in range(model.n_wheels)])
        pred = np.array([winkler_sinkage(n, R, b, SAND['modulus']) for n in N])
        print(f'(e) grid {res} m: sinkage {np.round(sim * 1000, 3)} mm vs Winkler statics '
              f'{np.round(pred * 1000, 3)} mm; loads {np.round(N, 1)} N (sum {N.sum():.1f})')
        assert N.sum() == pytest.approx(model.total_mass * 9.81, rel=0.01)
        assert sim == pytest.approx(pred, rel=0.02)
        mean[res] = sim.mean()
    lo, hi = min(mean.values()), max(mean.values())
    print(f'(e) mean sinkage over the grids {lo * 1000:.3f} .. {hi * 1000:.3f} mm')
    assert hi <= 1.01 * lo


def _hold_speed(model, packed, v_ref, seconds=6.0, gain=40.0):
    """Drive straight with a proportional speed controller (equal torque on every wheel);
    :return: (mean torque per wheel over the last 2 s [N·m], final speed [m/s])"""
    s = init(model, packed, Pose2D(2.5, 2.0, 0.0))
    us = []
    for _ in range(int(seconds / model.physics.control_dt)):
        u = float(np.clip(gain * (v_ref - s.v), -model.rover.u_max, model.rover.u_max))
        rollout(model, packed, s, np.full((1, model.n_wheels), u), check=False, record=False)
        us.append(u)
    return float(np.mean(us[-int(2.0 / model.physics.control_dt):])), s.v


def _kv_resistance(R, b, ks, cs, d, v, n=2000):
    """Closed form (numerical quadrature) of the Kelvin–Voigt rolling resistance [N] of a wheel
    sunk ``d`` rolling at ``v``: b·∫ max(0, k_s z + c_s v tan α) tan α dx over the chord."""
    a = math.sqrt(2 * R * d - d * d)
    x = np.linspace(-a, a, n)
    sa = x / R
    ta = sa / np.sqrt(1 - sa * sa)
    z = d - R * (1 - np.sqrt(1 - sa * sa))
    p = np.maximum(0.0, ks * z + cs * v * ta)
    return b * np.trapezoid(p * ta, x)


@pytest.mark.parametrize('res', [0.05, 0.1])
def test_e_driving_on_soil_needs_more_torque_than_rigid_ground(res):
    """(e) Holding 0.4 m/s on soil takes more torque than on rigid ground: the damped columns
    in front of the wheel push back harder than those behind.  The extra torque per wheel is
    the closed-form Kelvin–Voigt resistance times the wheel radius (±10 %), and rigid ground
    needs almost none (< 0.05 N·m: it only rolls)."""
    model = build_model()
    R, b = model.rover.wheel_radius, model.rover.wheel_width
    v = 0.4
    u_soil, v_soil = _hold_speed(model, _soil_terrain(res, SAND), v)
    u_rigid, v_rigid = _hold_speed(model, _soil_terrain(res, SAND, patch=(50.0, 50.0)), v)
    W = model.total_mass * 9.81 / model.n_wheels
    d = winkler_sinkage(W, R, b, SAND['modulus'])
    pred = _kv_resistance(R, b, SAND['modulus'], SAND['damping'], d, v_soil) * R
    print(f'(e) grid {res} m, hold {v} m/s: torque per wheel soil {u_soil:.3f} N*m '
          f'(v {v_soil:.3f}), rigid {u_rigid:.4f} N*m (v {v_rigid:.3f}); closed-form '
          f'resistance torque {pred:.3f} N*m')
    assert abs(u_rigid) < 0.05
    assert u_soil > u_rigid + 0.5
    assert u_soil - u_rigid == pytest.approx(pred, rel=0.10)


def _undamped_run(dt):
    """10 s of the undamped, frictionless rover dropped 2 cm onto the elastic soil patch."""
    zero = dict(dt=dt, contact_damping=0.0, pivot_damping_h=0.0, pivot_damping_v=0.0,
                roll_damping=0.0, pitch_damping=0.0, yaw_damping=0.0, steer_damping=0.0)
    model = build_model(physics=PhysicsConfig(**zero))
    packed = _soil_terrain(0.1, dict(SAND, damping=0.0), mu=0.0, sticky=False)
    s = place(model, packed, Pose2D(6.0, 2.0, 0.0))
    for o in [L.S_BODY] + [L.S_AXLE + L.RB * a for a in range(model.n_axles)]:
        s.xs[o + L.RB_P + 2] += 0.02
    E, t = [], []
    for _ in range(1000):
        E.append(total_energy(model.P, packed.arrays, s.xs, s.xi))
        t.append(s.t)
        rollout(model, packed, s, np.zeros((1, 6)), check=False, record=False)
    return np.array(t), np.array(E), s


def test_e_energy_conserved_without_damping_and_friction():
    """(e) Zero damping everywhere and μ = 0: the total energy (:mod:`.energy`) is conserved.

    The rover is dropped 2 cm onto the elastic soil patch and bounces for 10 s.  Drift =
    |mean E over 9–10 s − mean E over 1–2 s| (the first second holds the impact transient;
    symplectic Euler's energy error oscillates, so windows are averaged).  At the default
    δt = 1 ms the drift must be ≤ 1 % of the total energy E(0) (potential measured from the
    terrain surface z = 0) and ≤ 3 % of the peak kinetic energy (the energy in play); halving
    δt must bring it below 1 % of the peak kinetic energy (the error is the integrator's, not
    the model's).
    """
    out = {}
    for dt in (0.001, 0.0005):
        t, E, s = _undamped_run(dt)
        ke = E[:, 1].max()
        drift = abs(E[-100:, 0].mean() - E[100:200, 0].mean())
        out[dt] = (t, E, drift, ke)
        print(f'(e) undamped 10 s at dt={dt * 1000:.1f} ms: energy drift {drift:.4f} J = '
              f'{100 * drift / E[0, 0]:.4f} % of E(0) {E[0, 0]:.2f} J, {100 * drift / ke:.2f} % '
              f'of the peak kinetic energy {ke:.3f} J')
    t, E, drift, ke = out[0.001]
    assert drift <= 0.01 * E[0, 0]
    assert drift <= 0.03 * ke
    t, E, drift, ke = out[0.0005]
    assert drift <= 0.01 * ke
    d = plot_dir()
    if d is not None:
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(2, 1, figsize=(6, 5), sharex=True)
        for dt, (t, E, drift, ke) in out.items():
            ax[0].plot(t, E[:, 0] - E[0, 0], lw=0.8, label=f'total, dt = {dt * 1000:.1f} ms')
        ax[0].set_ylabel('E - E(0) [J]')
        ax[0].legend(fontsize=8)
        ax[0].set_title('(e) undamped, frictionless rover dropped on elastic soil')
        t, E, drift, ke = out[0.001]
        ax[1].plot(t, E[:, 1], lw=0.7, label='kinetic')
        ax[1].plot(t, E[:, 4], lw=0.7, label='soil columns')
        ax[1].plot(t, E[:, 3], lw=0.7, label='chassis springs')
        ax[1].set_xlabel('t [s]')
        ax[1].set_ylabel('energy [J] (dt = 1 ms)')
        ax[1].legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(d / 'e_energy.png', dpi=110)
        plt.close(fig)
