name: base_sine
figure: "Fig. 3.2"
description: y = A sin(k x) tracked by the car-like controller (3.13) from a 0.3 m initial error, s = x
duration_s: 40.0
ci_duration_s: 25.0
nodes: [sim_bridge, platform_controller]
default_variant: non_time
compare_variants: [non_time, time_based, pure_pursuit]
settings:
  amplitude_m: 1.0
  wavenumber_per_m: 1.0
  speed_mps: 0.2
  initial_y_m: -0.3          # initial error at x = 0 (the path passes through (0, 0))
  x_end_m: 7.5
  settle_travel_m: 3.0       # the transient: checks start once the base has advanced this far in x
  cross_track_limit_m: 0.01
variants:
  non_time: {platform_controller: {variant: non_time}}
  time_based: {platform_controller: {variant: time_based}}
  pure_pursuit: {platform_controller: {variant: pure_pursuit}}
parameters:
  # /joint_states and /wrist_ft at 100 Hz: no node of this loop reads them (the recording keeps them)
  sim_bridge: {lockstep_inputs: [cmd_vel], joint_states_rate_hz: 100, wrist_ft_rate_hz: 100, initial_base_pose: [0.0, "${initial_y_m}", 0.0]}
  platform_controller:
    path_type: sine
    path_amplitude_m: "${amplitude_m}"
    path_wavenumber_per_m: "${wavenumber_per_m}"
    path_x_end_m: "${x_end_m}"
    nominal_speed_mps: "${speed_mps}"
    use_laser_speed_law: false
evaluate: mm_bringup.evaluation.base:evaluate_base_sine
