name: cart_corner
figure: "Fig. 6.10"
description: >-
  The cart is pushed 0.4 m along y, pivoted about its axle midpoint by -90 deg (s advances by L per
  radian: the handle's arc) and pushed 0.4 m along x. On the pivot the linearisation is singular
  (the axle midpoint is at rest), so the force planner switches to heading control there.
duration_s: 26.0
ci_duration_s: 26.0
nodes: [sim_bridge, arm_controller, cart_pusher, platform_controller]
target_period_steps: 5
settings:
  cart_x_m: 0.15
  cart_y_m: 1.675
  first_m: 0.4
  turn_rad: -1.5707963268
  second_m: 0.4
  speed_mps: 0.1
  base_y_m: -0.081
  final_position_limit_m: 0.05
  final_heading_limit_rad: 0.08727   # 5 deg
parameters:
  sim_bridge:
    lockstep_inputs: [arm_effort, cmd_vel, ee_target]
    base_fixed: false
    cart_enabled: true
    grasp_at_start: true
    initial_base_pose: [0.0, "${base_y_m}", 1.5707963268]
    initial_cart_pose: ["${cart_x_m}", "${cart_y_m}", 1.5707963268]
  arm_controller:
    state_publish_every: 10
  cart_pusher:
    path_type: corner
    path_start_xy_m: ["${cart_x_m}", "${cart_y_m}"]
    path_heading_rad: 1.5707963268
    path_length_m: "${first_m}"
    corner_turn_rad: "${turn_rad}"
    corner_second_length_m: "${second_m}"
    nominal_rate_mps: "${speed_mps}"
  platform_controller:
    mode: force
    lockstep_target_period_s: 0.005
    use_laser_speed_law: false
evaluate: mm_bringup.evaluation.cart:evaluate_cart_corner
