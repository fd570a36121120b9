name: fault_cart_drop
description: >-
  cart_straight (lockstep) with 10 % of the /scan and /wrist_ft publications dropped at the bridge
  (seeded, each publication independently; sim_bridge drop_topics, drop_fraction, drop_seed):
  cart_straight's checks still pass, the dropped share is near 10 % on both topics, the bridge
  misses no lockstep deadline (cart_pusher goes on without a lost sample after lockstep_wait_s).
duration_s: 13.0
ci_duration_s: 6.0
nodes: [sim_bridge, arm_controller, cart_pusher, platform_controller]
# cart_pusher's /ee_target every 5 bridge steps is a lockstep input of the bridge (as the
# coordinator's is in the arm scenarios); the arm uses the newest one stamped before its state.
target_period_steps: 5
settings:
  cart_x_m: 0.15              # axle midpoint at the start [m]
  cart_y_m: 1.675
  length_m: 1.0               # to y = 2.675 m
  speed_mps: 0.1              # nominal ds/dt
  base_y_m: -0.081            # base behind the cart: the handle at the default tool point
  lateral_error_limit_m: 0.03
  breakaway_limit_s: 2.0
  force_rms_limit_n: 8.0      # push-force tracking RMS after the breakaway [N]
  ekf_position_rms_limit_m: 0.02
  ekf_heading_rms_limit_rad: 0.05236   # 3 deg
  nees_inside_fraction: 0.9
  dropout_start_s: 4.0        # scripted laser dropout (every beam without a return) ...
  dropout_end_s: 5.0          # ... for 1 s
  dropout_error_limit_m: 0.03 # EKF position error during the dropout
  drop_fraction: 0.1          # share of /scan and /wrist_ft publications dropped
  drop_share_tol: 0.05        # |measured share - drop_fraction| (evaluation)
parameters:
  sim_bridge:
    lockstep_inputs: [arm_effort, cmd_vel, ee_target]
    base_fixed: false
    cart_enabled: true
    grasp_at_start: true
    initial_base_pose: [0.0, "${base_y_m}", 1.5707963268]
    initial_cart_pose: ["${cart_x_m}", "${cart_y_m}", 1.5707963268]
    drop_topics: [scan, wrist_ft]
    drop_fraction: "${drop_fraction}"
    drop_seed: 17
    events: "[{t: ${dropout_start_s}, action: laser_dropout}, {t: ${dropout_end_s}, action: laser_restore}]"
  arm_controller:
    state_publish_every: 10
    # a cart_pusher tick that lost its /wrist_ft or /scan sample goes on after its
    # lockstep_wait_s; the arm and the platform wait longer for that tick's target (the bridge,
    # lockstep_timeout_s 2 s, longer still), so the run does not depend on timing
    lockstep_target_wait_s: 1.0
  cart_pusher:
    # 0.1 s (wall) for a lost sample: below the wall watchdogs of the arm's /joint_states and
    # the platform's /odom (0.5 s), which a 0.5 s pause of the lockstep simulation would trip
    lockstep_wait_s: 0.1
    path_type: straight
    path_start_xy_m: ["${cart_x_m}", "${cart_y_m}"]
    path_heading_rad: 1.5707963268
    path_length_m: "${length_m}"
    nominal_rate_mps: "${speed_mps}"
  platform_controller:
    mode: force
    lockstep_target_period_s: 0.005
    lockstep_target_wait_s: 1.0
    use_laser_speed_law: false
evaluate: mm_bringup.evaluation.faults:evaluate_cart_drop
