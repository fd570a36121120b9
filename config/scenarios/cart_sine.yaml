name: cart_sine
figure: "Fig. 6.11"
description: >-
  The cart follows x_c = 0.2 sin(1.8 y_c) + x0 with s = y_c, from y_c = 1.675 m over 1.5 m. A
  low-grip floor patch across y_c in [slip_y_m, slip_y_end_m] lets the fixed wheels
  slide sideways (the slip of Fig. 6.11); the EKF's lateral random walk takes it and the lateral
  error recovers once the wheels grip again. The cart starts on the path with the path's heading
  (109.65 deg), the base behind it as in cart_straight, rotated with it about the handle.
duration_s: 19.0
ci_duration_s: 19.0
nodes: [sim_bridge, arm_controller, cart_pusher, platform_controller]
target_period_steps: 5
settings:
  amplitude_m: 0.2
  wavenumber_per_m: 1.8
  x_offset_m: 0.124749           # x_c(1.675) = 0.15
  cart_y_m: 1.675
  length_m: 1.5
  speed_mps: 0.1
  slip_y_m: 1.9
  slip_y_end_m: 1.95
  slip_mu: 0.02
  lateral_rms_limit_m: 0.03
  recovery_limit_s: 2.0
parameters:
  sim_bridge:
    lockstep_inputs: [arm_effort, cmd_vel, ee_target]
    base_fixed: false
    cart_enabled: true
    grasp_at_start: true
    # The cart_straight grasp rotated about the handle to the path heading at y_c = 1.675.
    initial_base_pose: [0.599310, -0.029159, 1.9137993]
    initial_cart_pose: [0.15, "${cart_y_m}", 1.9137993]
    events: "[{t: 0.0, action: set_slip_patch, x0: -2.0, x1: 2.0, y0: ${slip_y_m}, y1: ${slip_y_end_m}, mu: ${slip_mu}}]"
  arm_controller:
    state_publish_every: 10
  cart_pusher:
    path_type: sine
    path_start_xy_m: ["${x_offset_m}", "${cart_y_m}"]
    path_length_m: "${length_m}"
    sine_amplitude_m: "${amplitude_m}"
    sine_wavenumber_per_m: "${wavenumber_per_m}"
    nominal_rate_mps: "${speed_mps}"
  platform_controller:
    mode: force
    lockstep_target_period_s: 0.005
    use_laser_speed_law: false
evaluate: mm_bringup.evaluation.cart:evaluate_cart_sine
