name: cart_straight_blocked
figure: "Fig. 6.9"
description: >-
  cart_straight with an obstacle placed just in front of the cart at 7.5 s and removed at 14 s.
  The cart stops against it; s (the estimate's projection) freezes, cart_pusher detects the hold
  (push force above hold_force_n, speed below hold_speed_mps) and ramps ds/dt to zero, so the
  reference is at rest where the cart is and the desired force falls to zero; it retries every
  retry_after_s. Once the obstacle is gone the retry finds the cart free and the push resumes from
  the same s and completes, without replanning.
duration_s: 21.0
ci_duration_s: 16.0
nodes: [sim_bridge, arm_controller, cart_pusher, platform_controller]
target_period_steps: 5
settings:
  cart_x_m: 0.15
  cart_y_m: 1.675
  length_m: 1.0
  speed_mps: 0.1
  base_y_m: -0.081
  block_start_s: 7.5
  block_end_s: 14.0
  # Obstacle centre ahead of the base origin (base frame): the cart's front face is 1.806 m
  # ahead of it (handle 0.866 m, axle 0.89 m, deck 0.05 m beyond the axle); a 0.1 m deep box
  # 2 cm in front of it.
  block_ahead_m: 1.876
  stop_speed_mps: 0.005        # the cart counts as stopped below this (ground truth)
  force_to_zero_limit_s: 0.5   # |F^d| below force_zero_n within this long of the cart stopping
  force_zero_n: 3.0
  s_frozen_tolerance_m: 0.01   # s spread while blocked (after the stop)
  cart_stopped_tolerance_m: 0.01
  resume_force_limit_n: 60.0   # |F^d| after the release (no spike)
  end_tolerance_m: 0.02
parameters:
  sim_bridge:
    lockstep_inputs: [arm_effort, cmd_vel, ee_target]
    base_fixed: false
    cart_enabled: true
    grasp_at_start: true
    initial_base_pose: [0.0, "${base_y_m}", 1.5707963268]
    initial_cart_pose: ["${cart_x_m}", "${cart_y_m}", 1.5707963268]
    events: "[{t: ${block_start_s}, action: place_obstacle, name: block, frame: base, x: ${block_ahead_m}, y: 0.0, yaw: 0.0, size: [0.1, 0.8, 0.5]}, {t: ${block_end_s}, action: remove_obstacle, name: block}]"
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
evaluate: mm_bringup.evaluation.cart:evaluate_cart_straight_blocked
