# rover_kinoplan parameters: generated from rover_kinoplan/config (the schema).
# Regenerate with `python -m rover_kinoplan.config > params/rover_kinoplan.yaml`.
# Each comment: meaning [unit] range.
rover_kinoplan:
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
      sticky_stiffness: 100000.0  # tangential spring of a sticky contact [N/m] [100, 100000000]
      sticky_damping: 1000.0  # tangential damping of a sticky contact [N*s/m] [0, 1000000]
      slip_long_max: 0.15  # bound on longitudinal wheel slip velocity [m/s] (0, 10]
      slip_lat_max: 0.15  # bound on lateral wheel slip velocity [m/s] (0, 10]
      settle_time: 1.5  # simulated time used to settle the rover at a pose [s] [0, 30]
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
      seed: 0  # seed of every random choice (planning is deterministic) [-] [0, 2147483647]
      h_xy: 0.5  # neighbourhood radius h_xy of a high-level node [m] [0.01, 10]
      h_theta: 0.35  # neighbourhood half-width h_theta in yaw [rad] [0.01, 3.2]
      delta_T: 3.0  # period Delta_T of one high-level extreme motion [s] [0.1, 60]
      goal_tolerance_xy: 0.5  # goal reached within this distance [m] (0, 10]
      goal_tolerance_theta: 0.35  # goal reached within this yaw error [rad] (0, 3.2]
    node:
      global_frame: 'map'  # frame_id every request and terrain must use [-] any, read-only
      default_scenario: 'fig5_slippery'  # built-in scenario (or scenario file) served until a terrain arrives; empty = none [-] any
      terrain_qos: 'transient_local'  # durability of the ~/terrain subscription [-] {transient_local, volatile}, read-only
      terrain_resolution: 0.1  # bin size for unorganised terrain clouds [m] [0.01, 10]
      max_terrain_cells: 1000000  # terrain messages with more cells are rejected [-] [1, 100000000]
      service_queue_depth: 100  # depth of the ~/get_plan service queue [-] [1, 10000], read-only
      progress_rate: 2.0  # rate of ~/progress while planning [Hz] [0.1, 100]
      diagnostics_period: 1.0  # period of /diagnostics [s] [0.05, 60]
