"""Validation (a), (d), (g): the rover at rest on planar inclines and cross slopes."""

import math

import numpy as np
import pytest

from test.physics.physics_helpers import G, com_height, incline, plot_dir
from rover_kinoplan.config import RoverConfig
from rover_kinoplan.physics import build_model, init, rollout
from rover_kinoplan.types import Pose2D


def _slides(model, mu_s, mu_k, deg, res):
    """Park braked on an incline of ``deg`` [°] (grid ``res`` [m]); True when C_A keeps moving:
    more than 5 mm between 1 s and 2 s after :func:`~rover_kinoplan.physics.init` (a wheel
    may micro-slip while the chassis hands its load over; the rover slides only when it keeps
    going)."""
    packed = incline(deg, mu_s=mu_s, mu_k=mu_k, size=(8.0, 3.0), res=res)
    s = init(model, packed, Pose2D(6.0, 1.5, 0.0))
    rollout(model, packed, s, np.zeros((100, 6)), brake=True, check=False, record=False)
    p1 = s.position
    rollout(model, packed, s, np.zeros((100, 6)), brake=True, check=False, record=False)
    return float(np.linalg.norm(s.position - p1)) > 0.005


@pytest.mark.parametrize('res', [0.05, 0.1])
@pytest.mark.parametrize('mu', [0.3, 0.5, 0.7])
def test_a_braked_onset_is_tan_mu_static_with_lower_kinetic_friction(model, mu, res):
    """(a) Braked on a plane with μ_k = 0.75·μ_s the rover holds iff tan α < μ_s (rigid-body
    statics: static friction holds, whatever μ_k), tan of the onset within 3 % of μ_s.

    The onset is bisected to 0.05° between atan(μ_s) ∓ 3°.  With μ_k < μ_s the compliant
    chassis matters: it does not share the slope load exactly by wheel load, so one wheel
    reaches its cone first; the elastic–plastic friction lets it micro-slip near μ_s and the
    rover as a whole still breaks away at the rigid-body onset (docs/DESIGN.md §4).
    """
    mu_k = 0.75 * mu
    pred = math.degrees(math.atan(mu))
    lo, hi = pred - 3.0, pred + 3.0
    assert not _slides(model, mu, mu_k, lo, res) and _slides(model, mu, mu_k, hi, res)
    while hi - lo > 0.05:
        mid = 0.5 * (lo + hi)
        if _slides(model, mu, mu_k, mid, res):
            hi = mid
        else:
            lo = mid
    thr = 0.5 * (lo + hi)
    err = math.tan(math.radians(thr)) / mu - 1.0
    print(f'(a) grid {res} m, mu_s={mu}, mu_k={mu_k:.3f}: onset {thr:.2f} deg vs atan(mu_s) '
          f'{pred:.2f} deg; tan(onset)/mu_s - 1 = {100 * err:+.2f} % (tolerance 3 %)')
    assert abs(err) <= 0.03


def test_d_flat_loads_sum_to_weight_and_are_balanced(model, flat):
    """(d) Flat ground: ΣN = M·g (±1 %), left = right (±2 %), front = rear axle (±5 %)."""
    s = init(model, flat, Pose2D(4.0, 4.0, 0.0))
    N = s.normal_force
    W = model.total_mass * G
    left, right = N[0::2].sum(), N[1::2].sum()
    front, rear = N[0] + N[1], N[-2] + N[-1]
    print(f'(d) sum N {N.sum():.2f} N vs weight {W:.2f} N; left/right {left:.2f}/{right:.2f}; '
          f'front/rear axle {front:.2f}/{rear:.2f} N')
    assert N.sum() == pytest.approx(W, rel=0.01)
    assert left == pytest.approx(right, rel=0.02)
    assert front == pytest.approx(rear, rel=0.05)


def test_d_incline_load_shift_matches_statics(model):
    """(d) Facing up a 10° incline the load moves to the downhill axles.

    Statics of the model: every axle hangs from an identical pivot spring on a rigid body and
    its wheels share identical contact springs, so the axle normal loads vary linearly with the
    axle position x_a (Σx_a = 0): N_a = M·g·cos α / n_a + B·x_a.  Moments about the ground point
    below the centre of mass: Σ N_a·x_a = −M·g·sin α·h_G (gravity's slope component acts at
    height h_G; ground forces at height 0), hence B = −M·g·sin α·h_G / Σx_a².
    """
    alpha = 10.0
    packed = incline(alpha, mu_s=1.0, mu_k=1.0, size=(6.0, 4.0))
    s = init(model, packed, Pose2D(3.0, 2.0, 0.0))
    rollout(model, packed, s, np.zeros((50, 6)), brake=True, check=False, record=False)
    N = s.normal_force
    axle_loads = N[0::2] + N[1::2]
    xa = model.axle_x
    a = math.radians(alpha)
    M = model.total_mass
    B = -M * G * math.sin(a) * com_height(model) / np.sum(xa ** 2)
    pred = M * G * math.cos(a) / model.n_axles + B * xa
    shift, shift_pred = axle_loads[0] - axle_loads[-1], pred[0] - pred[-1]
    print(f'(d) 10 deg incline: axle loads {np.round(axle_loads, 1)} N vs statics '
          f'{np.round(pred, 1)} N; front-rear shift {shift:.1f} N vs {shift_pred:.1f} N '
          f'({100 * (shift / shift_pred - 1):+.1f} %)')
    assert shift < 0.0
    assert shift == pytest.approx(shift_pred, rel=0.20)


def _compliant_tip_angle(model):
    """The static tip-over angle of the compliant chassis [°] (docs/DESIGN.md §4).

    On a cross slope β the body leans φ further downhill on the n_a axle roll springs,
    n_a·k_roll·φ = m_b·g·h_b·sin(β + φ) (h_b: body centre of mass above the axle centres),
    shifting the centre of mass (m_b/M)·h_b·sin φ downhill; and the preloaded suspension
    (n_a vertical pivot springs k_v, preload m_b·g) extends by m_b·g·(1 − cos β)/(n_a·k_v)
    as the weight along the body z axis drops, raising it by m_b/M of that.  The rover tips
    when tan β = (d/2 − shift) / h_G(β).  Solved by fixed-point iteration.
    """
    rv, ph = model.rover, model.physics
    g, M, mb, na = ph.gravity, rv.total_mass, rv.body_mass, rv.n_axles
    hb = -model.axle_z
    beta = math.atan(rv.track / 2.0 / com_height(model))
    for _ in range(100):
        phi = 0.0
        for _ in range(50):
            phi = mb * g * hb * math.sin(beta + phi) / (na * ph.roll_stiffness)
        shift = mb / M * hb * math.sin(phi)
        rise = mb / M * mb * g * (1.0 - math.cos(beta)) / (na * ph.pivot_stiffness_v)
        beta = math.atan((rv.track / 2.0 - shift) / (com_height(model) + rise))
    return math.degrees(beta)


@pytest.mark.parametrize('res', [0.05, 0.1])
def test_g_static_tip_over_on_cross_slopes(res):
    """(g) Static tip-over on a cross slope within 1.5° of the rigid-body limit tan β_tip =
    (d/2) / h_G and within 0.5° of the compliant-chassis prediction (:func:`_compliant_tip_angle`;
    sticky ground μ = 2.5, so it tips before sliding).  The roll bound is raised to 1.2 rad so
    that only a tip-over can exceed it: 5° steeper than β_tip it is reported violated, 8°
    gentler not; the tip-over angle is then bisected to 0.25°.
    """
    model = build_model(RoverConfig(roll_max=1.2))
    tip = math.degrees(math.atan(model.rover.track / 2.0 / com_height(model)))

    def park(beta):
        packed = incline(beta, cross=True, mu_s=2.5, mu_k=2.5, size=(4.0, 6.0), res=res)
        s = init(model, packed, Pose2D(2.0, 3.0, 0.0), settle_time=1.0)
        return rollout(model, packed, s, np.zeros((200, 6)), brake=True, check=True, stop=False)
    out = {}
    for beta in (tip - 8.0, tip + 5.0):
        r = out[beta] = park(beta)
        roll = r.violations.get('roll')
        print(f'(g) grid {res} m, cross slope {beta:.1f} deg (static tip-over {tip:.1f} deg): '
              f'max |roll| {np.degrees(np.abs(r.log[:, 5]).max()):.1f} deg, roll violation '
              f'{"at t=%.3f s" % roll.t if roll else "none"}')
    gentle, steep = out[tip - 8.0], out[tip + 5.0]
    assert 'roll' not in gentle.violations
    assert 'roll' in steep.violations
    lo, hi = tip - 8.0, tip + 5.0
    while hi - lo > 0.25:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if 'roll' in park(mid).violations else (mid, hi)
    measured = 0.5 * (lo + hi)
    compliant = _compliant_tip_angle(model)
    print(f'(g) grid {res} m: measured tip-over angle {measured:.2f} deg vs rigid statics '
          f'{tip:.2f} deg and the compliant-chassis prediction {compliant:.2f} deg')
    assert abs(measured - tip) <= 1.5
    assert abs(measured - compliant) <= 0.5
    d = plot_dir()
    if d is not None:
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(6, 3.5))
        for beta, r in out.items():
            ax.plot(r.log[:, 0], np.degrees(r.log[:, 5]), label=f'cross slope {beta:.1f} deg')
        ax.axhline(np.degrees(1.2), color='k', ls='--', lw=0.8, label='roll bound')
        ax.axhline(-np.degrees(1.2), color='k', ls='--', lw=0.8)
        ax.set_xlabel('t [s]')
        ax.set_ylabel('body roll [deg]')
        ax.set_title(f'(g) tip-over (static prediction {tip:.1f} deg)')
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(d / f'g_tipover_{res}.png', dpi=110)
        plt.close(fig)
