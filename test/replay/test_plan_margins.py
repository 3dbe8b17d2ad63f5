"""plan_margins: the plan's own peak / bound figures that ~/plan_result carries."""

import numpy as np
import pytest

from rover_kinoplan.config import KinoplanConfig
from rover_kinoplan.results import plan_margins
from rover_kinoplan.types import TRAJECTORY_COLUMNS

COL = {n: i for i, n in enumerate(TRAJECTORY_COLUMNS)}


def test_margins_are_peak_over_bound():
    cfg = KinoplanConfig()
    rv, ph = cfg.rover, cfg.physics
    traj = np.zeros((4, len(TRAJECTORY_COLUMNS)))
    traj[:, COL['roll']] = [0.0, -0.25 * rv.roll_max, 0.1 * rv.roll_max, 0.0]      # peak |roll| = bound / 4
    traj[:, COL['pitch']] = [0.0, 0.0, 0.0, 0.5 * rv.pitch_max]
    yaw_limit = rv.yaw_rate_max * (1.0 + ph.speed_tolerance / rv.v_max)
    traj[:, COL['omega']] = [0.0, 0.75 * yaw_limit, -0.5 * yaw_limit, 0.0]
    traj[2, COL['u_mr']] = -0.9 * rv.u_max
    m = plan_margins(cfg, traj)
    assert m['roll'] == pytest.approx(0.25, abs=1e-12)
    assert m['pitch'] == pytest.approx(0.5, abs=1e-12)
    assert m['yaw_rate'] == pytest.approx(0.75, abs=1e-12)
    assert m['torque'] == pytest.approx(0.9, abs=1e-12)


def test_empty_trajectory_has_zero_margins():
    m = plan_margins(KinoplanConfig(), np.zeros((0, len(TRAJECTORY_COLUMNS))))
    assert m == {'roll': 0.0, 'pitch': 0.0, 'yaw_rate': 0.0, 'torque': 0.0}
