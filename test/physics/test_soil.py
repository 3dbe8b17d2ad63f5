"""Validation (e): deformable soil — static sinkage vs the network stiffness, energy drift."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from test.physics.physics_helpers import plot_dir
from rover_kinoplan.config import PhysicsConfig
from rover_kinoplan.physics import build_model, init, pack_terrain, place, rollout
from test.physics.energy import total_energy
from rover_kinoplan.terrain import build_terrain
from rover_kinoplan.types import Pose2D

SAND = dict(stiffness=3.0e4, damping=800.0, particle_mass=2.0)


def _soil_terrain(res, deformable, mu=0.8, sticky=True):
    nx, ny = int(6.0 / res) + 1, int(4.0 / res) + 1
    lab = np.zeros((ny, nx), np.int32)
    lab[:, int(1.5 / res):int(4.5 / res) + 1] = 1
    ground = dict(name='ground', mu_static=mu, mu_kinetic=mu, sticky=sticky)
    sand = dict(ground, name='sand', deformable=deformable)
    return pack_terrain(build_terrain(np.zeros((ny, nx)), res, labels=lab, default=ground,
                                      classes={1: sand}))


def _disc_distance(c, R, s):
    """Distance from point s to the vertical wheel disc (centre c, axle along y) [m]."""
    d = s - c
    h = d[1]
    rho = math.hypot(d[0], d[2])
    if rho <= R:
        return abs(h)
    return math.sqrt(h * h + (rho - R) ** 2)


def _static_wheel(packed, model, cx, cy, W):
    """Predicted static equilibrium of one wheel of load W [N] on the particle network.

    Every particle near the wheel sinks by u_k until its anchor spring balances the vertical
    component of its contact force, k_a·u_k = k_c·δ_k(u_k)·e_z (edges lie in the surface plane
    and add no first-order vertical stiffness; horizontal motion is neglected); the wheel height
    z_c solves Σ k_a·u_k = W.  Solved with Brent's method.

    :return: (wheel centre height z_c [m], largest particle sinkage [m])
    """
    R, kc, rs = model.rover.wheel_radius, model.physics.contact_stiffness, packed.arrays.tp[5]
    rest = packed.arrays.part[:, :3]
    ka = packed.arrays.part[:, 4]
    near = np.flatnonzero((np.abs(rest[:, 0] - cx) < R + rs) & (np.abs(rest[:, 1] - cy) < rs))

    def particle(k, zc):
        c = np.array([cx, cy, zc])

        def excess(u):
            s = rest[k] - np.array([0.0, 0.0, u])
            d = _disc_distance(c, R, s)
            pen = rs - d
            if pen <= 0.0:
                return ka[k] * u
            dd = s - c
            rho = math.hypot(dd[0], dd[2])
            ez = (-dd[2] / rho) * (rho - R) / d if rho > R else 0.0
            return ka[k] * u - kc * pen * ez
        if excess(0.0) >= 0.0:
            return 0.0
        return brentq(excess, 0.0, 0.2, xtol=1e-12)

    def load(zc):
        return sum(ka[k] * particle(k, zc) for k in near) - W
    zc = brentq(load, R - 0.1, R + 0.01, xtol=1e-10)
    return zc, max(particle(k, zc) for k in near)


def test_e_static_sinkage_matches_network_stiffness():
    """(e) Settled on a deformable patch, the wheels sink as the network statics predict (±15 %).

    The prediction uses each wheel's simulated load N_j (they sum to the weight) and the
    static solve of :func:`_static_wheel`; compared are the wheel-centre drop below R (wheel
    sinkage) and the deepest particle displacement, per wheel.
    """
    model = build_model()
    packed = _soil_terrain(0.05, SAND)
    s = init(model, packed, Pose2D(3.0, 2.0, 0.0), settle_time=2.5)
    assert s.particle_overflow == 0
    idx, pos, _ = s.active_particles()
    sink_p = packed.arrays.part[idx, 2] - pos[:, 2]
    R = model.rover.wheel_radius
    N = s.normal_force
    sim_w, pred_w, sim_p, pred_p = [], [], [], []
    for w in range(model.n_wheels):
        a = w // 2
        ax = s.axle(a)
        cy = ax[1] + (1 if w % 2 == 0 else -1) * model.rover.track / 2.0
        zc, up = _static_wheel(packed, model, ax[0], cy, N[w])
        sim_w.append(R - ax[2])
        pred_w.append(R - zc)
        under = np.abs(packed.arrays.part[idx, 1] - cy) < 0.03
        under &= np.abs(packed.arrays.part[idx, 0] - ax[0]) < R
        sim_p.append(sink_p[under].max())
        pred_p.append(up)
    sim_w, pred_w, sim_p, pred_p = map(np.array, (sim_w, pred_w, sim_p, pred_p))
    print(f'(e) wheel sinkage sim {np.round(sim_w * 1000, 3)} mm vs static prediction '
          f'{np.round(pred_w * 1000, 3)} mm; deepest particle sim {np.round(sim_p * 1000, 3)} '
          f'mm vs {np.round(pred_p * 1000, 3)} mm; sum N {N.sum():.1f} N; '
          f'{s.n_active_particles} active particles')
    assert sim_w == pytest.approx(pred_w, rel=0.15)
    assert sim_p == pytest.approx(pred_p, rel=0.15)
    assert N.sum() == pytest.approx(model.total_mass * 9.81, rel=0.01)


def _undamped_run(dt):
    """10 s of the undamped, frictionless rover dropped onto the soil patch (see below)."""
    zero = dict(dt=dt, contact_damping=0.0, pivot_damping_h=0.0, pivot_damping_v=0.0,
                roll_damping=0.0, pitch_damping=0.0, yaw_damping=0.0, steer_damping=0.0,
                particle_capacity=2048, particle_rest_disp=0.0, particle_rest_speed=0.0)
    model = build_model(physics=PhysicsConfig(**zero))
    packed = _soil_terrain(0.1, dict(SAND, damping=0.0), mu=0.0, sticky=False)
    s = place(model, packed, Pose2D(3.0, 2.0, 0.0))
    E, t = [], []
    for _ in range(1000):
        E.append(total_energy(model.P, packed.arrays, s.xs, s.xi))
        t.append(s.t)
        rollout(model, packed, s, np.zeros((1, 6)), check=False, record=False)
    return np.array(t), np.array(E), s


def test_e_energy_conserved_without_damping_and_friction():
    """(e) Zero damping everywhere and μ = 0: the total energy (:mod:`.energy`) is conserved.

    The rover is dropped from :func:`place` (2 mm above the surface) onto the deformable patch
    and bounces for 10 s.  Drift = |mean E over 9–10 s − mean E over 1–2 s| (the first second
    holds the impact transient; symplectic Euler's energy error oscillates, so windows are
    averaged).  At the default δt = 1 ms the drift must be ≤ 1 % of the total energy E(0)
    (potential measured from the terrain surface z = 0) and ≤ 3 % of the peak kinetic energy
    (the energy in play); halving δt must bring it below 1 % of the peak kinetic energy (the
    error is the integrator's, not the model's).  Particle retirement is off for this test.
    """
    out = {}
    for dt in (0.001, 0.0005):
        t, E, s = _undamped_run(dt)
        ke = E[:, 1].max()
        drift = abs(E[-100:, 0].mean() - E[100:200, 0].mean())
        out[dt] = (t, E, drift, ke)
        print(f'(e) undamped 10 s at dt={dt * 1000:.1f} ms: energy drift {drift:.4f} J = '
              f'{100 * drift / E[0, 0]:.4f} % of E(0) {E[0, 0]:.2f} J, {100 * drift / ke:.2f} % '
              f'of the peak kinetic energy {ke:.3f} J; {s.n_active_particles} particles moving')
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
        ax[0].set_title('(e) undamped, frictionless rover on deformable soil')
        t, E, drift, ke = out[0.001]
        ax[1].plot(t, E[:, 1], lw=0.7, label='kinetic')
        ax[1].plot(t, E[:, 4], lw=0.7, label='contact springs')
        ax[1].plot(t, E[:, 5], lw=0.7, label='soil (particles)')
        ax[1].plot(t, E[:, 3], lw=0.7, label='chassis springs')
        ax[1].set_xlabel('t [s]')
        ax[1].set_ylabel('energy [J] (dt = 1 ms)')
        ax[1].legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(d / 'e_energy.png', dpi=110)
        plt.close(fig)
