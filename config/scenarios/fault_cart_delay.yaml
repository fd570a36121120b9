name: fault_cart_delay
description: >-
  cart_straight in realtime mode with every /joint_states published 2 ms (sim time) late by the
  bridge (sim_bridge delay_topics, publish_delay_s): the arm controller, which commands on
  /joint_states at 1 kHz, and the cart pusher, which reads it for the arm's kinematics, act on a
  state two steps old. cart_straight's checks still pass, the realtime loop's checks pass (the
  command age may be the delay longer: its limit is 2 ms + 2 ms), and the delay took place. The
  run is paced at realtime_factor 0.25 (a quarter of a sim second per wall second): on a 2-core
  machine the realtime cart loop needs more CPU than there is at factor 1, with or without the
  delay, and is marginal at 0.5 (docs/fault_handling.md "Results"); the scenario judges the
  delay, not the machine. On a machine with room for the loop, run it with
  --set realtime_factor=1.
duration_s: 13.0
ci_duration_s: 6.0
nodes: [sim_bridge, arm_controller, cart_pusher, platform_controller]
# the period of cart_pusher's /ee_target (realtime: nothing waits for it; the cart pusher polls
# /joint_states at it, mm_bringup.lockstep_target)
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
  delay_s: 0.002              # /joint_states late by this much sim time
  delayed_share: 0.99         # of the recorded /joint_states the bridge delayed (evaluation)
  realtime_factor: 0.25       # sim seconds per wall second
parameters:
  sim_bridge:
    mode: realtime
    realtime_factor: "${realtime_factor}"
    # the realtime start: the bridge starts its wall clock once these have answered step 0
    lockstep_inputs: [arm_effort, cmd_vel, ee_target]
    delay_topics: [joint_states]
    publish_delay_s: "${delay_s}"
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
    use_laser_speed_law: false
evaluate: mm_bringup.evaluation.faults:evaluate_cart_delay
