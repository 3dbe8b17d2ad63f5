"""Traction limit of the shipped tracking law ``kanayama_pi_v4``
(:func:`rover_kinoplan.planning.tracking.traction_limit`, ``planner.track_traction_limit``).

Exact cases on six wheels (order fl, fr, ml, mr, rl, rr; left = even indices). A wheel's
torque is bounded by its share of grip g_w = κ·μ_s·N_w·R; the excess goes to the wheels of
the same side whose torque has the same sign (or is 0) and is below their share, in
proportion to their headroom, as far as it goes; the rest is dropped. A wheel without a
share (off the ground, frictionless ground) is left out. Then through the whole law on a
real rover: within the shares, or without grip, it drives exactly as v3; past them, every
wheel gets exactly its share.
"""

import dataclasses

import numpy as np
import pytest

from rover_kinoplan import physics
from rover_kinoplan.config import KinoplanConfig
from rover_kinoplan.config.tracking import FORM_SPLIT, law_vector, tracking_law
from rover_kinoplan.physics.outputs import wheel_static_grip
from rover_kinoplan.planning.tracking import LW_FORM, LW_TRACTION, drive, traction_limit
from rover_kinoplan.types import Pose2D
from test.physics.physics_helpers import incline


def _limit(u, share, skip=None):
    u = np.array(u, dtype=float)
    skip = np.zeros(6, dtype=bool) if skip is None else np.array(skip, dtype=bool)
    traction_limit(u, np.array(share, dtype=float), skip)
    return u


def test_within_their_shares_the_torques_are_untouched():
    u = [5.0, -5.0, 7.5, -7.5, 9.0, -9.0]
    np.testing.assert_array_equal(_limit(u, [10.0] * 6), u)


def test_the_excess_moves_to_the_same_side_by_headroom_and_keeps_the_side_sum():
    # fl asks 12 with a share of 4: 8 too much; ml has 6 of headroom, rl 2: they take 6 and 2
    u = _limit([12.0, 1.0, 4.0, 1.0, 8.0, 1.0], [4.0, 10.0, 10.0, 10.0, 10.0, 10.0])
    np.testing.assert_allclose(u, [4.0, 1.0, 10.0, 1.0, 10.0, 1.0], rtol=0, atol=1e-12)
    # with 16 of headroom for 8 of excess each gets half of its headroom; left sum kept (24)
    u = _limit([12.0, 1.0, 2.0, 1.0, 2.0, 1.0], [4.0, 10.0, 10.0, 10.0, 10.0, 10.0])
    np.testing.assert_allclose(u, [4.0, 1.0, 6.0, 1.0, 6.0, 1.0], rtol=0, atol=1e-12)
    assert u[0::2].sum() == pytest.approx(16.0) and u[1::2].sum() == pytest.approx(3.0)


def test_what_the_side_cannot_take_is_dropped():
    # left: fl 12 (share 4) and rl 9 (share 5) too much by 12; ml has 3 of headroom
    u = _limit([12.0, 0.0, 7.0, 0.0, 9.0, 0.0], [4.0, 10.0, 10.0, 10.0, 5.0, 10.0])
    np.testing.assert_allclose(u, [4.0, 0.0, 10.0, 0.0, 5.0, 0.0], rtol=0, atol=1e-12)


def test_only_wheels_of_the_same_sign_and_side_take_it_over():
    # reversing turn: the front axle's torques have the other sign. fl +14 (share 9.7) has no
    # positive wheel on its side: its excess is dropped, not given to ml/rl (which pull the
    # other way) nor to the right side's fr (+, but the other side)
    u = _limit([14.0, -16.0, -17.0, 15.0, -17.0, 15.0], [9.7, 30.0, 30.0, 30.0, 30.0, 30.0])
    np.testing.assert_allclose(u, [9.7, -16.0, -17.0, 15.0, -17.0, 15.0], rtol=0, atol=1e-12)
    # negative torques: fr −12 (share 5) gives 7 to mr (−2, headroom 8)... mr is right (odd)
    u = _limit([0.0, -12.0, 0.0, -2.0, 0.0, 3.0], [9.0, 5.0, 9.0, 10.0, 9.0, 10.0])
    np.testing.assert_allclose(u, [0.0, -5.0, 0.0, -9.0, 0.0, 3.0], rtol=0, atol=1e-12)
    # a wheel at 0 torque has headroom of either sign
    u = _limit([0.0, -12.0, 0.0, 0.0, 0.0, 0.0], [9.0, 5.0, 9.0, 4.0, 9.0, 3.0])
    np.testing.assert_allclose(u, [0.0, -5.0, 0.0, -4.0, 0.0, -3.0], rtol=0, atol=1e-12)


def test_a_skipped_wheel_neither_gives_nor_takes():
    # ml is airborne (its rate matching owns its torque): kept, and takes none of fl's excess
    u = _limit([12.0, 0.0, 1.0, 0.0, 2.0, 0.0], [4.0, 10.0, 0.0, 10.0, 10.0, 10.0],
               skip=[False, False, True, False, False, False])
    np.testing.assert_allclose(u, [4.0, 0.0, 1.0, 0.0, 10.0, 0.0], rtol=0, atol=1e-12)


def test_a_wheel_without_grip_is_left_out():
    # rl stands on frictionless ground (share 0): it keeps its torque and takes none of fl's
    u = _limit([12.0, 0.0, 3.0, 0.0, 2.0, 0.0], [4.0, 10.0, 5.0, 10.0, 0.0, 10.0])
    np.testing.assert_allclose(u, [4.0, 0.0, 5.0, 0.0, 2.0, 0.0], rtol=0, atol=1e-12)
    u = [3.0, -3.0, 3.0, -3.0, 3.0, -3.0]
    np.testing.assert_array_equal(_limit(u, [0.0] * 6), u)


def test_on_by_default_and_read_into_the_law():
    cfg = KinoplanConfig()
    assert cfg.planner.track_traction_limit == 0.9
    assert law_vector(tracking_law(cfg))[LW_TRACTION] == 0.9
    off = dataclasses.replace(cfg, planner=dataclasses.replace(cfg.planner,
                                                                track_traction_limit=0.0))
    law = tracking_law(off)
    assert law['gains']['traction_limit'] == {'value': 0.0, 'unit': '-'}
    assert law_vector(law)[LW_TRACTION] == 0.0


def _drive_flat(mu, law, ticks=100, u0=5.0):
    cfg = KinoplanConfig()
    packed = incline(0.0, mu_s=mu, mu_k=0.75 * mu, sticky=mu > 0.0, res=0.05)
    model = physics.build_model(cfg.rover, cfg.physics)
    state = physics.init(model, packed, Pose2D(4.0, 4.0, 0.0))
    grip = [wheel_static_grip(model.P, state.xs, w) for w in range(6)]
    x, y, z, yaw, roll, pitch = state.pose()
    dt = cfg.physics.control_dt
    traj = np.zeros((ticks + 1, 15))
    traj[:, 0] = np.arange(ticks + 1) * dt
    traj[:, 1:7] = (x, y, z, yaw, roll, pitch)       # stand still: v_r = ω_r = 0
    traj[:ticks, 9:15] = u0
    log, _, _ = drive(model, packed, state, traj, law)
    return log, np.array(grip), cfg.rover.wheel_radius


def _laws(kappa):
    v4 = np.array(law_vector(tracking_law(KinoplanConfig())))
    v4[LW_TRACTION] = kappa
    v3 = v4.copy()
    v3[LW_FORM] = FORM_SPLIT
    return v4, v3


@pytest.mark.parametrize('mu', [0.0, 0.8])
def test_within_the_shares_or_without_grip_the_law_drives_as_v3(mu):
    v4, v3 = _laws(0.9)
    # μ 0: every share is 0, every wheel left out; μ_s 0.8: 5 N·m is far below every
    # wheel's share (0.9·0.8·N·0.2 with N ≈ 160 N: ≈ 23 N·m)
    log4, grip, radius = _drive_flat(mu, v4)
    log3, _, _ = _drive_flat(mu, v3)
    assert (grip > 100.0).all() if mu > 0 else (grip == 0.0).all()
    np.testing.assert_array_equal(log4, log3)
    assert np.abs(log4[0, 9:15]).min() == pytest.approx(5.0)


def test_kappa_zero_is_no_limit():
    # the same 20 N·m past every share: with κ 0 the law is v3's, bit for bit
    v4, v3 = _laws(0.0)
    log4, _, _ = _drive_flat(0.8, v4, ticks=30, u0=20.0)
    log3, _, _ = _drive_flat(0.8, v3, ticks=30, u0=20.0)
    np.testing.assert_array_equal(log4, log3)


def test_past_their_shares_all_wheels_get_exactly_their_share():
    # 20 N·m forward on every wheel against shares of 0.5·0.8·N·R ≈ 13 N·m: every wheel is
    # past its share and no wheel of either side has headroom of that sign
    v4, v3 = _laws(0.5)
    log4, grip, radius = _drive_flat(0.8, v4, ticks=3, u0=20.0)
    share = 0.5 * grip * radius
    assert (share < 20.0).all() and (share > 5.0).all()
    np.testing.assert_allclose(log4[0, 9:15], share, rtol=1e-12, atol=0.0)
    log3, _, _ = _drive_flat(0.8, v3, ticks=3, u0=20.0)
    np.testing.assert_array_equal(log3[0, 9:15], 20.0)
