"""Traction control of the shipped tracking law: how the body feedback is shared out to the
wheels (:func:`rover_kinoplan.planning.tracking.feedback_shares`).

Exact cases on six wheels (order fl, fr, ml, mr, rl, rr). The speed loop's common torque u_c
must keep its sum n·u_c and the yaw-rate loop's differential torque u_d must stay a pure yaw
torque (zero sum). ``kanayama_pi_v2`` shared (u_c ± u_d) out over all gripping wheels together:
with wheels of one sign group cut off the yaw correction became thrust. That is what drove a
perturbed narrow_passage trial forwards at 0.8 m/s against a reversing reference
(BENCHMARKS.md "Tracking law v3"). v3 shares u_d out within each sign group.
"""

import numpy as np
import pytest

from rover_kinoplan.planning.tracking import feedback_shares

N = 6
#: sign of the yaw-rate loop's torque per wheel: right +, left −; the front axle's reversed
#: while reversing (its passive yaw steers it the other way)
SIGN_FWD = np.array([-1.0, 1.0, -1.0, 1.0, -1.0, 1.0])
SIGN_REV = np.array([1.0, -1.0, -1.0, 1.0, -1.0, 1.0])


def _share(uc, ud, front, cap, split):
    out = np.full(N, 123.0)
    ok = feedback_shares(uc, ud, front, np.asarray(cap, dtype=float), split, out)
    return ok, out


@pytest.mark.parametrize('split', [True, False])
@pytest.mark.parametrize('front, sign', [(1.0, SIGN_FWD), (-1.0, SIGN_REV)])
def test_equal_grip_gives_every_wheel_uc_plus_its_sign_times_ud(split, front, sign):
    ok, out = _share(1.5, 2.0, front, [40.0] * N, split)
    assert ok
    np.testing.assert_allclose(out, 1.5 + 2.0 * sign, rtol=0, atol=1e-12)


@pytest.mark.parametrize('split', [True, False])
def test_the_common_part_keeps_its_sum_and_goes_by_grip(split):
    cap = np.array([10.0, 20.0, 30.0, 40.0, 0.0, 50.0])     # rl slipping past the cut-off
    ok, out = _share(2.0, 0.0, 1.0, cap, split)
    assert out.sum() == pytest.approx(N * 2.0, rel=1e-12)
    np.testing.assert_allclose(out, 2.0 * N * cap / cap.sum(), rtol=1e-12)
    assert out[4] == 0.0


def test_v3_keeps_the_yaw_correction_a_pure_yaw_torque_with_a_wheel_cut_off():
    # reversing; fr (a − wheel while reversing) slips past the cut-off
    cap = [40.0, 0.0, 40.0, 40.0, 40.0, 40.0]
    ok, out = _share(0.0, 3.0, -1.0, cap, True)
    assert out.sum() == pytest.approx(0.0, abs=1e-12)          # no thrust
    # the yaw torque asked for, n·u_d, is still made: each group carries (n/2)·u_d
    assert (SIGN_REV * out).sum() == pytest.approx(N * 3.0, rel=1e-12)
    # the − group's (n/2)·u_d now on ml and rl alone; the + group as with equal grip
    np.testing.assert_allclose(out, [3.0, 0.0, -4.5, 3.0, -4.5, 3.0], rtol=1e-12)


def test_v2_turned_the_same_yaw_correction_into_thrust():
    cap = [40.0, 0.0, 40.0, 40.0, 40.0, 40.0]
    ok, out = _share(0.0, 3.0, -1.0, cap, False)
    # Σ = n/Σc · Σ c_w s_w u_d = 6/200 · (40·(1 − 1 + 1 − 1 + 1)) · 3 = 3.6 N·m of thrust,
    # forwards, for a rover told to reverse and turn
    assert out.sum() == pytest.approx(3.6, rel=1e-12)


@pytest.mark.parametrize('split, thrust', [(True, 0.0), (False, -6.0 * 2.0)])
def test_a_whole_group_cut_off(split, thrust):
    # driving forwards, every right wheel slipping: no yaw torque can be made
    cap = [40.0, 0.0, 40.0, 0.0, 40.0, 0.0]
    ok, out = _share(1.0, 2.0, 1.0, cap, split)
    assert ok
    # v3 drops u_d (it would only be thrust) and keeps the common part on the left wheels;
    # v2 put −u_d on the left wheels too: −(n/3·3)·u_d = −6·2 N·m of thrust backwards
    assert out.sum() == pytest.approx(N * 1.0 + thrust, rel=1e-12)
    assert (out[1::2] == 0.0).all()


@pytest.mark.parametrize('split', [True, False])
def test_no_grip_anywhere_shares_nothing(split):
    ok, out = _share(1.0, 2.0, 1.0, [0.0] * N, split)
    assert not ok
    assert (out == 123.0).all()
