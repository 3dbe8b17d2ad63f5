# rover_kinoplan parameters: generated from rover_kinoplan/config (the schema).
# Regenerate with `python -m rover_kinoplan.config > params/rover_kinoplan.yaml`.
# Each comment: meaning [unit] range.
# /** applies to the node under any name (also after -r __node:=NAME).
/**:
  ros__parameters:
    rover:
      n_axles: 3  # number of wheeled axles (2 wheels each) [-] [2, 4]
      body_mass: 60.0  # main body mass [kg] (0, 2000]
      axle_mass: 12.0  # mass of one axle including its two wheels [kg] (0, 500]
      wheel_radius: 0.2  # wheel radius R [m] [0.02, 2]
      wheel_width: 0.12  # wheel width [m] [0.01, 1]
      wheel_inertia: 0.06  # spin inertia I_y of one wheel about its axle [kg*m^2] (0, 100]
      track: 0.8  # distance d between the left and right wheel centres [m] [0.1, 5]
      axle_spacing: 0.6  # distance between consecutive axles (L_r) [m] [0.1, 5]
      body_length: 1.0  # main body box length (collision shape) [m] [0.05, 10]
      body_width: 0.5  # main body box width (collision shape) [m] [0.05, 5]
      body_height: 0.25  # main body box height (collision shape) [m] [0.02, 5]
      body_clearance: 0.2  # height of the body box bottom above the axle centres [m] [-1, 5]
      u_max: 30.0  # wheel torque bound |u_i| <= u_max [N*m] (0, 10000]
      v_max: 0.5  # translation speed bound |v| <= V_max [m/s] (0, 20]
      phi_max: 0.35  # front axle yaw (steering) bound phi_max [rad] (0, 1.2]
      roll_max: 0.5  # body roll bound |roll| <= roll_max [rad] (0, 1.5]
      pitch_max: 0.5  # body pitch bound |pitch| <= pitch_max [rad] (0, 1.5]
    physics:
      dt: 0.001  # physics integration step delta_t [s] [1e-05, 0.01]
      control_dt: 0.01  # control tick: torques are zero-order held this long [s] [0.0001, 1]
      gravity: 9.81  # gravitational acceleration (along -z) [m/s^2] [0, 30]
      contact_stiffness: 200000.0  # penalty stiffness of wheel-terrain contact [N/m] [100, 100000000]
      contact_damping: 2000.0  # penalty damping of wheel-terrain contact [N*s/m] [0, 1000000]
      sticky_stiffness: 100000.0  # tangential spring of a sticky contact at the nominal wheel load (scales with the normal load) [N/m] [100, 100000000]
      sticky_damping: 500.0  # tangential damping of a sticky contact at the nominal wheel load (scales with the normal load) [N*s/m] [0, 1000000]
      slip_long_max: 0.15  # bound on longitudinal wheel slip velocity [m/s] (0, 10]
      slip_lat_max: 0.15  # bound on lateral wheel slip velocity [m/s] (0, 10]
      settle_time: 1.5  # simulated time used to settle the rover at a pose [s] [0, 30]
      stribeck_speed: 0.2  # Stribeck speed of sticky ground: a sliding contact has mu_static at the onset, falling to mu_kinetic over this slip speed [m/s] (0, 10]
      friction_reg_speed: 0.001  # regularisation speed of kinetic friction (force ramps linearly below it) [m/s] [1e-06, 0.1]
      pivot_stiffness_h: 200000.0  # horizontal stiffness of an axle pivot [N/m] [100, 100000000]
      pivot_damping_h: 2000.0  # horizontal damping of an axle pivot [N*s/m] [0, 1000000]
      pivot_stiffness_v: 6000.0  # vertical (suspension) stiffness of an axle pivot (preloaded with the body weight share) [N/m] [100, 100000000]
      pivot_damping_v: 400.0  # vertical damping of an axle pivot [N*s/m] [0, 1000000]
      roll_stiffness: 1500.0  # torsional stiffness of an axle roll joint [N*m/rad] [1, 10000000]
      roll_damping: 60.0  # torsional damping of an axle roll joint [N*m*s/rad] [0, 100000]
      pitch_stiffness: 3000.0  # torsional stiffness of an axle pitch joint [N*m/rad] [1, 10000000]
      pitch_damping: 80.0  # torsional damping of an axle pitch joint [N*m*s/rad] [0, 100000]
      yaw_stiffness: 20000.0  # torsional stiffness holding the yaw of the middle/rear axles [N*m/rad] [1, 10000000]
      yaw_damping: 150.0  # torsional damping of the yaw of the middle/rear axles [N*m*s/rad] [0, 100000]
      steer_stiffness: 20.0  # weak centring stiffness of the front axle yaw within +-phi_max [N*m/rad] [0, 1000000]
      steer_damping: 15.0  # damping of the front axle yaw [N*m*s/rad] [0, 100000]
      joint_limit_roll: 0.35  # axle roll travel relative to the body [rad] [0.01, 1.5]
      joint_limit_pitch: 0.5  # axle pitch travel relative to the body [rad] [0.01, 1.5]
      limit_stiffness: 20000.0  # stiffness of the joint-limit springs (roll, pitch, front yaw) [N*m/rad] [1, 10000000]
      contact_grace: 0.1  # one side may lose all wheel contact this long before contact_left/right is violated [s] [0, 5]
      speed_tolerance: 0.02  # tolerance added to V_max in the speed constraint [m/s] [0, 1]
    terrain:
      sphere_radius: 0.25  # radius of the terrain spheres (one per sample, tangent below the surface) [m] [0.01, 5]
      gap_oversample: 4  # fine samples per grid interval when measuring the sphere-envelope gap [-] [1, 16]
      mu_static: 0.8  # static friction of cells outside any region class [-] [0, 3]
      mu_kinetic: 0.6  # kinetic friction of cells outside any region class [-] [0, 3]
      max_cells: 4000000  # largest accepted grid (rows x columns) [-] [1, 100000000]
      disc_levels: 4  # levels of the hierarchical obstacle disc cover (level l >= 1 has up to 4^l discs) [-] [1, 8]
      cylinder_segments: 32  # sides of the polygon footprint of a cylinder [-] [6, 512]
    planner:
      time_limit: 10.0  # wall-clock planning budget [s] (0, 3600]
      max_iterations: 100000  # bound on high-level expansions [-] [1, 10000000]
      h_xy: 0.5  # neighbourhood radius h_xy of a high-level node [m] [0.01, 10]
      h_theta: 0.35  # neighbourhood half-width h_theta in yaw [rad] [0.01, 3.2]
      delta_t: 3.0  # period Delta_T of one high-level extreme motion (formerly planner.delta_T) [s] [0.1, 60]
      goal_tolerance_xy: 0.5  # goal reached within this distance [m] (0, 10]
      goal_tolerance_theta: 0.35  # goal reached within this yaw error [rad] (0, 3.2]
      goal_margin: 0.6  # the search aims for this fraction of the goal tolerances, so that a replay that drifts a little still ends inside them [-] [0.05, 1]
      nominal_speed: 0.4  # nominal translation speed of the high-level extreme motions (<= rover.v_max) [m/s] (0, 20]
      heuristic_weight: 3.0  # weight of the Reeds-Shepp heuristic in the high-level A* (1 = admissible A*) [-] [1, 10]
      reversal_penalty: 4.8  # cost added to a high-level motion that reverses the direction of travel (a cusp, reached at rest) [m] [0, 1000]
      goal_reach_factor: 1.5  # the goal becomes a sub-goal when its Reeds-Shepp distance is within this many motion lengths [-] [0.5, 10]
      cell_xy: 0.4  # edge delta_x of a local 5D cell in x and y [m] [0.02, 5]
      cell_theta: 0.25  # edge of a local cell in yaw [rad] [0.01, 3.2]
      cell_v: 0.1  # edge of a local cell in translation speed [m/s] [0.005, 5]
      cell_omega: 0.2  # edge of a local cell in yaw rate [rad/s] [0.005, 5]
      domain_margin: 1.0  # half-width of the local domain around the parent-to-sub-goal canonical path [m] [0.05, 20]
      converge_tolerance: 0.5  # a CSC path counts as near the canonical path when its start lies within this distance of it [m] [0.01, 20]
      cells_per_subgoal: 30  # local cell expansions allowed per sub-goal [-] [1, 1000000]
      threads: 0  # local searches run at once: 1 = one at a time; n > 1 = the next best sub-goals on the open list are searched ahead on n threads in all (0 = min(2, CPU cores)); the plan does not depend on it [-] [0, 64]
      n_accelerations: 5  # nominal accelerations tried per cell expansion [-] [1, 9]
      rest_speed: 0.05  # at rest: |v| below this [m/s] (0, 5]
      rest_yaw_rate: 0.05  # at rest: |omega| below this [rad/s] (0, 5]
      wheel_rate_gain: 2.0  # wheel-rate feedback added to the inverse-dynamics torque to track the nominal profile [N*m*s/rad] [0, 10000]
      accel_max: 0.5  # cap on the magnitude of the nominal translation accelerations (extremes of inequalities (4)-(5)) [m/s^2] [0.01, 50]
      yaw_accel_max: 0.5  # cap on the magnitude of the nominal yaw accelerations (extremes of inequality (8)) [rad/s^2] [0.01, 50]
      torque_filter_time: 0.01  # time constant of the low-pass filter on the terrain torque T_y fed to the inverse dynamics [s] [0.0001, 10]
      terrain_torque_gain: 0.5  # weight beta of the terrain-torque term -beta*T_y of the inverse dynamics (1 = paper) [-] [0, 1]
      speed_gain: 20.0  # proportional gain of the body-speed tracking torque (added to every wheel) [N*m*s/m] [0, 10000]
      speed_gain_i: 20.0  # integral gain of the body-speed tracking torque [N*m/m] [0, 10000]
      yaw_gain: 50.0  # proportional gain of the yaw-rate tracking torque (right wheels +, left wheels -) [N*m*s/rad] [0, 10000]
      yaw_gain_i: 100.0  # integral gain of the yaw-rate tracking torque [N*m/rad] [0, 10000]
      clearance_margin: 0.05  # the search keeps the body box this far from the terrain spheres and obstacle discs (the collision constraint of a replay checks 0) [m] [0, 1]
      constraint_margin: 0.8  # the search checks slip velocities, roll and pitch against this fraction of their bounds [-] [0.1, 1]
      torque_slew_rate: 1000.0  # largest change rate of a planned wheel torque [N*m/s] [1, 1000000]
      subgoal_retries: 1  # times a neighbourhood whose sub-goal was not reached may be tried again from another parent [-] [0, 100]
      integral_leak_time: 1.0  # leak time constant of the body PI integrals (0 = no leak) [s] [0, 100]
      track_gain_x: 0.5  # closed-loop replay: speed correction per metre of along-track error [1/s] [0, 20]
      track_gain_y: 2.0  # closed-loop replay: yaw-rate correction per metre of cross-track error and m/s of speed [1/m^2] [0, 100]
      track_gain_theta: 1.0  # closed-loop replay: yaw-rate correction per radian of heading error (sine) [1/s] [0, 20]
    node:
      global_frame: 'map'  # frame_id every request and terrain must use [-] any, read-only
      default_scenario: 'fig5_slippery'  # built-in scenario (or scenario file) served until a terrain arrives; empty = none [-] any
      terrain_reliability: 'reliable'  # reliability of the ~/terrain subscription; best_effort also hears SensorDataQoS publishers [-] {reliable, best_effort}, read-only
      terrain_durability: 'volatile'  # durability of the ~/terrain subscription; transient_local also gets a latched cloud published before the node started, but no longer hears volatile publishers [-] {volatile, transient_local}, read-only
      traversability_reliability: 'reliable'  # reliability of the ~/traversability subscription [-] {reliable, best_effort}, read-only
      traversability_durability: 'transient_local'  # durability of the ~/traversability subscription (transient_local as nav2 map_server and costmaps publish; volatile also hears default-QoS publishers) [-] {transient_local, volatile}, read-only
      terrain_resolution: 0.1  # bin size for unorganised terrain clouds [m] [0.01, 10]
      max_terrain_cells: 1000000  # terrain messages with more cells are rejected [-] [1, 100000000]
      service_queue_depth: 100  # depth of the ~/get_plan service queue [-] [1, 10000], read-only
      progress_rate: 2.0  # rate of ~/progress while planning [Hz] [0.1, 100]
      diagnostics_period: 1.0  # period of /diagnostics [s] [0.05, 60]
      executor_threads: 6  # threads of the MultiThreadedExecutor (planning, BUSY answers, terrain ingest, timers) [-] [3, 64], read-only
      trajectory_effort: true  # also publish the planned torques [N*m] on ~/wheel_effort_trajectory (effort only, for torque-level controllers); ~/wheel_trajectory never carries effort [-] {true, false}
      execute_on_plan: false  # publish the trajectory (stamped now) right after each successful plan; false: only ~/execute publishes it [-] {true, false}
      wheel_joint_names: ['wheel_fl_joint', 'wheel_fr_joint', 'wheel_ml_joint', 'wheel_mr_joint', 'wheel_rl_joint', 'wheel_rr_joint']  # joint names of the wheels, front to rear, left then right (2 * rover.n_axles) [-] string array
      joint_states_topic: '/joint_states'  # sensor_msgs/JointState topic giving the current wheel angles the trajectory continues from [-] any, read-only
      tree_marker_limit: 20000  # most region cells drawn in ~/search_tree [-] [0, 1000000]
      max_region_classes: 256  # most distinct property combinations (region classes) in one terrain cloud [-] [1, 65535]
      quaternion_tolerance: 0.001  # largest accepted | |q| - 1 | of a request orientation [-] [1e-09, 0.5]
      precompile: true  # run a short warm-up plan at start-up so the first request does not pay the one-time numba compile [-] {true, false}, read-only
