name: fault_cart_reset
description: "cart_straight with the simulation reset at sim 2 s (/sim_bridge/reset: the sim clock jumps back to 0, the robot and the cart back to their start): the arm controller, the platform controller and the cart pusher see the jump in their input stamps, reset their state (the cart pusher: EKF, s, force planning, stamped inputs) and start over, so the second pass repeats the first one; no deadline miss after the first step, commands finite, every node exits 0"
# The run follows the new clock to duration_s after the reset: 2 s + 4 s of sim time in all.
duration_s: 4.0
ci_duration_s: 4.0
nodes: [sim_bridge, arm_controller, cart_pusher, platform_controller]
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
  # evaluation (mm_bringup.evaluation.faults.evaluate_reset)
  repeat_tol_m: 1.0e-6       # the second pass's /odom pose against the first's at the same stamp
  repeat_tol_mps: 1.0e-6     # and its twist
parameters:
  sim_bridge:
    lockstep_inputs: [arm_effort, cmd_vel, ee_target]
    base_fixed: false
    cart_enabled: true
    grasp_at_start: true
    initial_base_pose: [0.0, "${base_y_m}", 1.5707963268]
    initial_cart_pose: ["${cart_x_m}", "${cart_y_m}", 1.5707963268]
    events: "[{t: ${dropout_start_s}, action: laser_dropout}, {t: ${dropout_end_s}, action: laser_restore}]"
  arm_controller:
    state_publish_every: 10
  cart_pusher:
    path_type: straight
    path_start_xy_m: ["${cart_x_m}", "${cart_y_m}"]
    path_heading_rad: 1.5707963268
    path_length_m: "${length_m}"
    nominal_rate_mps: "${speed_mps}"
  platform_controller:
    mode: force
    lockstep_target_period_s: 0.005
    use_laser_speed_law: false
evaluate: mm_bringup.evaluation.faults:evaluate_reset
faults:
  - {t: 2.0, reset: sim_bridge}
