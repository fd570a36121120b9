name: base_sine_block
figure: "Fig. 3.3"
description: >-
  y = sin x; a physical block appears in front of the base at 10 s and is removed at 20 s. Non-time:
  s stays, no error accumulates, motion resumes at the nominal speed; time-based: the reference runs on,
  the error grows, and after release it sprints or saturates. The laser speed law is off (the block is
  unexpected): only the reference projection acts.
duration_s: 45.0
ci_duration_s: 32.0
nodes: [sim_bridge, platform_controller]
default_variant: non_time
compare_variants: [non_time, time_based, pure_pursuit]
settings:
  amplitude_m: 1.0
  wavenumber_per_m: 1.0
  speed_mps: 0.2
  initial_y_m: 0.0
  x_end_m: 6.0
  block_start_s: 10.0
  block_end_s: 20.0
  impact_settle_s: 0.5       # the window "while blocked" starts this long after contact (rebound)
  block_ahead_m: 0.45        # block centre ahead of the base origin (base radius 0.3 m, block 0.1 m deep)
variants:
  non_time: {platform_controller: {variant: non_time}}
  time_based: {platform_controller: {variant: time_based}}
  pure_pursuit: {platform_controller: {variant: pure_pursuit}}
parameters:
  sim_bridge:
    lockstep_inputs: [cmd_vel]
    wrist_ft_rate_hz: 100
    joint_states_rate_hz: 100     # /joint_states and /wrist_ft at 100 Hz: no node of this loop reads them (the recording keeps them)
    initial_base_pose: [0.0, "${initial_y_m}", 0.7853981634]
    events: "[{t: ${block_start_s}, action: place_obstacle, name: block, frame: base, x: ${block_ahead_m}, y: 0.0, yaw: 0.0, size: [0.1, 0.8, 0.5]}, {t: ${block_end_s}, action: remove_obstacle, name: block}]"
  platform_controller:
    path_type: sine
    path_amplitude_m: "${amplitude_m}"
    path_wavenumber_per_m: "${wavenumber_per_m}"
    path_x_end_m: "${x_end_m}"
    nominal_speed_mps: "${speed_mps}"
    use_laser_speed_law: false
evaluate: mm_bringup.evaluation.base:evaluate_base_sine_block
