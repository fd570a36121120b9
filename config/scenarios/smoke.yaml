name: smoke
description: the bridge alone, paced at real time; checks that /clock advances and the sensors arrive at their rates
duration_s: 3.0
ci_duration_s: 2.0
smoke: true
nodes: [sim_bridge]
settings:
  rate_tolerance: 0.05        # accepted relative shortfall of a measured rate
  min_sim_fraction: 0.95      # the last /clock must reach this fraction of the duration
  expected_rates_hz:          # sim-time rates (the README's topic table)
    /clock: 100                 # clock_rate_hz (docs/mm_sim_bridge.md "Real time and timing")
    /joint_states: 1000
    /wrist_ft: 1000
    /odom: 100
    /scan: 20
    /sim/ground_truth/base_pose: 100
parameters:
  # realtime: the bridge paces itself at wall-clock rate (free-running lockstep outruns the
  # recorder on a loaded machine: it then loses samples of the 1 kHz streams)
  sim_bridge: {mode: realtime, realtime_factor: 1.0}
evaluate: mm_bringup.evaluation.smoke:evaluate_smoke
