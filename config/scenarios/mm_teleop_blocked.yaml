name: mm_teleop_blocked
figure: "Fig. 5.9"
description: >-
  Joystick teleoperation (a scripted /joy: the dead-man held, the EE driven along world x) while
  the base is physically blocked (the bridge's block_base / release_base weld) from block_start_s
  to block_end_s and again from reblock_s on, the text's 15 s, 44.4 s and 54.9 s. The arm carries
  the task alone while it can; the teleop speed law stops s when the manipulability ratio reaches
  ratio_stop; released, the base resumes and the ratio recovers. time_based (s = time) is recorded
  beside it.
duration_s: 65.0
# CI (tests/integration/test_mm_scenarios.py) runs it with earlier blocking times (--set)
ci_duration_s: 22.0
nodes: [sim_bridge, coordinator, arm_controller, platform_controller]
default_variant: non_time
compare_variants: [non_time, time_based]
target_period_steps: 10
settings:
  initial_arm_q: [0.0001, 0.5678, -3.0851, 0.0, -0.6243, -3.1415]
  block_start_s: 15.0
  block_end_s: 44.4
  reblock_s: 54.9
  scale_mps: 0.1
  alpha1: 0.4
  alpha2: 0.8
  gamma_min_b: 0.33
  gamma_min_i: 0.25
  gamma_min_w: 0.25
  base_kp_per_s2: 8.0
  base_kv_per_s: 4.0
  # the speed law stops the target before the boundary singularity (the ratio falls from 0.4 to
  # 0 over the last ~2 cm of the arm's reach, stretched along x) and keeps it within 1 cm of the EE
  ratio_stop: 0.4
  ratio_slow: 0.55
  max_lead_m: 0.01
  # evaluation
  frozen_window_s: 1.0          # s judged frozen over the last this-long of each blocked interval
  s_frozen_limit_m: 0.005
  ratio_floor: 0.03             # the ratio stays above this while blocked (the arm never singular)
  recover_limit_s: 6.0          # after the release the ratio is back above ratio_slow within this
  s_resume_min_m: 0.05          # s advances at least this much between the release and the re-block
  joint_margin_min_rad: 0.05    # every joint this far from its limit over the run
variants:
  non_time: {}
  time_based:
    coordinator: {reference_law: time_based}
parameters:
  sim_bridge:
    lockstep_inputs: [arm_effort, cmd_vel, ee_target]
    wrist_ft_rate_hz: 100.0
    scan_rate_hz: 10.0
    joy_rate_hz: 50.0
    initial_arm_q: "${initial_arm_q}"
    events: >-
      [{t: 0.5, action: joy, axes: [0.0, 0.0, 0.0, 0.0, 0.0], buttons: [1]},
       {t: 1.0, action: joy, axes: [0.0, 1.0, 0.0, 0.0, 0.0], buttons: [1]},
       {t: ${block_start_s}, action: block_base},
       {t: ${block_end_s}, action: release_base},
       {t: ${reblock_s}, action: block_base}]
  coordinator:
    task: teleop
    enable_button: 0
    axis_linear: [1, 0, 4]
    scale_linear: ["${scale_mps}", "${scale_mps}", "${scale_mps}"]
    teleop_frame: world
    max_accel_mps2: 1.0
    max_decel_mps2: 1.0
    ratio_stop: "${ratio_stop}"
    ratio_slow: "${ratio_slow}"
    max_lead_m: "${max_lead_m}"
    alpha1: "${alpha1}"
    alpha2: "${alpha2}"
    gamma_min_b: "${gamma_min_b}"
    gamma_min_i: "${gamma_min_i}"
    gamma_min_w: "${gamma_min_w}"
    band_b: 0.04
    band_i: 0.05
    band_w: 0.05
    lockstep_odom_period_s: 0.01
    lockstep_joy_period_s: 0.02
  arm_controller:
    mode: unified
    base_kp_per_s2: "${base_kp_per_s2}"
    base_kv_per_s: "${base_kv_per_s}"
    lockstep_odom_period_s: 0.01
    state_publish_every: 10
  platform_controller:
    mode: unified
    base_kp_per_s2: "${base_kp_per_s2}"
    base_kv_per_s: "${base_kv_per_s}"
    # a blocked base holds its velocity command within this of rest, and is released from there
    max_velocity_lead_mps: 0.05
    lockstep_target_period_s: 0.01
    use_laser_speed_law: false
evaluate: mm_bringup.evaluation.mm:evaluate_mm_teleop_blocked
