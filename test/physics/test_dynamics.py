"""Validation (b), (c), (f), (h): sliding, driving, turning, determinism."""

import math

import numpy as np
import pytest

from test.physics.physics_helpers import G, incline, plot_dir
from rover_kinoplan.physics import init, rollout
from rover_kinoplan.types import Pose2D


def _fit_acceleration(t, x):
    """Least-squares a of x = x0 + v0·t + a·t²/2 [m/s²]."""
    A = np.stack([np.ones_like(t), t, 0.5 * t * t], axis=1)
    return float(np.linalg.lstsq(A, x, rcond=None)[0][2])


def _system_com(model, s):
    """Centre of mass of body + axles (3,) [m]."""
    m = model.rover
    com = m.body_mass * s.position
    for a in range(model.n_axles):
        com = com + m.axle_mass * s.axle(a)[:3]
    return com / m.total_mass


def _system_velocity(model, s):
    """Centre-of-mass velocity of body + axles (3,) [m/s]."""
    m = model.rover
    p = m.body_mass * s.velocity
    for a in range(model.n_axles):
        p = p + m.axle_mass * s.axle(a)[7:10]
    return p / m.total_mass


@pytest.mark.parametrize('res', [0.05, 0.1])
def test_b_frictionless_incline_slides_at_g_sin_alpha(model, res):
    """(b) On μ = 0 the braked rover slides down with a = g·sin α at 5, 10 and 20° (±2 %).

    The acceleration is fitted to x(t) of C_A over 1.5 s after settling.  The contact sees the
    smooth bilinear surface, so a plane is a plane at any grid and nothing drags.
    """
    results = {}
    for alpha in (5.0, 10.0, 20.0):
        packed = incline(alpha, mu_s=0.0, mu_k=0.0, sticky=False, size=(14.0, 3.0), res=res)
        s = init(model, packed, Pose2D(12.5, 1.5, 0.0), settle_time=0.3)
        r = rollout(model, packed, s, np.zeros((150, 6)), brake=True, check=False)
        a = -_fit_acceleration(r.log[:, 0], r.log[:, 1]) / math.cos(math.radians(alpha))
        pred = G * math.sin(math.radians(alpha))
        results[alpha] = (r.log, a, pred)
        print(f'(b) grid {res} m, mu=0 incline {alpha:.0f} deg: a = {a:.4f} m/s^2 vs '
              f'g sin(alpha) = {pred:.4f} m/s^2 ({100 * (a / pred - 1):+.2f} %)')
        assert a == pytest.approx(pred, rel=0.02)
    d = plot_dir()
    if d is not None:
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(6, 3.5))
        for alpha, (log, a, pred) in results.items():
            t = log[:, 0]
            ax.plot(t, (log[0, 1] - log[:, 1]) / math.cos(math.radians(alpha)),
                    label=f'{alpha:.0f} deg: simulated')
            ax.plot(t, 0.5 * pred * t ** 2, 'k--', lw=0.8)
        ax.plot([], [], 'k--', lw=0.8, label='g sin(alpha) t^2 / 2')
        ax.set_xlabel('t [s]')
        ax.set_ylabel('distance slid along the slope [m]')
        ax.set_title(f'(b) braked rover on a frictionless incline, grid {res} m')
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(d / f'b_frictionless_slide_{res}.png', dpi=110)
        plt.close(fig)


@pytest.mark.parametrize('res', [0.05, 0.1])
def test_b_kinetic_slide_accelerates_at_g_sin_minus_mu_k_cos(model, res):
    """(b) Braked on 4° steeper than atan μ_s (μ_s = 0.5, μ_k = 0.375) the rover slides with
    a = g·(sin θ − μ_k·cos θ) (±3 %), fitted over 1 s once the slip exceeds 3 Stribeck speeds
    (where μ(v) is μ_k to 1e-4)."""
    mu_s, mu_k = 0.5, 0.375
    theta = math.degrees(math.atan(mu_s)) + 4.0
    packed = incline(theta, mu_s=mu_s, mu_k=mu_k, size=(22.0, 3.0), res=res)
    s = init(model, packed, Pose2D(20.5, 1.5, 0.0), settle_time=0.3)
    v_min = 3.0 * model.physics.stribeck_speed
    for _ in range(300):
        rollout(model, packed, s, np.zeros((1, 6)), brake=True, check=False, record=False)
        if -_system_velocity(model, s)[0] / math.cos(math.radians(theta)) > v_min:
            break
    t, v = [], []
    for _ in range(100):
        rollout(model, packed, s, np.zeros((1, 6)), brake=True, check=False, record=False)
        t.append(s.t)
        v.append(-_system_velocity(model, s)[0] / math.cos(math.radians(theta)))
    a = float(np.polyfit(t, v, 1)[0])
    th = math.radians(theta)
    pred = G * (math.sin(th) - mu_k * math.cos(th))
    print(f'(b) grid {res} m, incline {theta:.2f} deg, mu_s {mu_s}, mu_k {mu_k}: sliding '
          f'a = {a:.4f} m/s^2 vs g (sin - mu_k cos) = {pred:.4f} ({100 * (a / pred - 1):+.2f} %)'
          f', speed {v[0]:.2f} .. {v[-1]:.2f} m/s')
    assert a == pytest.approx(pred, rel=0.03)


@pytest.mark.parametrize('res', [0.05, 0.1])
def test_c_flat_drive_and_coasting_match_the_closed_form(model, res):
    """(c) u = 2 N·m on every wheel for 5 s on flat rigid ground: speed a·t within 3 %, a =
    2·n_a·u/R / (M + 2·n_a·I_y/R²) (rolling without slip, no drag: the smooth surface has no
    bumps to climb), the total wheel load within 1 % of the weight over the last second.  Then, rolling freely at 0.5 m/s, the rover decelerates < 0.01 m/s² over
    2 s."""
    rv = model.rover
    packed = incline(0.0, size=(22.0, 4.0), res=res)
    s = init(model, packed, Pose2D(2.0, 2.0, 0.0))
    u, T = 2.0, 5.0
    rollout(model, packed, s, np.full((int(T / 0.01) - 100, 6), u), check=False, record=False)
    loads = []
    for _ in range(100):            # the last second, at 2.3-2.9 m/s
        rollout(model, packed, s, np.full((1, 6), u), check=False, record=False)
        loads.append(s.normal_force.sum())
    weight = rv.total_mass * model.physics.gravity
    print(f'(c) grid {res} m: total wheel load over the last second {min(loads):.2f} .. '
          f'{max(loads):.2f} N (weight {weight:.2f} N)')
    # the smooth surface has no bumps: the load does not swing (on the sphere envelope it
    # swung 206-2062 N at 2.6 m/s)
    assert max(loads) <= 1.01 * weight and min(loads) >= 0.99 * weight
    nw = 2 * rv.n_axles
    a = nw * u / rv.wheel_radius / (rv.total_mass + nw * rv.wheel_inertia / rv.wheel_radius ** 2)
    v5 = _system_velocity(model, s)[0]
    print(f'(c) grid {res} m, u={u} N*m for {T} s: v = {v5:.4f} m/s vs a t = {a * T:.4f} m/s '
          f'({100 * (v5 / (a * T) - 1):+.3f} %)')
    assert v5 == pytest.approx(a * T, rel=0.03)
    s = init(model, packed, Pose2D(2.0, 2.0, 0.0))
    while _system_velocity(model, s)[0] < 0.5:
        rollout(model, packed, s, np.full((1, 6), u), check=False, record=False)
    v0 = _system_velocity(model, s)[0]
    rollout(model, packed, s, np.zeros((200, 6)), check=False, record=False)
    decel = (v0 - _system_velocity(model, s)[0]) / 2.0
    print(f'(c) grid {res} m, coasting from {v0:.3f} m/s: deceleration {decel:.5f} m/s^2')
    assert abs(decel) < 0.01


def test_b_frictionless_flat_wheels_spin_without_translation(model):
    """(b) On flat μ = 0 ground torques spin the wheels (θ̇ = u·t/I_y) but move nothing.

    With traction the same torques would carry the rover ≈ 1.4 m in that second; without it
    only the motor reaction rocks the chassis: the centre of mass must stay within 1 cm.
    """
    packed = incline(0.0, mu_s=0.0, mu_k=0.0, sticky=False, size=(4.0, 3.0), res=0.025)
    s = init(model, packed, Pose2D(2.0, 1.5, 0.0))
    c0 = _system_com(model, s)
    u, T = 10.0, 1.0
    rollout(model, packed, s, np.full((int(T / 0.01), 6), u), check=False, record=False)
    moved = float(np.linalg.norm((_system_com(model, s) - c0)[:2]))
    rate = u * T / model.rover.wheel_inertia
    print(f'(b) mu=0 flat, u={u} N*m for {T} s: centre of mass moved {moved * 1000:.3f} mm, '
          f'wheel rates {s.wheel_rate.mean():.2f} rad/s vs u*t/I = {rate:.2f} rad/s')
    assert moved < 0.01
    assert s.wheel_rate == pytest.approx(np.full(6, rate), rel=1e-6)


def test_c_straight_line_acceleration(model, flat):
    """(c) Equal torque u on all wheels: a = 2·n_a·u/R / (M + 2·n_a·I_y/R²) (±5 %).

    Rolling without slip: each wheel obeys I_y·θ̈ = u − R·f and a = R·θ̈; the rover moves
    under Σf.  a is the slope of the centre-of-mass velocity fitted over 0.05–0.35 s (the body
    rocks on its chassis springs under the motor reaction, so C_A alone would ring).
    """
    rv = model.rover
    s = init(model, flat, Pose2D(3.0, 4.0, 0.0))
    u = 5.0
    t, v = [], []
    for _ in range(35):
        r = rollout(model, flat, s, np.full((1, 6), u), record=False)
        assert r.violation is None
        t.append(s.t)
        v.append(_system_velocity(model, s)[0])
    t, v = np.array(t), np.array(v)
    sel = t >= 0.05
    a = float(np.polyfit(t[sel], v[sel], 1)[0])
    nw = 2 * rv.n_axles
    pred = nw * u / rv.wheel_radius / (rv.total_mass + nw * rv.wheel_inertia / rv.wheel_radius ** 2)
    print(f'(c) u={u} N*m: a = {a:.4f} m/s^2 vs 2 n_a u / R / (M + sum I/R^2) = {pred:.4f} '
          f'({100 * (a / pred - 1):+.2f} %)')
    assert a == pytest.approx(pred, rel=0.05)


@pytest.mark.parametrize('ul,ur', [(1.0, 4.0), (4.0, 1.0)])
def test_f_differential_torques_turn_and_obey_the_nonholonomic_relation(model, flat, ul, ur):
    """(f) Stronger right wheels turn left (θ̇ > 0) and vice versa; on flat high-friction
    ground ẋ·sin θ − ẏ·cos θ + L_r·θ̇/2 = 0 within 10 % of |v| (paper §3 d, n_a = 3) wherever
    |v| > 0.1 m/s.
    """
    s = init(model, flat, Pose2D(2.5, 4.0, 0.0))
    r = rollout(model, flat, s, np.tile([ul, ur] * 3, (120, 1)), check=False)
    L = r.log
    t, x, y, th, v, om = L[:, 0], L[:, 1], L[:, 2], L[:, 4], L[:, 7], L[:, 8]
    xd, yd = np.gradient(x, t), np.gradient(y, t)
    F = xd * np.sin(th) - yd * np.cos(th) + model.rover.l_r * om / 2.0
    sel = np.abs(v) > 0.1
    rel = np.abs(F[sel]) / np.abs(v[sel])
    turn = np.sign(ur - ul)
    print(f'(f) u_left={ul}, u_right={ur}: final yaw {th[-1]:+.3f} rad, yaw rate {om[-1]:+.3f} '
          f'rad/s, |nonholonomic residual|/|v| max {rel.max():.3f} (median {np.median(rel):.3f})'
          f', {sel.sum()} samples')
    assert sel.sum() > 30
    assert np.sign(om[-1]) == turn and np.sign(th[-1]) == turn
    assert rel.max() <= 0.10


def test_h_bitwise_determinism(model, flat):
    """(h) Same inputs → bitwise identical logs and states, also from a copied state."""
    rng = np.random.default_rng(7)
    U = rng.uniform(-model.rover.u_max, model.rover.u_max, size=(60, 6))
    runs = []
    for _ in range(2):
        s = init(model, flat, Pose2D(4.0, 4.0, 0.4))
        r = rollout(model, flat, s, U, stop=False)
        runs.append((r.log.tobytes(), s.xs.tobytes(), s.xi.tobytes()))
    base = init(model, flat, Pose2D(4.0, 4.0, 0.4))
    c = base.copy()
    r = rollout(model, flat, c, U, stop=False)
    runs.append((r.log.tobytes(), c.xs.tobytes(), c.xi.tobytes()))
    print(f'(h) three runs of {len(U)} ticks: identical = {runs[0] == runs[1] == runs[2]}')
    assert runs[0] == runs[1] == runs[2]


def test_h_first_order_convergence_in_dt():
    """(h) Semi-implicit Euler is first order: driving over a wavy surface (5 cm, 2 m
    wavelength, 0.05 m grid) for 2 s with a changing torque, the position error against a
    δt = 1/16 ms reference halves with δt (observed order 0.8–1.3 between 1, 0.5 and
    0.25 ms).  Every run starts from the same settled state, carried over with
    :func:`~rover_kinoplan.physics.rebase`."""
    from rover_kinoplan.config import PhysicsConfig
    from rover_kinoplan.physics import build_model, pack_terrain, rebase
    from rover_kinoplan.terrain import build_terrain
    res = 0.05
    x = np.arange(int(12.0 / res) + 1) * res
    el = np.tile(0.05 * np.sin(2 * np.pi * x / 2.0), (int(4.0 / res) + 1, 1))
    packed = pack_terrain(build_terrain(el, res))
    models = {dt: build_model(physics=PhysicsConfig(dt=dt)) for dt in
              (1e-3, 5e-4, 2.5e-4, 6.25e-5)}
    start = init(models[6.25e-5], packed, Pose2D(2.0, 2.0, 0.0))
    t = np.arange(200) * 0.01
    U = np.repeat((4.0 + 3.0 * np.sin(2.0 * np.pi * t / 1.5))[:, None], 6, axis=1)
    end = {}
    for dt, m in models.items():
        s = rebase(start, m)
        rollout(m, packed, s, U, check=False, record=False)
        end[dt] = s.position
    dts = (1e-3, 5e-4, 2.5e-4)
    err = [float(np.linalg.norm(end[dt] - end[6.25e-5])) for dt in dts]
    # the least-squares slope of log(error) over log(δt): stick/slip switching makes the
    # order between two single steps noisy, the slope over the three is the integrator's
    order = float(np.polyfit(np.log(dts), np.log(err), 1)[0])
    steps = ', '.join(f'{dt * 1000:g} ms {e * 1000:.4f} mm' for dt, e in zip(dts, err))
    print(f'(h) position error after 2 s against dt = 1/16 ms: {steps}; order {order:.2f}')
    assert 0.8 <= order <= 1.3
