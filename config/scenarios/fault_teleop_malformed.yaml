name: fault_teleop_malformed
description: >-
  mm_teleop (lockstep, its 13.5 s CI run: two presses and releases of the dead-man) with malformed
  /joy at 100 Hz from 0.1 s: NaN, Inf, an axis beyond +-1 or of 1e9, one axis only, no buttons,
  each with the dead-man pressed. The coordinator rejects and counts them (rejected.joy.*) and
  goes on with the bridge's scripted /joy: mm_teleop's checks still pass (from the /joy the
  coordinator accepts), no clock reset, no deadline miss, every command finite and within
  limits, every node exits 0.
# mm_teleop's CI run: the first two presses and releases (2.4 m of travel)
duration_s: 13.5
ci_duration_s: 13.5
nodes: [sim_bridge, coordinator, arm_controller, platform_controller]
target_period_steps: 10
settings:
  # tool pointing down at (0.6, -0.15, -0.3) in arm_base; q6 at the middle of its +-266 deg range:
  # teleop holds the start orientation in odom, so q6 winds by whatever the base and q1 turn
  # (from -180 deg the stop is 86 deg away, reached at 21 s of mm_teleop's full script)
  initial_arm_q: [0.0001, 0.5678, -3.0851, 0.0, -0.6243, 0.0]
  scale_mps: 0.25
  max_decel_mps2: 4.0
  alpha1: 0.4
  alpha2: 0.8
  # the base helps (r rule) before the speed law slows the operator (ratio_slow 0.15): a
  # retracting arm lowers gamma_w first; gamma_i falls as the EE is pulled in towards the base
  # (0.76 at the start, 0.35 at 17 s of mm_teleop's full script): below 0.45 the base backs
  # away, otherwise the EE is driven over the base and q1 and q6 reach their stops
  gamma_min_b: 0.33
  gamma_min_i: 0.45
  gamma_min_w: 0.35
  base_kp_per_s2: 8.0
  base_kv_per_s: 4.0
  # evaluation
  ee_distance_min_m: 2.0         # EE path length in the world
  settle_s: 0.5                  # velocity tracking judged from this long after each command change
  velocity_error_limit_mps: 0.02 # RMS |v_EE - v_commanded| over those windows
  rest_after_s: 0.1              # after a release the EE is at rest within this
  rest_speed_mps: 0.02           # "at rest": EE speed below this (8 % of the 0.25 m/s command)
  still_speed_mps: 0.005         # "still": EE speed below this ...
  still_within_s: 0.25           # ... from at most this long after each release on
  release_motion_limit_m: 0.01   # EE displacement from the release to the next press (or the end)
  ratio_min: 0.09
  transient_s: 2.0
  joint_margin_min_rad: 0.05     # every joint this far from its limit over the run
parameters:
  sim_bridge:
    lockstep_inputs: [arm_effort, cmd_vel, ee_target]
    wrist_ft_rate_hz: 100.0
    scan_rate_hz: 10.0
    joy_rate_hz: 50.0
    initial_arm_q: "${initial_arm_q}"
    # axes [a0 (y), a1 (x), a2, a3, a4 (z)], buttons [dead-man]
    events: >-
      [{t: 0.5, action: joy, axes: [0.0, 0.0, 0.0, 0.0, 0.0], buttons: [0]},
       {t: 1.0, action: joy, axes: [0.0, 1.0, 0.0, 0.0, 0.0], buttons: [1]},
       {t: 5.0, action: joy, axes: [0.8, 0.6, 0.0, 0.0, 0.0], buttons: [1]},
       {t: 8.0, action: joy, axes: [0.8, 0.6, 0.0, 0.0, 0.0], buttons: [0]},
       {t: 9.5, action: joy, axes: [-1.0, 0.0, 0.0, 0.0, 0.0], buttons: [1]},
       {t: 12.0, action: joy, axes: [-1.0, 0.0, 0.0, 0.0, 0.0], buttons: [0]}]
  coordinator:
    task: teleop
    enable_button: 0
    axis_linear: [1, 0, 4]
    scale_linear: ["${scale_mps}", "${scale_mps}", "${scale_mps}"]
    teleop_frame: world
    max_accel_mps2: 2.0
    max_decel_mps2: "${max_decel_mps2}"
    alpha1: "${alpha1}"
    alpha2: "${alpha2}"
    gamma_min_b: "${gamma_min_b}"
    gamma_min_i: "${gamma_min_i}"
    gamma_min_w: "${gamma_min_w}"
    band_b: 0.04
    band_i: 0.05
    band_w: 0.05
    lockstep_odom_period_s: 0.01
    lockstep_joy_period_s: 0.02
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
evaluate: mm_bringup.evaluation.faults:evaluate_teleop_malformed
faults:
  - {t: 0.1, malformed: [/joy], rate_hz: 100, frame: joy}
