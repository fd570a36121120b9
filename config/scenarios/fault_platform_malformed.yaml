name: fault_platform_malformed
description: "mm_multi_task (coordinator goals, arm and platform unified, lockstep) with malformed messages (NaN, Inf, wrong frame, zero quaternion, huge) at 100 Hz on /odom, /base_target and /base_target/twist from 0.1 s: the platform controller (a deep lockstep /odom reader) rejects and counts them and answers only the bridge's /odom; no deadline miss, every command finite and within limits, every node exits 0"
duration_s: 2.5
ci_duration_s: 2.5
nodes: [sim_bridge, coordinator, arm_controller, platform_controller]
# The coordinator's references every 10 steps (100 Hz, with /odom): the bridge waits for /ee_target;
# the arm and the platform use the newest target stamped before each tick (waiting for it).
target_period_steps: 10
settings:
  # goals after the measured start (0.70, -0.15, 0.75), flattened x, y, z [m] in odom
  goals_xyz_m: [3.0, -0.15, 0.75, 3.0, 2.2, 0.85, 0.7, 2.2, 0.75, 0.7, -0.15, 0.80]
  speed_mps: 0.2
  accel_mps2: 0.2
  goal_dwell_s: 1.5
  # tool point at (0.6, -0.15, -0.3) in arm_base, pointing down (IK, q4 within its limits)
  initial_arm_q: [0.0001, 0.5678, -3.0851, 0.0, -0.6243, -3.1415]
  alpha1: 0.4
  alpha2: 0.8
  gamma_min_b: 0.33
  gamma_min_i: 0.25
  gamma_min_w: 0.25
  base_kp_per_s2: 8.0
  base_kv_per_s: 4.0
  # evaluation
  final_error_limit_m: 0.005     # each goal: position error below this, held hold_s
  hold_s: 1.0
  omega0_after_s: 2.0            # the hybrid never leaves Omega0 after this
  ratio_min: 0.09                # manipulability ratio kept above (the text's 0.4 of 4.4)
  transient_s: 2.0
parameters:
  sim_bridge:
    lockstep_inputs: [arm_effort, cmd_vel, ee_target]
    wrist_ft_rate_hz: 100.0
    scan_rate_hz: 10.0
    initial_arm_q: "${initial_arm_q}"
  coordinator:
    task: goals
    goals_xyz_m: "${goals_xyz_m}"
    orientation_rpy_rad: [3.141592653589793, 0.0, 0.0]
    speed_mps: "${speed_mps}"
    accel_mps2: "${accel_mps2}"
    goal_dwell_s: "${goal_dwell_s}"
    alpha1: "${alpha1}"
    alpha2: "${alpha2}"
    gamma_min_b: "${gamma_min_b}"
    gamma_min_i: "${gamma_min_i}"
    gamma_min_w: "${gamma_min_w}"
    band_b: 0.04
    band_i: 0.05
    band_w: 0.05
    lockstep_odom_period_s: 0.01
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
    lockstep_target_period_s: 0.01
    use_laser_speed_law: false
evaluate: mm_bringup.evaluation.faults:evaluate_platform_malformed
faults:
  - {t: 0.1, malformed: [/odom, /base_target, /base_target/twist], rate_hz: 100, frame: odom}
