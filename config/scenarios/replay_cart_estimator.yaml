name: replay_cart_estimator
description: >-
  cart_pusher alone on a recorded cart run's sensor topics (/joint_states, /wrist_ft, /odom,
  /scan; bag_player, /clock from bag time), with the parameters it had in that run; its
  /cart/estimate (the cart EKF's pose, twist and pose variances) must reproduce the recorded one
  at equal stamps (--set source=DIR, a run directory of a cart scenario)
duration_s: 13.0
ci_duration_s: 3.0
nodes: [bag_player, cart_pusher]
parameters_from_source: [cart_pusher]
settings:
  source: runs/paper/cart_straight   # what `mm-scenario paper` writes before this runs
  min_reproduced_share: 0.95
  tolerance:                 # max |replayed - recorded| at equal stamps (docs/mm_bringup.md)
    x_m: 1.0e-9
    y_m: 1.0e-9
    theta_rad: 1.0e-9
    v1_mps: 1.0e-9
    omega_radps: 1.0e-9
    var_x_m2: 1.0e-12
    var_y_m2: 1.0e-12
    var_theta_rad2: 1.0e-12
parameters:
  bag_player:
    source: "${source}"
    topics: [/joint_states, /wrist_ft, /odom, /scan]
    clock_rate_hz: 100.0
    # lockstep, as in the source run (the bridge waited for /ee_target every 5 steps): after
    # each /joint_states instant on cart_pusher's 5 ms tick grid (publish_every_n 5 x 1 ms),
    # with every sample of that instant out, wait for its /ee_target
    reply_topic: /ee_target
    reply_after_topics: [/joint_states]
    reply_period_s: 0.005
    # a reply timeout lets bag time run on without the node: the next tick's /joint_states would
    # then end a tick still waiting for its inputs. The source's bridge waited for /ee_target
    # without a limit; 10 s covers a first tick (imports, the first EKF step) on a loaded machine
    reply_timeout_s: 10.0
  cart_pusher:
    # wall time a tick waits for its inputs (a robustness bound, not a law parameter: with every
    # input of an instant out before the player waits, a tick waits only for delivery)
    lockstep_wait_s: 10.0
evaluate: mm_bringup.evaluation.replay:evaluate_replay_cart_estimator
