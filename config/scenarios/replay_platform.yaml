name: replay_platform
description: >-
  platform_controller alone on a recorded base run's /odom and /scan (bag_player, /clock from bag
  time), with the parameters it had in that run; its /platform_controller/state must reproduce
  the recorded one at equal stamps (--set source=DIR, a run directory of a base scenario)
duration_s: 20.0
ci_duration_s: 3.5
nodes: [bag_player, platform_controller]
# platform_controller's parameters: those it ran with in the source run (then the scenario's
# parameters and --set on top, as on config/platform_controller.yaml elsewhere)
parameters_from_source: [platform_controller]
settings:
  source: runs/paper/base_circle/non_time   # what `mm-scenario paper` writes before this runs
  min_reproduced_share: 0.95
  tolerance:                 # max |replayed - recorded| at equal stamps (docs/mm_bringup.md)
    v_cmd_mps: 1.0e-9
    omega_cmd_radps: 1.0e-9
    s: 1.0e-9
    cross_track_m: 1.0e-9
parameters:
  bag_player:
    source: "${source}"
    topics: [/odom, /scan]
    clock_rate_hz: 100.0
    # lockstep, as in the source run: each /odom waits for the controller's /cmd_vel
    reply_topic: /cmd_vel
    reply_after_topics: [/odom]
evaluate: mm_bringup.evaluation.replay:evaluate_replay_platform
