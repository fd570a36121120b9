name: fault_coordinator_restart
description: >-
  mm_multi_task (unified arm + base) with the coordinator SIGKILLed at sim 14 s, on the way from
  the first goal to the second, and started again 1 s (wall) later: meanwhile the lockstep bridge
  waits for its /ee_target (deadline misses of that input only), the arm answers every joint
  state and holds on its stale target; the restarted coordinator recovers the task from the
  measured tool point (the non-time property: the goal of the segment it is on, s by projection)
  and goes on towards the second goal, not back to the first.
# the first goal is reached (nominal 12.5 s, x 1.25 + hold + 1 s = 17.6 s; mm_multi_task CI:
# 11.5 s, its dwell ends at 13 s), the kill comes 1 s later, then 6 s towards the second goal
duration_s: 20.0
ci_duration_s: 20.0
nodes: [sim_bridge, coordinator, arm_controller, platform_controller]
default_variant: unified
# The coordinator's references every 10 steps (100 Hz, with /odom): the bridge waits for /ee_target;
# the arm and the platform use the newest target stamped before each tick (waiting for it).
target_period_steps: 10
settings:
  restart_evaluate: mm_bringup.evaluation.mm:evaluate_mm_multi_task   # the task's own checks
  restart_jump_tol_m: 0.02      # first target after the restart vs the measured tool point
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
  joint_margin_min_rad: 0.05     # every joint this far from its limit over the run
variants:
  unified: {}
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
evaluate: mm_bringup.evaluation.faults:evaluate_restart
faults:
  - {t: 14.0, kill: coordinator, restart_after_s: 1.0}
