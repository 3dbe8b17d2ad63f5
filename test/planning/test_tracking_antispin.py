"""Anti-spin of the shipped tracking law on wheels without grip (``kanayama_pi_v2``).

On frictionless ground no wheel has grip, so the law's feedback share is zero (C = 0) and
only the feed-forward and the anti-spin term act: a clean view of the anti-spin loop. A
constant forward feed-forward torque spins every wheel up. v2 eases the torque of a wheel
whose tick-mean slip passed s_a, to zero at s_a + w_a, so the applied torque stays between 0
and the feed-forward and the slip stops growing. v1 added K_a·s̄ against the slip: with
K_a = 100 N·m·s/m the loop gain on a free wheel is K_a·R·T/I_y = 3.3 per tick, and with one
tick of feedback delay the torque rings between the saturations (the limit cycle that made
perturbed verify trials lose their plan, BENCHMARKS.md "Anti-spin").
"""

import numpy as np
import pytest

from rover_kinoplan import physics
from rover_kinoplan.config import KinoplanConfig
from rover_kinoplan.config.tracking import (ANTI_SPIN_GAIN, FORM_ADD, FORM_EASE,
                                            TRACKING_LAW_NAME, TRACKING_LAW_V1, law_vector,
                                            tracking_law)
from rover_kinoplan.errors import KinoplanError
from rover_kinoplan.planning.tracking import LW_FORM, LW_SPIN, LW_SPIN_GAIN, LW_UMAX, drive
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


def _drive(ice, form):
    cfg, model, packed = ice
    state = physics.init(model, packed, Pose2D(4.0, 4.0, 0.0))
    x, y, z, yaw, roll, pitch = state.pose()
    dt = cfg.physics.control_dt
    traj = np.zeros((TICKS + 1, 15))
    traj[:, 0] = np.arange(TICKS + 1) * dt
    traj[:, 1:7] = (x, y, z, yaw, roll, pitch)       # stand still: v_r = ω_r = 0
    traj[:TICKS, 9:15] = U0
    law = np.array(law_vector(tracking_law(cfg)))
    law[LW_FORM] = form
    if form == FORM_ADD:
        law[LW_SPIN_GAIN] = ANTI_SPIN_GAIN
    log, found, peaks = drive(model, packed, state, traj, law, delay=1)
    return cfg, law, log[:TICKS, 9:15], peaks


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


def test_law_vector_reads_both_versions():
    cfg = KinoplanConfig()
    law = tracking_law(cfg)
    assert law['name'] == TRACKING_LAW_NAME == 'kanayama_pi_v2'
    vec = law_vector(law)
    assert vec[LW_FORM] == FORM_EASE
    assert vec[LW_SPIN_GAIN] == law['gains']['anti_spin_width']['value'] == pytest.approx(
        0.9 * cfg.physics.slip_long_max)
    assert law['gains']['anti_spin_width']['unit'] == 'm/s' and 'anti_spin_gain' not in law[
        'gains']
    # an older plan's result.json: v1 with its anti_spin_gain in the same slot
    gains = dict(law['gains'])
    del gains['anti_spin_width']
    gains['anti_spin_gain'] = {'value': 100.0, 'unit': 'N*m*s/m'}
    old = law_vector({'name': TRACKING_LAW_V1, 'equations': law['equations'], 'gains': gains})
    assert old[LW_FORM] == FORM_ADD and old[LW_SPIN_GAIN] == 100.0
    assert old[:LW_SPIN_GAIN] == vec[:LW_SPIN_GAIN] and old[LW_SPIN_GAIN + 1:LW_FORM] == vec[
        LW_SPIN_GAIN + 1:LW_FORM]
    with pytest.raises(KinoplanError, match='anti_spin_width'):
        law_vector({'name': TRACKING_LAW_NAME, 'gains': gains})
    with pytest.raises(KinoplanError, match="unknown law 'kanayama_pi_v9'"):
        law_vector({'name': 'kanayama_pi_v9', 'gains': law['gains']})
    with pytest.raises(KinoplanError, match='unknown law'):
        law_vector('kanayama_pi_v2')
