# Defaults of the sim_bridge node (mm_sim_bridge.params.SimBridgeParams holds the same defaults and
# the checks; docs/mm_sim_bridge.md has the full table with units). Scenarios override these.
sim_bridge:
  ros__parameters:
    mode: lockstep                 # lockstep | realtime
    lockstep_inputs: [none]        # subset of [arm_effort, cmd_vel], or [none] (free-running)
    arm_command_period_steps: 1    # arm command = reply to each /joint_states
    base_command_period_steps: 10  # /cmd_vel = reply to each /odom (odom_rate_hz 100)
    ee_target_period_steps: 5  # /ee_target (coordinator) = reply to every 5th /joint_states (when ee_target is a lockstep input)
    lockstep_timeout_s: 2.0        # wall [s] before a deadline miss (last command held); long: a loaded machine must not make lockstep runs differ
    autostart: true                # false: wait for /sim_bridge/start (std_srvs/Trigger)
    seed: 0
    clock_rate_hz: 100.0           # /clock every 10 steps: controllers tick on their stamped inputs (docs/mm_sim_bridge.md "Real time and timing")
    joint_states_rate_hz: 1000.0
    wrist_ft_rate_hz: 1000.0
    odom_rate_hz: 100.0
    scan_rate_hz: 20.0
    ground_truth_rate_hz: 100.0
    initial_base_pose: [0.0, 0.0, 0.0]
    initial_arm_q: [0.0, 0.7853981633974483, -3.141592653589793, 0.0, 0.7853981633974483, 0.0]
    cart_enabled: false
    initial_cart_pose: [1.756, -0.15, 0.0]   # handle at the default tool point
    friction_scale: 1.0
    arm_hold_without_command: true
    base_fixed: false
    scan_resolution_m: 0.05
    scan_noise_std_m: 0.01
    ft_noise_force_std_n: 0.2
    ft_noise_torque_std_nm: 0.01
    events: "[]"
