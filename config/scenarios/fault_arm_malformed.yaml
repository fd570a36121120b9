name: fault_arm_malformed
description: "arm_wrist (Fig. 4.11 path) with malformed messages (NaN, Inf, wrong sizes, wrong joint names, wrong frame, zero quaternion, huge values) at 100 Hz on every input topic of the arm controller: the run still passes its checks, every command finite and within limits"
# Frame: arm_base = DH frame 0 of the PUMA 560 (origin on the shoulder, d1 dropped, z up), the
# seed's experiment frame. Tool point: 0.17 m along the flange z axis (gripper + F/T sensor,
# mm_common.puma560.DEFAULT_TOOL_OFFSET_M), same in the bridge and the controller.
# Orientation: at z = 0 the tool axis lies along the forearm (q5 = 0) (mm_arm_ctrl.scenario_design.wrist_design).
# initial_arm_q: IK of the path start (python -m mm_arm_ctrl.scenario_design prints it); the
# coordinator first moves from the measured pose to the start when --set moves the start.
duration_s: 5.5
ci_duration_s: 5.5
nodes: [sim_bridge, coordinator, arm_controller]
default_variant: hybrid
# The coordinator's /ee_target every 5 bridge steps (200 Hz), a lockstep input of the bridge: the
# runner derives sim_bridge.ee_target_period_steps, coordinator.publish_every_n and
# arm_controller.lockstep_target_period_s (each tick uses the newest target stamped before it).
target_period_steps: 5
settings:
  start_xyz_m: [0.550000, -0.150050, -0.300000]
  end_xyz_m: [0.550000, -0.150050, 0.300000]
  orientation_rpy_rad: [-3.141593, 0.841287, -3.141593]
  speed_mps: 0.2
  accel_mps2: 2.0
  start_delay_s: 0.3
  initial_arm_q: [0.000000, 0.591297, -3.535496, 0.000000, 0.643893, -0.000000]
  target_singularity: wrist     # boundary | interior | wrist | interior_wrist (evaluation)
  final_error_limit_m: 0.005            # "completes the path": position error at the end
variants:
  hybrid: {arm_controller: {variant: hybrid}}
  dls: {arm_controller: {variant: dls}}
  task_inverse: {arm_controller: {variant: task_inverse}}
  servo_scaling: {arm_controller: {variant: servo_scaling}}
parameters:
  sim_bridge:
    lockstep_inputs: [arm_effort, ee_target]   # the coordinator's target is a lockstep input too
    wrist_ft_rate_hz: 100.0         # not used by the arm scenarios: 100 Hz saves a 1 kHz stream
    base_fixed: true
    initial_arm_q: "${initial_arm_q}"
  coordinator:
    task: line
    start_xyz_m: "${start_xyz_m}"
    end_xyz_m: "${end_xyz_m}"
    orientation_rpy_rad: "${orientation_rpy_rad}"
    speed_mps: "${speed_mps}"
    accel_mps2: "${accel_mps2}"
    start_delay_s: "${start_delay_s}"
  arm_controller:
    state_publish_every: 5          # 200 Hz, plus every tick where m7, m8, region or status change
evaluate: mm_bringup.evaluation.faults:evaluate_arm_malformed
faults:
  - {t: 0.1, malformed: [/joint_states, /ee_target, /ee_target/twist, /ee_target/accel], rate_hz: 100}
