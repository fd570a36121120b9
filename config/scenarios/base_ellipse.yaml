name: base_ellipse
figure: "Fig. 3.6-3.7"
description: ellipse a = 0.6 m, b = 0.5 m about the origin, polar controller (3.28), s = psi = atan2(y, x) (not the ellipse parameter); --set initial_x_m=0.7 gives the 0.1 m initial error of Fig. 3.7
duration_s: 32.0
ci_duration_s: 22.0
nodes: [sim_bridge, platform_controller]
default_variant: non_time
compare_variants: [non_time, time_based, pure_pursuit]
settings:
  a_m: 0.6
  b_m: 0.5
  centre_x_m: 0.0
  centre_y_m: 0.0
  speed_mps: 0.2
  turns: 1.5
  initial_x_m: 0.6           # start on the circle's +x point heading +y (set with radius/centre)
  initial_y_m: 0.0
  settle_turns: 0.6          # static error measured after this fraction of a turn (e_r decays at k2 = 0.4 /s)
  cross_track_limit_m: 0.005
variants:
  non_time: {platform_controller: {variant: non_time}}
  time_based: {platform_controller: {variant: time_based}}
  pure_pursuit: {platform_controller: {variant: pure_pursuit}}
parameters:
  # /joint_states and /wrist_ft at 100 Hz: no node of this loop reads them (the recording keeps them)
  sim_bridge: {lockstep_inputs: [cmd_vel], joint_states_rate_hz: 100, wrist_ft_rate_hz: 100, initial_base_pose: ["${initial_x_m}", "${initial_y_m}", 1.5707963268]}
  platform_controller:
    path_type: ellipse
    path_semi_axis_a_m: "${a_m}"
    path_semi_axis_b_m: "${b_m}"
    path_centre_x_m: "${centre_x_m}"
    path_centre_y_m: "${centre_y_m}"
    path_turns: "${turns}"
    nominal_speed_mps: "${speed_mps}"
    use_laser_speed_law: false
evaluate: mm_bringup.evaluation.base:evaluate_base_polar
