"""Planner parameters (docs/DESIGN.md §5): high-level A*, local 5D search, limits."""

from __future__ import annotations

from dataclasses import dataclass

from rover_kinoplan.config.schema import param


@dataclass(frozen=True)
class PlannerConfig:
    """Two-level planner settings (paper §4)."""

    time_limit: float = param(10.0, 's', 'wall-clock planning budget', lo=0.0, hi=3600.0,
                              lo_open=True)
    max_iterations: int = param(100_000, '-', 'bound on high-level expansions', lo=1,
                                hi=10_000_000)
    h_xy: float = param(0.5, 'm', 'neighbourhood radius h_xy of a high-level node', lo=0.01,
                        hi=10.0)
    h_theta: float = param(0.35, 'rad', 'neighbourhood half-width h_theta in yaw', lo=0.01,
                           hi=3.2)
    delta_t: float = param(3.0, 's', 'period Delta_T of one high-level extreme motion '
                           '(formerly planner.delta_T)', lo=0.1, hi=60.0)
    goal_tolerance_xy: float = param(0.5, 'm', 'goal reached within this distance', lo=0.0,
                                     hi=10.0, lo_open=True)
    goal_tolerance_theta: float = param(0.35, 'rad', 'goal reached within this yaw error',
                                        lo=0.0, hi=3.2, lo_open=True)
    goal_margin: float = param(0.6, '-', 'the search aims for this fraction of the goal '
                               'tolerances, so that a replay that drifts a little still ends '
                               'inside them', lo=0.05, hi=1.0)
    nominal_speed: float = param(0.4, 'm/s', 'nominal translation speed of the high-level '
                                 'extreme motions (<= rover.v_max)', lo=0.0, hi=20.0,
                                 lo_open=True)
    heuristic_weight: float = param(3.0, '-', 'weight of the cost-to-go heuristic in the '
                                    'high-level A* (1 = plain A*)', lo=1.0, hi=10.0)
    reversal_penalty: float = param(4.8, 'm', 'cost added to a high-level motion that '
                                    'reverses the direction of travel (a cusp, reached at '
                                    'rest)', lo=0.0, hi=1000.0)
    heuristic_reversal_cost: float = param(1.8, 'm', 'the high-level heuristic charges a '
                                           'route to the goal that drives backward this much '
                                           'more than its Reeds-Shepp length: min(Dubins, '
                                           'Reeds-Shepp + this); 0 = Reeds-Shepp alone',
                                           lo=0.0, hi=1000.0)
    goal_reach_factor: float = param(1.5, '-', 'the goal becomes a sub-goal when its '
                                     'straight-line distance is within this many motion '
                                     'lengths',
                                     lo=0.5, hi=10.0)
    cell_xy: float = param(0.4, 'm', 'edge delta_x of a local 5D cell in x and y', lo=0.02,
                           hi=5.0)
    cell_theta: float = param(0.25, 'rad', 'edge of a local cell in yaw', lo=0.01, hi=3.2)
    cell_v: float = param(0.1, 'm/s', 'edge of a local cell in translation speed', lo=0.005,
                          hi=5.0)
    cell_omega: float = param(0.2, 'rad/s', 'edge of a local cell in yaw rate', lo=0.005,
                              hi=5.0)
    domain_margin: float = param(1.0, 'm', 'half-width of the local domain around the '
                                 'parent-to-sub-goal canonical path', lo=0.05, hi=20.0)
    converge_tolerance: float = param(0.5, 'm', 'a CSC path counts as near the canonical '
                                      'path when its start lies within this distance of it',
                                      lo=0.01, hi=20.0)
    cells_per_subgoal: int = param(30, '-', 'local cell expansions allowed per sub-goal',
                                   lo=1, hi=1_000_000)
    # the shortcut pass after the search (planning/shortcut.py, issue 14 item 4)
    shortcut_tries: int = param(8, '-', 'local searches the shortcut pass after the search '
                                'may spend on candidate Dubins shortcuts of the plan (0 = '
                                'none; shortcut_goal_tries counts the manoeuvres into the goal)',
                                lo=0, hi=10_000)
    shortcut_min_saving: float = param(1.0, 'm', 'a shortcut is tried when it is estimated '
                                       'to save at least this much plan cost (driven length + '
                                       'reversal_penalty per reversal)', lo=0.0, hi=1000.0)
    shortcut_max_length: float = param(8.0, 'm', 'longest Dubins path the shortcut pass '
                                       'tries as one local search', lo=0.1, hi=1000.0)
    shortcut_cells_per_m: float = param(16.0, '1/m', 'local cell expansions of a shortcut '
                                        'search per metre of its Dubins path (at least '
                                        'cells_per_subgoal)', lo=0.1, hi=10_000.0)
    shortcut_goal_tries: int = param(4, '-', 'manoeuvres into the goal the shortcut pass '
                                     'tries after its Dubins shortcuts: shortest Reeds-Shepp '
                                     'paths with a cusp at 1, 1.3 and 1.6 rho_min from the '
                                     'links of the plan, driven piece by piece (0 = none)',
                                     lo=0, hi=10_000)
    robust_trials: int = param(0, '-', 'after a plan is found, drive it this many times in '
                               'perturbed worlds with its tracking law (the trials of '
                               '`verify`, another seed) and report the outcome with the plan '
                               '(result.json robustness, ~/plan_result); 0 = no check',
                               lo=0, hi=1000)
    robust_attempts: int = param(1, '-', 'with robust_trials > 0: plans tried in all; while '
                                 'the check finds the plan fragile (a trial failed), plan '
                                 'again with constraint_margin tightened by '
                                 'robust_margin_step each time and keep the plan with the '
                                 'most successful trials (1 = check only)', lo=1, hi=10)
    robust_margin_step: float = param(0.1, '-', 'how much each further robustness attempt '
                                      'tightens constraint_margin', lo=0.0, hi=0.9)
    threads: int = param(0, '-', 'local searches run at once: 1 = one at a time; n > 1 = the '
                         'next best sub-goals on the open list are searched ahead on n '
                         'threads in all (0 = min(2, CPU cores)); the plan does not depend '
                         'on it', lo=0, hi=64)
    n_accelerations: int = param(5, '-', 'nominal accelerations tried per cell expansion',
                                 lo=1, hi=9)
    rest_speed: float = param(0.05, 'm/s', 'at rest: |v| below this', lo=0.0, hi=5.0,
                              lo_open=True)
    rest_yaw_rate: float = param(0.05, 'rad/s', 'at rest: |omega| below this', lo=0.0,
                                 hi=5.0, lo_open=True)
    wheel_rate_gain: float = param(2.0, 'N*m*s/rad', 'wheel-rate feedback added to the '
                                   'inverse-dynamics torque to track the nominal profile',
                                   lo=0.0, hi=1e4)
    # Why 0.5 and not the bounds (4)-(8) themselves (7.8 m/s^2 and 11.8 rad/s^2 at mu_s
    # 0.8): a motion ends in the next 5D cell, and at a nominal acceleration a the speed
    # crosses a cell_v cell every cell_v / a seconds, so larger caps cut motions short and
    # the local searches grow (BENCHMARKS.md "Nominal acceleration caps": both caps at 1.0
    # give fig7_obstacles 2.3x the sim_steps, at 2.0 fig5/fig7/sand_crossing take 5-60x and
    # paths 1.2-2x longer)
    accel_max: float = param(0.5, 'm/s^2', 'cap on the magnitude of the nominal translation '
                             'accelerations (extremes of inequalities (4)-(5)); also the '
                             'braking rate of the desired-speed profile and of the velocity '
                             'cost of a cell; 0.5 measured best on the Table 1 tasks',
                             lo=0.01, hi=50.0)
    yaw_accel_max: float = param(0.5, 'rad/s^2', 'cap on the magnitude of the nominal yaw '
                                 'accelerations (extremes of inequality (8)); also the rate of '
                                 'the yaw-rate cost of a cell; 0.5 measured best with '
                                 'accel_max', lo=0.01, hi=50.0)
    torque_filter_time: float = param(0.01, 's', 'time constant of the low-pass filter on the '
                                      'terrain torque T_y fed to the inverse dynamics', lo=1e-4,
                                      hi=10.0)
    terrain_torque_gain: float = param(0.5, '-', 'weight beta of the terrain-torque term '
                                       '-beta*T_y of the inverse dynamics (1 = paper; with the '
                                       'PI loops beta = 1 spins the wheels up, see '
                                       'planning/control.py)', lo=0.0, hi=1.0)
    speed_gain: float = param(20.0, 'N*m*s/m', 'proportional gain of the body-speed tracking '
                              'torque (added to every wheel)', lo=0.0, hi=1e4)
    speed_gain_i: float = param(20.0, 'N*m/m', 'integral gain of the body-speed tracking torque',
                                lo=0.0, hi=1e4)
    yaw_gain: float = param(50.0, 'N*m*s/rad', 'proportional gain of the yaw-rate tracking '
                            'torque (right wheels +, left wheels -)', lo=0.0, hi=1e4)
    yaw_gain_i: float = param(100.0, 'N*m/rad', 'integral gain of the yaw-rate tracking torque',
                              lo=0.0, hi=1e4)
    feedback_form: str = param('torque', '-', 'how the local planner closes its body speed / '
                               'yaw-rate loop: "torque" = PI torques added to the inverse '
                               'dynamics (speed_gain, yaw_gain*); "rate" = PI corrections of '
                               'the wheel-rate reference the inverse dynamics tracks '
                               '(rate_*; experimental, measured worse: see '
                               'planning/control.py)',
                               choices=('torque', 'rate'))
    rate_speed_gain: float = param(1.0, '-', 'feedback_form "rate": body-speed correction of '
                                   'the wheel-rate reference per m/s of speed error', lo=0.0,
                                   hi=100.0)
    rate_speed_gain_i: float = param(2.0, '1/s', 'feedback_form "rate": integral gain of the '
                                     'body-speed correction', lo=0.0, hi=1000.0)
    rate_yaw_gain: float = param(1.0, '-', 'feedback_form "rate": yaw-rate correction of the '
                                 'wheel-rate reference per rad/s of yaw-rate error', lo=0.0,
                                 hi=100.0)
    rate_yaw_gain_i: float = param(2.0, '1/s', 'feedback_form "rate": integral gain of the '
                                   'yaw-rate correction', lo=0.0, hi=1000.0)
    rate_speed_correction_max: float = param(0.1, 'm/s', 'feedback_form "rate": bound on the '
                                             'body-speed correction (the longitudinal slip it '
                                             'may ask for)', lo=0.0, hi=10.0)
    rate_yaw_correction_max: float = param(0.3, 'rad/s', 'feedback_form "rate": bound on the '
                                           'yaw-rate correction', lo=0.0, hi=10.0)
    clearance_margin: float = param(0.05, 'm', 'the search keeps the body box this far from the '
                                    'terrain spheres and obstacle discs (the collision '
                                    'constraint of a replay checks 0)', lo=0.0, hi=1.0)
    constraint_margin: float = param(0.8, '-', 'the search checks slip velocities, roll and '
                                     'pitch against this fraction of their bounds',
                                     lo=0.1, hi=1.0)
    torque_slew_rate: float = param(1000.0, 'N*m/s', 'largest change rate of a planned wheel '
                                    'torque', lo=1.0, hi=1e6)
    torque_smoothing_time: float = param(0.0, 's', 'time constant of the first-order '
                                         'low-pass filter on every planned wheel torque (the '
                                         'feed-forward a drive follows); 0 = no filter',
                                         lo=0.0, hi=10.0)
    torque_smoothing_mode: str = param('wheel', '-', 'what torque_smoothing_time filters: '
                                       '"wheel" every wheel torque, "yaw" only the '
                                       'left/right difference of each axle (the speed part '
                                       'passes unfiltered)', choices=('wheel', 'yaw'))
    subgoal_retries: int = param(1, '-', 'times a neighbourhood whose sub-goal was not reached '
                                 'may be tried again from another parent', lo=0, hi=100)
    fallback: str = param('failed_motions', '-', 'when a reached node gets its fallback '
                          'motions (half length, turns at 2 rho_min, from the reached pose, '
                          'at half nominal_speed): "failed_motions" = those of a motion as '
                          'soon as it failed from there; "exhausted" = only when the open '
                          'list runs dry (every node gets all of them then, in both modes)',
                          choices=('failed_motions', 'exhausted'))
    fallback_penalty: float = param(2.4, 'm', 'cost added to the priority of a fallback motion '
                                    '(twice the default motion length nominal_speed x '
                                    'delta_t; measured: see BENCHMARKS.md "Fallback motions")',
                                    lo=0.0, hi=1000.0)
    integral_leak_time: float = param(1.0, 's', 'leak time constant of the body PI integrals '
                                      '(0 = no leak)', lo=0.0, hi=100.0)
    track_gain_x: float = param(0.5, '1/s', 'closed-loop replay: speed correction per metre '
                                'of along-track error', lo=0.0, hi=20.0)
    track_gain_y: float = param(2.0, '1/m^2', 'closed-loop replay: yaw-rate correction per '
                                'metre of cross-track error and m/s of speed', lo=0.0, hi=100.0)
    track_gain_theta: float = param(1.0, '1/s', 'closed-loop replay: yaw-rate correction per '
                                    'radian of heading error (sine)', lo=0.0, hi=20.0)
    track_traction_limit: float = param(0.9, '-', 'tracking law: share kappa of a wheel\'s '
                                        'static grip mu_s N R that its torque may use; the '
                                        'excess goes to the wheels of its side that pull the '
                                        'same way and have grip to spare; 0 = no limit',
                                        lo=0.0, hi=10.0)
