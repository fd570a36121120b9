name: replay_teleop
description: >-
  The Ch. 5 teleop graph (sim_bridge, coordinator, arm_controller, platform_controller, with the
  parameters of the source run) driven by the source run's recorded /joy instead of the bridge's
  scripted joystick: bag_player follows the bridge's /clock and plays each /joy 0.2 s of sim time
  ahead; the coordinator takes /joy by its stamp (lockstep), so the EE path
  (/sim/ground_truth/ee_pose) must reproduce the recorded one at equal stamps (--set source=DIR,
  a run directory of mm_teleop)
duration_s: 30.0
ci_duration_s: 4.0
# the bridge is the clock source (first in nodes); the player follows its /clock
nodes: [sim_bridge, bag_player, coordinator, arm_controller, platform_controller]
parameters_from_source: [sim_bridge, coordinator, arm_controller, platform_controller]
settings:
  source: runs/paper/mm_teleop/non_time   # what `mm-scenario paper` writes before this runs
  min_reproduced_share: 0.95
  min_joy_share: 1.0
  # max |replayed - recorded| at equal stamps (docs/mm_bringup.md): 0 when both runs of the
  # graph are bit-identical; under load a wall-time stale episode of one of the graph's own
  # inputs (seen: arm_controller's /joint_states) shifts a run by 1e-16 that grows to ~0.2 mm
  # over 4 s, with the same /joy; 1 mm keeps a replay of the right joystick stream passing
  tolerance:
    ee_x_m: 1.0e-3
    ee_y_m: 1.0e-3
    ee_z_m: 1.0e-3
parameters:
  sim_bridge:
    events: "[]"             # no scripted joystick: /joy comes from the recording
  bag_player:
    source: "${source}"
    topics: [/joy]
    clock_rate_hz: 0.0       # the bridge's /clock is the time
    follow_clock: true
    follow_clock_lead_s: 0.2 # each /joy out 0.2 s of sim time before its stamp is due
    start_paused: false      # the runner starts the bridge (the clock source), not the player
evaluate: mm_bringup.evaluation.replay:evaluate_replay_teleop
