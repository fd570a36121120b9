name: mm_multi_task
figure: "Fig. 5.5-5.6"
description: >-
  Four EE goals several metres apart in odom, far beyond the arm's reach from the start (tool
  pointing down, 0.75-0.85 m above the floor). The coordinator's motion reference s comes from the
  measured EE (projection onto the goal segments); the r rule moves the base (5.6) so that the arm
  stays dexterous; the arm's torques come from the unified model (the hybrid is the net). arm_only
  holds the base (r = 0, base welded): the far goals are out of reach and s freezes.
duration_s: 75.0
# CI: the first goal is due (nominal 12.5 s, x 1.25 + hold + 1 s = 17.6 s); make paper runs all four
ci_duration_s: 18.0
nodes: [sim_bridge, coordinator, arm_controller, platform_controller]
default_variant: unified
compare_variants: [arm_only, unified]
# The coordinator's references every 10 steps (100 Hz, with /odom): the bridge waits for /ee_target;
# the arm and the platform use the newest target stamped before each tick (waiting for it).
target_period_steps: 10
settings:
  # goals after the measured start (0.70, -0.15, 0.75), flattened x, y, z [m] in odom
  goals_xyz_m: [3.0, -0.15, 0.75, 3.0, 2.2, 0.85, 0.7, 2.2, 0.75, 0.7, -0.15, 0.80]
  speed_mps: 0.2
  accel_mps2: 0.2
  goal_dwell_s: 1.5
  # tool point at (0.6, -0.15, -0.3) in arm_base, pointing down (IK, q4 within its limits); q6 at
  # the middle of its +-266 deg range: the goal orientation is fixed in odom, so the wrist winds by
  # the base's turn (from -180 deg the stop is 86 deg away: an untuned set turning the base
  # -1.7 rad put q6 at its stop)
  initial_arm_q: [0.0001, 0.5678, -3.0851, 0.0, -0.6243, 0.0]
  alpha1: 0.4
  alpha2: 0.8
  gamma_min_b: 0.33
  # gamma_i falls as the EE comes in towards the base (a goal behind it): from 0.45 the base helps
  # early (an untuned goal behind the start: ratio >= 0.22 instead of 0.098 with 0.25)
  gamma_min_i: 0.45
  gamma_min_w: 0.25
  base_kp_per_s2: 8.0
  base_kv_per_s: 4.0
  # evaluation
  final_error_limit_m: 0.005     # each goal: position error below this, held hold_s
  hold_s: 1.0
  omega0_after_s: 2.0            # the hybrid never leaves Omega0 after this
  ratio_min: 0.09                # manipulability ratio kept above (the text's 0.4 of 4.4)
  transient_s: 2.0
  joint_margin_min_rad: 0.05     # every joint this far from its limit over the run
variants:
  unified: {}
  arm_only:
    sim_bridge: {base_fixed: true}
    coordinator: {use_base: false}
parameters:
  sim_bridge:
    lockstep_inputs: [arm_effort, cmd_vel, ee_target]
    wrist_ft_rate_hz: 100.0
    scan_rate_hz: 10.0
    initial_arm_q: "${initial_arm_q}"
  coordinator:
    task: goals
    goals_xyz_m: "${goals_xyz_m}"
    orientation_rpy_rad: [3.141592653589793, 0.0, 3.141592653589793]   # the start's (q6 = 0)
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
evaluate: mm_bringup.evaluation.mm:evaluate_mm_multi_task
