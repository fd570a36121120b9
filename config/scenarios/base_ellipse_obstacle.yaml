name: base_ellipse_obstacle
figure: "Fig. 3.8"
description: >-
  ellipse a = 0.6 m, b = 0.5 m; an obstacle appears on the path ahead at 16 s and is removed at 26 s.
  The laser speed law s' = v0 sigma(d) slows the base as d falls, freezes s when it is close, and the
  run resumes and completes after the removal (no replanning).
duration_s: 60.0
ci_duration_s: 45.0
nodes: [sim_bridge, platform_controller]
default_variant: non_time
compare_variants: [non_time, time_based, pure_pursuit]
settings:
  a_m: 0.6
  b_m: 0.5
  centre_x_m: 0.0
  centre_y_m: 0.0
  speed_mps: 0.2
  turns: 2.0
  obstacle_t_s: 16.0
  obstacle_removed_t_s: 26.0
  obstacle_ahead_m: 0.75     # obstacle centre in the base frame when it appears
  obstacle_left_m: 0.25
  initial_x_m: 0.6           # start on the circle's +x point heading +y (set with radius/centre)
  initial_y_m: 0.0
  settle_turns: 0.25         # static error measured after this fraction of a turn
  cross_track_limit_m: 0.005
variants:
  non_time: {platform_controller: {variant: non_time}}
  time_based: {platform_controller: {variant: time_based}}
  pure_pursuit: {platform_controller: {variant: pure_pursuit}}
parameters:
  sim_bridge:
    lockstep_inputs: [cmd_vel]
    wrist_ft_rate_hz: 100
    joint_states_rate_hz: 100     # /joint_states and /wrist_ft at 100 Hz: no node of this loop reads them (the recording keeps them)
    initial_base_pose: ["${initial_x_m}", "${initial_y_m}", 1.5707963268]
    events: "[{t: ${obstacle_t_s}, action: place_obstacle, name: obstacle, frame: base, x: ${obstacle_ahead_m}, y: ${obstacle_left_m}, yaw: 0.0, size: [0.15, 0.15, 0.5]}, {t: ${obstacle_removed_t_s}, action: remove_obstacle, name: obstacle}]"
  platform_controller:
    path_type: ellipse
    path_semi_axis_a_m: "${a_m}"
    path_semi_axis_b_m: "${b_m}"
    path_centre_x_m: "${centre_x_m}"
    path_centre_y_m: "${centre_y_m}"
    path_turns: "${turns}"
    nominal_speed_mps: "${speed_mps}"
    use_laser_speed_law: true
evaluate: mm_bringup.evaluation.base:evaluate_base_ellipse_obstacle
