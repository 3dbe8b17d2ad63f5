# rover_kinoplan node interface contract (DESIGN §6). Loaded and validated at start-up by
# rover_kinoplan/ros/interfaces.py: every topic/service name, type and QoS the node uses
# comes from here. Names starting with "~/" are private to the node (/rover_kinoplan/...).
#
# Any qos value may name a node parameter instead of a fixed value:
# "param:node.terrain_durability", "param:node.service_queue_depth", ...; so may a name
# ("param:node.joint_states_topic").
version: 1
node: rover_kinoplan

frames:
  global: param:node.global_frame
  rule: >-
    Every request pose (start, goal), every terrain cloud and traversability grid must carry
    header.frame_id equal to the global frame parameter; an empty or different frame_id is
    rejected (requests: error_code 202; maps: rejected, previous terrain kept). Every published
    message is stamped in the global frame (JointTrajectory: joint space, frame_id empty).

services:
  get_plan:
    # advertised only once the planner kernels are compiled (node.precompile), so a client's
    # wait_for_service returns when a request can be served; /diagnostics says "compiling"
    name: ~/get_plan
    type: nav_msgs/srv/GetPlan
    qos: {depth: param:node.service_queue_depth, reliability: reliable, durability: volatile}
    fields:
      request: [start (PoseStamped), goal (PoseStamped), tolerance (float32, m, relaxes goal x/y)]
      response: >-
        plan (nav_msgs/Path); empty poses = failure, the error code and message are published
        on ~/plan_result (its goal_stamp value echoes goal.header.stamp for correlation)
  cancel:
    name: ~/cancel
    type: std_srvs/srv/Trigger
    qos: {depth: 10, reliability: reliable, durability: volatile}
    fields:
      response: [success (a plan was running and is being cancelled), message]
  execute:
    name: ~/execute
    type: std_srvs/srv/Trigger
    qos: {depth: 10, reliability: reliable, durability: volatile}
    fields:
      response: >-
        success true: the last plan's ~/wheel_trajectory (and ~/wheel_effort_trajectory)
        was published, stamped now; false with the reason when there is no plan (none yet,
        the last request failed or a plan is being made) or the terrain changed since it was
        planned

publishers:
  plan:
    name: ~/plan
    type: nav_msgs/msg/Path
    qos: {depth: 1, reliability: reliable, durability: transient_local}
    fields: >-
      header.stamp = trajectory start time; poses[k].header.stamp = start + t_k (planned
      time); position x, y from the plan, z = terrain height; orientation = yaw quaternion
  wheel_trajectory:
    name: ~/wheel_trajectory
    type: trajectory_msgs/msg/JointTrajectory
    # volatile: a controller that connects or restarts later never receives an old trajectory;
    # published only on ~/execute, or after each successful plan with node.execute_on_plan
    qos: {depth: 1, reliability: reliable, durability: volatile}
    fields: >-
      for a stock joint_trajectory_controller (no effort field); joint_names =
      node.wheel_joint_names; header.stamp = publication time (start now); per control tick:
      positions [rad] continuing from the wheels' angles on node.joint_states_topic (0 for a
      joint never seen there), velocities [rad/s] = the plan's simulated wheel spin
      (the plan re-run in the planner's model), positions add the simulated angles;
      time_from_start strictly increasing; velocities of the last point exactly zero
  wheel_effort_trajectory:
    name: ~/wheel_effort_trajectory
    type: trajectory_msgs/msg/JointTrajectory
    qos: {depth: 1, reliability: reliable, durability: volatile}
    fields: >-
      for torque-level controllers; published with ~/wheel_trajectory (same stamp and
      time_from_start) unless node.trajectory_effort is false; per point only effort [N*m],
      the planned torque held until the next point (0 in the last)
  plan_result:
    name: ~/plan_result
    type: diagnostic_msgs/msg/DiagnosticStatus
    # latched: a subscriber that joins after its GetPlan call returned (or a `ros2 topic echo
    # --qos-durability transient_local` after a `ros2 service call`) still gets the latest
    # result; volatile subscribers match too and get every result from then on
    qos: {depth: 1, reliability: reliable, durability: transient_local}
    fields: >-
      one per request, answered or rejected; name "rover_kinoplan: plan"; level OK on success
      else ERROR; message = error message (the reason an empty plan was answered);
      values error_code, status, planning_time_s (planner clock), node_time_s (request to
      answer), compile_time_s (kernel compile before the clock; node.precompile false and
      first request only, else 0), subgoals_processed, subgoals_on_path,
      subgoals_not_reached, cells_expanded, sim_steps, trajectory_duration_s, path_length_m,
      goal_reached, terrain_stamp, terrain_source, request_id (counter at this node),
      goal_stamp (the request's goal.header.stamp as sec.nanosec, to match a result to its call);
      on success also margin_roll, margin_pitch, margin_yaw_rate, margin_torque (plan peak /
      bound), clearance_margin_m, tracking_law (JSON of result.json's tracking_law)
  progress:
    name: ~/progress
    type: diagnostic_msgs/msg/DiagnosticStatus
    qos: {depth: 10, reliability: reliable, durability: volatile}
    fields: >-
      name "rover_kinoplan: progress"; values request_id, elapsed_s, subgoals_processed,
      subgoals_not_reached, best_cost_to_go_m; at node.progress_rate while planning
  diagnostics:
    name: /diagnostics
    type: diagnostic_msgs/msg/DiagnosticArray
    qos: {depth: 10, reliability: reliable, durability: volatile}
    fields: >-
      one status "rover_kinoplan: node", level WARN "compiling kernels" until ~/get_plan is
      advertised; values kernels, compile_time_s, get_plan_advertised, terrain_source, terrain_stamp,
      terrain_age_s, terrain_cells, last_error_code, last_message, busy, busy_count,
      plans_served, rejected_maps, last_rejection, answers_repeated (~/get_plan answers sent
      again to new clients, see rover_kinoplan/ros/answers.py), pid (the node's process id,
      so that a program that started the node can tell it from another node on the same
      domain); every node.diagnostics_period
  search_tree:
    name: ~/search_tree
    type: visualization_msgs/msg/MarkerArray
    qos: {depth: 1, reliability: reliable, durability: transient_local}
    fields: >-
      first marker DELETEALL; LINE_LIST markers (one segment per pose, from (x, y) along the
      heading theta) in namespaces subgoals, reached, unreached; CUBE_LIST namespace regions
      (cells of non-default region classes)

subscriptions:
  terrain:
    name: ~/terrain
    type: sensor_msgs/msg/PointCloud2
    # reliable + volatile by default: hears default-QoS (reliable, volatile) and latched
    # (reliable, transient local) publishers; best_effort for SensorDataQoS publishers,
    # transient_local for a latched cloud published before the node started (DESIGN §6.4)
    qos: {depth: 1, reliability: param:node.terrain_reliability,
          durability: param:node.terrain_durability}
    fields: >-
      FLOAT32 x, y, z [m] required; optional FLOAT32 mu_static, mu_kinetic [-],
      stiffness [N/m], damping [N*s/m], region [-]; organised (height > 1): a regular lattice,
      row/column order free (axes found from x, y); unorganised (height == 1): binned at
      node.terrain_resolution; little-endian only; NaN z = unknown cell
  traversability:
    name: ~/traversability
    type: nav_msgs/msg/OccupancyGrid
    # reliable + transient local by default, as nav2 map_server and costmap_2d publish grids:
    # a grid published before the node started still arrives; volatile hears default-QoS
    # publishers too (DESIGN §6.4)
    qos: {depth: 1, reliability: param:node.traversability_reliability,
          durability: param:node.traversability_durability}
    fields: >-
      data 100 = obstacle, -1 unknown (ignored), 0..99 free; identity origin orientation;
      resampled (nearest cell) onto the current terrain (the received cloud, else the default
      scenario) and kept for later clouds; a new grid replaces the previous one
  joint_states:
    name: param:node.joint_states_topic
    type: sensor_msgs/msg/JointState
    # best effort matches reliable and best-effort publishers (joint_state_broadcaster, ...)
    qos: {depth: 10, reliability: best_effort, durability: volatile}
    fields: >-
      name/position of the wheel joints (node.wheel_joint_names); the latest angle of each
      is where the next published ~/wheel_trajectory starts; other joints are ignored
