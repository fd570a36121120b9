# Defaults of the coordinator node (mm_coordinator.params.CoordinatorParams; docs/mm_arm_ctrl.md,
# "Coordinator path task", and docs/mm_coordinator.md for the Ch. 5 world tasks). Positions of
# 'line' and 'waypoints' in arm_base (DH frame 0, shoulder); 'goals' and teleop in odom.
coordinator:
  ros__parameters:
    task: "none"    # EE task: 'none' (publish nothing), 'line' (start -> end) or 'waypoints' (start -> waypoints... -> end, stopping at each)
    start_xyz_m: [0.6, 0.15, 0.0]    # line start, tool point in arm_base [m]
    end_xyz_m: [0.7, 0.15, 0.0]    # line end, tool point in arm_base [m]
    waypoints_xyz_m: [0.0]    # intermediate points for task 'waypoints', flattened x0, y0, z0, x1, ... [m]
    orientation_rpy_rad: [3.141592653589793, 0.0, 0.0]    # fixed tool orientation in arm_base, R = Rz(yaw) Ry(pitch) Rx(roll) [rad]
    orientation_quat_xyzw: [0.0]    # fixed tool orientation as a quaternion (x, y, z, w); overrides rpy when 4 values are given
    speed_mps: 0.1    # path cruise speed [m/s]
    accel_mps2: 0.5    # path acceleration of the trapezoidal time law [m/s^2]
    start_delay_s: 0.5    # hold at the start this long before moving [s]
    approach_from_measured: true    # first move from the measured initial EE pose to the start (skipped when already there)
    approach_speed_mps: 0.05    # speed of that approach segment [m/s]
    publish_every_n: 1    # publish the target on the /joint_states whose step index round(stamp / joint_state_period_s) is a multiple of n (1: 1 kHz)
    joint_states_poll_period_s: 0.0    # path tasks: 0 ticks on every /joint_states (lockstep); > 0 (realtime) polls the newest at this steady period (mm-scenario sets the target period in realtime) [s]
    joint_state_period_s: 0.001    # period of the /joint_states stamps (the bridge's step) [s]
    tool_offset_m: 0.17    # tool point along flange z for the measured pose [m] (same as the arm controller)
    frame_id: "arm_base"    # frame of the published targets
    goals_xyz_m: [3.0, 0.0, 0.75]    # task 'goals': EE goals in odom after the measured start, flattened x0, y0, z0, x1, ... [m]
    goal_dwell_s: 1.5    # task 'goals': hold each reached goal this long [s]
    arrive_tol_m: 0.005    # task 'goals': distance that counts as reaching a goal [m]
    base_lookahead_m: 0.2    # task 'goals': the base chases the point this far ahead of s along the segment [m]
    reference_law: "non_time"    # 'non_time' (s from the measured EE: projection for goals, the manipulability speed law for teleop) or 'time_based' (s from sim time)
    use_base: true    # let the base help (r rule); false: r = 0, the base target is the measured base pose
    alpha1: 0.2    # r while assisting, alpha1 > 0 [-]
    alpha2: 0.6    # r near a singularity, alpha1 < alpha2 <= 1 [-]
    gamma_min_b: 0.25    # gamma_min of the boundary condition [m]
    gamma_min_i: 0.15    # gamma_min of the interior condition [m]
    gamma_min_w: 0.15    # gamma_min of the wrist condition [-]
    band_b: 0.03    # release band above gamma_min_b [m]
    band_i: 0.03    # release band above gamma_min_i [m]
    band_w: 0.05    # release band above gamma_min_w [-]
    trend_eps_b: 0.002    # trend dead band of |gamma_b| [m/s]
    trend_eps_i: 0.002    # trend dead band of |gamma_i| [m/s]
    trend_eps_w: 0.005    # trend dead band of |gamma_w| [1/s]
    require_enable_button: true    # teleop: require the dead-man (enable) button
    enable_button: 0    # teleop: joystick button enabling motion (dead-man)
    enable_turbo_button: -1    # teleop: joystick button enabling turbo (-1: none)
    axis_linear: [1, 0, 4]    # teleop: joystick axis for EE velocity x, y, z (-1: none)
    scale_linear: [0.05, 0.05, 0.05]    # teleop: EE velocity per unit axis [m/s]
    scale_linear_turbo: [0.15, 0.15, 0.15]    # teleop: same with turbo [m/s]
    teleop_frame: "world"    # teleop: frame of the joystick velocity, 'world' (odom) or 'base' (base_link)
    joy_timeout_s: 0.5    # teleop: /joy older than this means stop [s]
    max_accel_mps2: 0.5    # teleop: bound on the target acceleration [m/s^2]
    max_decel_mps2: 0.5    # teleop: bound on the deceleration to rest [m/s^2]
    ratio_stop: 0.09    # teleop non_time: s stops at this manipulability ratio [-]
    ratio_slow: 0.15    # teleop non_time: full speed above this ratio [-]
    max_lead_m: 0.05    # teleop non_time: s stops when the target leads the measured EE by this much [m]
    lockstep_odom_period_s: 0.0    # lockstep: /odom is published every this period of sim time; a tick at t uses the newest /odom stamped at or before t and not before the last multiple of the period, waiting for it (0: realtime, the newest as it comes) [s]
    lockstep_joy_period_s: 0.0    # lockstep: the same for /joy (a scripted joystick published every period) [s]
    lockstep_input_wait_s: 0.5    # lockstep: wall time a tick waits for its /odom or /joy before going on with the newest it has (counted in /diagnostics) [s]
    odom_timeout_s: 0.1    # world tasks: /odom older than this (sim time) means hold: no target is published [s]
