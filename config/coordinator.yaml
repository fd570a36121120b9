# Defaults of the coordinator node (mm_coordinator.params.CoordinatorParams; docs/mm_arm_ctrl.md,
# "Coordinator path task"). Positions in arm_base (DH frame 0, shoulder).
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
    joint_state_period_s: 0.001    # period of the /joint_states stamps (the bridge's step) [s]
    tool_offset_m: 0.17    # tool point along flange z for the measured pose [m] (same as the arm controller)
    frame_id: "arm_base"    # frame of the published targets
