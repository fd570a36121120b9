name: fault_cart_malformed
description: >-
  cart_straight (lockstep, its 6 s CI run) with malformed messages at 100 Hz from 0.1 s on every
  input of the cart pusher and on the platform's force-mode /wrench_target: /wrist_ft (NaN, Inf,
  wrong frame, huge), /scan (NaN ranges, NaN or Inf angles, Inf range limit, ranges that do not
  match the angles, huge ranges, wrong frame), /odom (NaN, Inf, wrong frame, zero quaternion,
  huge), /joint_states (NaN, Inf, wrong size, wrong names, huge) and /wrench_target (NaN, Inf,
  wrong frame, huge). cart_pusher, the platform and the arm reject and count them and never
  store them: cart_straight's checks still pass, each topic's rejections are counted by the
  cart pusher (/wrench_target: the platform), no clock reset, no deadline miss after the first
  step, every command finite and within limits, every node exits 0.
# cart_straight's CI run (6 s, the laser dropout at 4-5 s included) is the whole scenario
duration_s: 6.0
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
evaluate: mm_bringup.evaluation.faults:evaluate_cart_malformed
# one entry per frame: the frame of the defects that are not about the frame
faults:
  - {t: 0.1, malformed: [/wrist_ft], rate_hz: 100, frame: ft_sensor}
  - {t: 0.1, malformed: [/scan], rate_hz: 100, frame: laser}
  - {t: 0.1, malformed: [/wrench_target], rate_hz: 100, frame: odom}
  - {t: 0.1, malformed: [/odom], rate_hz: 100, frame: odom}
  - {t: 0.1, malformed: [/joint_states], rate_hz: 100, frame: arm_base}
