"""Anti-spin of the shipped tracking law on wheels without grip or off the ground
(``kanayama_pi_v4``, whose anti-spin is v2's).

On frictionless ground no wheel has grip, so the law's feedback share is zero (C = 0) and
only the feed-forward and the anti-spin term act: a clean view of the anti-spin loop. A
constant forward feed-forward torque spins every wheel up. v2 eases the torque of a wheel
whose tick-mean slip passed s_a, to zero at s_a + w_a, so the applied torque stays between 0
and the feed-forward and the slip stops growing. v1 added K_a·s̄ against the slip: with
K_a = 100 N·m·s/m the loop gain on a free wheel is K_a·R·T/I_y = 3.3 per tick, and with one
tick of feedback delay the torque rings between the saturations (the limit cycle that made
perturbed verify trials lose their plan, BENCHMARKS.md "Tracking law v2").

Off the ground a wheel's tick-mean slip is 0, so easing cannot act; v2 then matches the
wheel's spin rate to the ground speed. Dropped from 0.3 m, the wheels land turning at the
rover's speed (0) instead of spun up by the feed-forward.
"""

import numpy as np
import pytest

from rover_kinoplan import physics
from rover_kinoplan.config import KinoplanConfig
from rover_kinoplan.config.tracking import (ANTI_SPIN_GAIN, FORM_ADD, FORM_EASE, FORM_SPLIT,
                                            FORM_TRACTION, TRACKING_LAW_NAME, TRACKING_LAW_V1,
                                            TRACKING_LAW_V2, TRACKING_LAW_V3, law_vector,
                                            tracking_law)
from rover_kinoplan.errors import KinoplanError
from rover_kinoplan.physics.layout import P_N_AXLES, P_OFF_SPIN, RB, RB_P, S_AXLE, S_BODY
from rover_kinoplan.physics.outputs import wheel_in_contact
from rover_kinoplan.planning.tracking import (LW_AIR, LW_FORM, LW_SPIN, LW_SPIN_GAIN,
                                              LW_TRACTION, LW_UMAX, drive)
from rover_kinoplan.types import Pose2D
from test.physics.physics_helpers import incline

U0 = 5.0          # feed-forward torque on every wheel [N·m]
TICKS = 200       # 2 s at the 10 ms control tick


@pytest.fixture(scope='module')
def ice():
    cfg = KinoplanConfig()
    packed = incline(0.0, mu_s=0.0, mu_k=0.0, sticky=False, res=0.05)
    model = physics.build_model(cfg.rover, cfg.physics)
    return cfg, model, packed


def _drive(ice, form, *, lift=0.0, air=None, ticks=TICKS):
    cfg, model, packed = ice
    state = physics.init(model, packed, Pose2D(4.0, 4.0, 0.0))
    x, y, z, yaw, roll, pitch = state.pose()
    for o in [S_BODY] + [S_AXLE + RB * a for a in range(int(model.P[P_N_AXLES]))]:
        state.xs[o + RB_P + 2] += lift           # the whole rover, lifted
    dt = cfg.physics.control_dt
    traj = np.zeros((ticks + 1, 15))
    traj[:, 0] = np.arange(ticks + 1) * dt
    traj[:, 1:7] = (x, y, z, yaw, roll, pitch)       # stand still: v_r = ω_r = 0
    traj[:ticks, 9:15] = U0
    law = np.array(law_vector(tracking_law(cfg)))
    law[LW_FORM] = form
    if form == FORM_ADD:
        law[LW_SPIN_GAIN] = ANTI_SPIN_GAIN
    if air is not None:
        law[LW_AIR] = air
    log, found, peaks = drive(model, packed, state, traj, law, delay=1)
    if lift:
        return cfg, model, state
    return cfg, law, log[:ticks, 9:15], peaks


def test_v2_eases_a_spinning_wheel_and_never_reverses_its_torque(ice):
    cfg, law, u, peaks = _drive(ice, FORM_EASE)
    # the torque is only ever taken away: 0 <= u <= U0 on every wheel at every tick
    assert u.min() >= 0.0 and u.max() <= U0 + 1e-12
    assert (u[0] == U0).all()                         # no slip yet: the full feed-forward
    assert (u[-50:] == 0.0).all()                     # spun up past s_a + w_a: none left
    # the slip stops within one tick's spin-up (U0·R·T/I_y) beyond where the torque is zero,
    # plus one more for the tick of delay
    rv = cfg.rover
    step = U0 * rv.wheel_radius * cfg.physics.control_dt / rv.wheel_inertia
    assert peaks['tick_mean_long'] <= law[LW_SPIN] + law[LW_SPIN_GAIN] + 2.0 * step


def test_v1_rings_between_the_saturations_on_the_same_wheels(ice):
    cfg, law, u, peaks = _drive(ice, FORM_ADD)
    umax = law[LW_UMAX]
    assert u.min() == -umax and u.max() == umax
    # still swinging at the end: sign changes of every wheel's torque in the last second
    flips = (np.diff(np.sign(u[-100:]), axis=0) != 0).sum(axis=0)
    assert (flips >= 10).all(), flips


def test_law_vector_reads_all_four_versions():
    cfg = KinoplanConfig()
    law = tracking_law(cfg)
    assert law['name'] == TRACKING_LAW_NAME == 'kanayama_pi_v4'
    vec = law_vector(law)
    assert vec[LW_FORM] == FORM_TRACTION and vec[LW_AIR] == 0.3 and vec[LW_TRACTION] == 0.9
    assert law['gains']['traction_limit'] == {'value': 0.9, 'unit': '-'}
    # older plans' result.json: v3 and v2 have the same parameters but the traction limit
    # (read as 0: not applied), and differ from each other only in the form
    v3_gains = {k: g for k, g in law['gains'].items() if k != 'traction_limit'}
    for name, form in ((TRACKING_LAW_V3, FORM_SPLIT), (TRACKING_LAW_V2, FORM_EASE)):
        older = law_vector({'name': name, 'gains': v3_gains})
        assert older[LW_FORM] == form and older[LW_TRACTION] == 0.0
        assert older[:LW_TRACTION] == vec[:LW_TRACTION] and len(older) == len(vec)
    with pytest.raises(KinoplanError, match='traction_limit'):
        law_vector({'name': TRACKING_LAW_NAME, 'gains': v3_gains})
    assert len(vec) == LW_FORM + 1
    assert vec[LW_SPIN_GAIN] == law['gains']['anti_spin_width']['value'] == pytest.approx(
        0.9 * cfg.physics.slip_long_max)
    assert law['gains']['anti_spin_width']['unit'] == 'm/s' and 'anti_spin_gain' not in law[
        'gains']
    # an older plan's result.json: v1 with its anti_spin_gain in the same slot
    gains = dict(v3_gains)
    del gains['anti_spin_width']
    gains['anti_spin_gain'] = {'value': 100.0, 'unit': 'N*m*s/m'}
    del gains['airborne_rate_gain']                  # v1 has no airborne term
    old = law_vector({'name': TRACKING_LAW_V1, 'equations': law['equations'], 'gains': gains})
    assert old[LW_FORM] == FORM_ADD and old[LW_SPIN_GAIN] == 100.0 and old[LW_AIR] == 0.0
    assert old[LW_TRACTION] == 0.0
    assert len(old) == len(vec)
    assert old[:LW_SPIN_GAIN] == vec[:LW_SPIN_GAIN] and old[LW_SPIN_GAIN + 1:LW_AIR] == vec[
        LW_SPIN_GAIN + 1:LW_AIR]
    with pytest.raises(KinoplanError, match='anti_spin_width'):
        law_vector({'name': TRACKING_LAW_NAME, 'gains': gains})
    with pytest.raises(KinoplanError, match="unknown law 'kanayama_pi_v9'"):
        law_vector({'name': 'kanayama_pi_v9', 'gains': law['gains']})
    with pytest.raises(KinoplanError, match='unknown law'):
        law_vector('kanayama_pi_v4')


def test_v2_matches_an_airborne_wheels_rate_to_the_ground_speed(ice):
    # a 0.3 m drop lasts about 0.25 s; stop while every wheel is still off the ground
    ticks = 20
    rates = {}
    for air in (0.0, 0.3):
        cfg, model, state = _drive(ice, FORM_EASE, lift=0.3, air=air, ticks=ticks)
        nw = 2 * int(model.P[P_N_AXLES])
        assert not any(wheel_in_contact(model.P, state.xs, w) for w in range(nw))
        osp = int(model.P[P_OFF_SPIN])
        rates[air] = np.array([state.xs[osp + 2 * w + 1] for w in range(nw)])
    rv = cfg.rover
    # without the term the feed-forward spins every free wheel up at U0/I_y for 0.2 s; with it
    # the rate stays near the ground speed (0)
    spun = U0 / rv.wheel_inertia * ticks * cfg.physics.control_dt
    assert rates[0.0] == pytest.approx(np.full(len(rates[0.0]), spun), rel=0.02)
    # the first tick (before any feedback) spins it up by U0·T/I_y; the loop then halves
    # that every ~2 ticks
    first = U0 / rv.wheel_inertia * cfg.physics.control_dt
    assert np.abs(rates[0.3]).max() < 0.05 * first
