name: fault_bridge_reset
description: "base_sine with the simulation reset at sim 2 s (/sim_bridge/reset: the sim clock jumps back to 0, the robot back to its start): the platform controller sees the jump in its input stamps, resets its state and starts over, so the second pass repeats the first one; no deadline miss, commands finite, every node exits 0"
# The run follows the new clock to duration_s after the reset: 2 s + 4 s of sim time in all.
duration_s: 4.0
ci_duration_s: 4.0
nodes: [sim_bridge, platform_controller]
default_variant: non_time
settings:
  amplitude_m: 1.0
  wavenumber_per_m: 1.0
  speed_mps: 0.2
  initial_y_m: -0.3
  x_end_m: 7.5
  # evaluation (mm_bringup.evaluation.faults.evaluate_reset)
  repeat_tol_m: 1.0e-6       # the second pass's /odom pose against the first's at the same stamp
  repeat_tol_mps: 1.0e-6     # and its twist
variants:
  non_time: {platform_controller: {variant: non_time}}
parameters:
  # /joint_states and /wrist_ft at 100 Hz: no node of this loop reads them (the recording keeps them)
  sim_bridge: {lockstep_inputs: [cmd_vel], joint_states_rate_hz: 100, wrist_ft_rate_hz: 100, initial_base_pose: [0.0, "${initial_y_m}", 0.0]}
  platform_controller:
    path_type: sine
    path_amplitude_m: "${amplitude_m}"
    path_wavenumber_per_m: "${wavenumber_per_m}"
    path_x_end_m: "${x_end_m}"
    nominal_speed_mps: "${speed_mps}"
    use_laser_speed_law: false
evaluate: mm_bringup.evaluation.faults:evaluate_reset
faults:
  - {t: 2.0, reset: sim_bridge}
