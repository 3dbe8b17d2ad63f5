"""``bench.law_sweep``: planner overrides and the tally of why the local motions ended."""

import json

from rover_kinoplan.bench import law_sweep
from rover_kinoplan.physics.layout import VIOLATION_NAMES
from rover_kinoplan.planning import motion

REASONS = {'none', 'domain', 'backup', 'diverging', 'straying', 'ticks', *VIOLATION_NAMES}


def test_why_names_cover_the_end_conditions_and_the_violations():
    assert motion.why_name(motion.WHY_NONE) == 'none'
    assert motion.why_name(motion.WHY_TICKS) == 'ticks'
    assert [motion.why_name(motion.WHY_VIOLATION + k) for k in range(len(VIOLATION_NAMES))] \
        == list(VIOLATION_NAMES)


def test_rate_form_plans_the_tiny_scenario_and_counts_motion_ends(tiny_scenario, capsys):
    # (a generous budget: the first plan of a session may compile the kernels)
    over = {'feedback_form': 'rate', 'terrain_torque_gain': 1.0, 'wheel_rate_gain': 0.5}
    assert law_sweep.main(['--set', json.dumps(over), '--time-limit', '600',
                           str(tiny_scenario)]) == 0
    row = json.loads(capsys.readouterr().out.strip())
    assert row['overrides'] == over and row['status'] == 'SUCCESS' and row['sim_steps'] > 0
    assert set(row['motion_ends']) <= REASONS and sum(row['motion_ends'].values()) > 0
    # the counting wrapper is removed again
    assert motion.simulate_motion is law_sweep.motion.simulate_motion
    assert motion.simulate_motion.__name__ == 'simulate_motion'


def test_yaw_smoothing_plans_the_tiny_scenario_with_a_smooth_difference(tiny_scenario, capsys):
    over = {'torque_smoothing_time': 0.08, 'torque_smoothing_mode': 'yaw'}
    assert law_sweep.main(['--set', json.dumps(over), '--time-limit', '600',
                           str(tiny_scenario)]) == 0
    row = json.loads(capsys.readouterr().out.strip())
    assert row['status'] == 'SUCCESS' and row['overrides'] == over
    assert row['lr_swing_rate_max'] >= 0.0 and row['torque_tv_max'] >= 0.0
