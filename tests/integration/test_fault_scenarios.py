"""The fault-injection scenarios through mm-scenario, each node its own process
(docs/fault_handling.md; the README's "Bad input and faults" table names them per row).

* fault_bridge_kill: the bridge SIGKILLed mid mm_multi_task; the controllers name their stale
  input and stop commanding within their timeouts, everything else exits 0.
* fault_arm_malformed: malformed messages at 100 Hz on the arm's four inputs during arm_wrist;
  every arm_wrist check still passes, the rejections are counted, no deadline miss.
* fault_estop: /estop true while the base moves, a re-arm refused while it is true, /estop false,
  a re-arm; the three e-stop nodes stop, stay stopped through the false, and go on after the
  re-arm.
* fault_bridge_reset: the simulation reset mid base_sine (the sim clock jumps back to 0); the
  platform controller starts over and the second pass repeats the first.
* fault_coordinator_restart: the coordinator SIGKILLed on the way from the first goal to the
  second (sim 14 s) and started again; the new one recovers the goal it was approaching and s
  from the measured tool point and goes on towards it; the arm answered every joint state
  meanwhile.
* fault_coordinator_reset: the simulation reset mid mm_multi_task; the coordinator, the arm and
  the platform start over and the second pass repeats the first.
* fault_platform_malformed: malformed /odom, /base_target, /base_target/twist at 100 Hz during a
  unified mm_multi_task run; rejected and counted, never answered, no deadline miss.
* fault_cart_drop: cart_straight with 10 % of /scan and /wrist_ft dropped at the bridge; its
  checks pass, the dropped shares are near 10 %, no deadline miss after the first step.
* fault_cart_malformed: malformed /wrist_ft, /scan, /odom, /joint_states and /wrench_target at
  100 Hz during cart_straight; its checks pass, each topic's rejections counted by its reader,
  no deadline miss after the first step.
* fault_teleop_malformed: malformed /joy at 100 Hz during mm_teleop's CI run; its checks pass,
  the coordinator counts the rejections, no deadline miss.
* fault_cart_delay: cart_straight in realtime mode with /joint_states 2 ms late; its checks and
  the realtime loop's pass (the command age within 2 ms + the delay), the delay took place. A
  realtime run (at realtime_factor 0.25: docs/fault_handling.md "Results"): ``serial``, alone on
  the machine, before the parallel part of make test.

Each scenario's CI duration is its full duration (the faults sit early in the run), so the
CI run is the scenario. fault_arm_malformed and fault_estop take about a minute each on a
loaded 2-core machine (5.5 s of arm_wrist with 400 malformed messages a second; 5 s of
mm_multi_task), fault_cart_drop about a minute (6 s of cart_straight with 119 lost-sample
waits of 0.1 s), fault_coordinator_restart about three (20 s of mm_multi_task): ``slow`` (make
test-slow, make paper); the other two stay in make test, and so do fault_cart_malformed (13-37 s
wall on the 2-core machine: cart_straight --ci, 16 s, with 500 malformed messages a second) and fault_teleop_malformed (28 s: mm_teleop --ci, itself in make test, with
100 a second), the malformed-input runs of the cart pusher's and the coordinator's inputs.
"""
import json

import pytest

from bringup_helpers import run_scenario_metrics

pytestmark = pytest.mark.integration

#: scenario -> checks that must be in its metrics.json and pass (besides every other check)
KEY_CHECKS = {
    'fault_bridge_kill': ['arm_controller_reports_stale_s', 'arm_controller_stops_commanding_s',
                          'platform_controller_reports_stale_s',
                          'platform_controller_stops_commanding_s',
                          'commands_finite_within_limits', 'coordinator_exit_status'],
    'fault_arm_malformed': ['completes_path', 'switches_to_joint_level',
                            'malformed_published_joint_states', 'malformed_published_ee_target',
                            'arm_rejected_total', 'commands_finite_within_limits',
                            'arm_controller_exit_status', 'clock_resets', 'deadline_misses'],
    'fault_estop': [f'{n}_{c}' for n in ('arm_controller', 'platform_controller', 'sim_bridge',
                                         'coordinator')
                    for c in ('refuses_rearm_while_true', 'rearmed_after_false', 'reports_estop',
                              'reports_release')]
    + ['platform_zero_twist_after_s', 'base_at_rest_s', 'arm_held_max_speed_radps',
       'base_moves_after_rearm_mps', 'base_speed_after_rearm_max_mps',
       'commands_finite_within_limits'],
    'fault_bridge_reset': ['reset_accepted', 'clock_jumped_back_once',
                           'second_pass_repeats_pose_m', 'second_pass_repeats_twist_mps',
                           'platform_controller_counts_reset', 'deadline_misses',
                           'platform_controller_exit_status'],
    'fault_cart_drop': ['push_force_rms_error_n', 'lateral_error_max_m', 'ekf_position_rms_m',
                        'dropped_share_scan', 'dropped_share_wrist_ft',
                        'bridge_deadline_misses'],
    'fault_coordinator_reset': ['reset_accepted', 'clock_jumped_back_once',
                                'second_pass_repeats_pose_m', 'second_pass_repeats_twist_mps',
                                'coordinator_counts_reset', 'arm_controller_counts_reset',
                                'platform_controller_counts_reset', 'deadline_misses',
                                'coordinator_exit_status'],
    'fault_cart_reset': ['reset_accepted', 'clock_jumped_back_once',
                         'second_pass_repeats_pose_m', 'second_pass_repeats_twist_mps',
                         'cart_pusher_counts_reset', 'arm_controller_counts_reset',
                         'platform_controller_counts_reset', 'deadline_misses',
                         'cart_pusher_exit_status'],
    'fault_platform_malformed': ['malformed_published_odom', 'platform_rejected_total',
                                 'deadline_misses', 'clock_resets', 'base_moves_mps',
                                 'commands_finite_within_limits',
                                 'platform_controller_exit_status'],
    'fault_cart_malformed': ['push_force_rms_error_n', 'lateral_error_max_m', 'ekf_position_rms_m',
                             'malformed_published_wrist_ft', 'malformed_published_scan',
                             'malformed_published_wrench_target', 'rejected_wrist_ft',
                             'rejected_scan', 'rejected_wrench_target', 'rejected_odom',
                             'rejected_joint_states', 'clock_resets',
                             'bridge_deadline_misses', 'commands_finite_within_limits',
                             'cart_pusher_exit_status', 'platform_controller_exit_status'],
    'fault_teleop_malformed': ['velocity_rms_error_mps', 'rest_speed_after_release_mps',
                               'motion_after_release_m', 'ee_distance_m', 'malformed_published_joy',
                               'rejected_joy', 'clock_resets', 'deadline_misses',
                               'commands_finite_within_limits', 'coordinator_exit_status'],
    'fault_cart_delay': ['push_force_rms_error_n', 'lateral_error_max_m', 'ekf_position_rms_m',
                         'delayed_joint_states', 'delay_s', 'realtime_command_age_p99_ms',
                         'realtime_arm_controller_ticks_answered',
                         'realtime_platform_controller_ticks_answered',
                         'realtime_no_deadline_misses'],
    'fault_coordinator_restart': ['node_restarted', 'goals_due', 'goals_reached',
                                  'restart_target_from_measured_m', 'restart_goal_kept',
                                  'restart_approaches_that_goal_m', 'arm_deadline_misses',
                                  'coordinator_exit_status', 'commands_finite_within_limits'],
}
#: deadline misses the fault causes by design: the bridge waits for a dead node's input
MISSES_EXPECTED = ('fault_bridge_kill', 'fault_coordinator_restart')
#: misses of the unfaulted scenario itself: cart_straight's first step (its first ee_target
#: waits for the first /odom); fault_cart_drop's bridge_deadline_misses counts the rest
MISSES_ALLOWED = {'fault_cart_drop': 1, 'fault_cart_malformed': 1}


#: over ~30 s of wall time under load: run by make test-slow / make paper
SLOW = ('fault_arm_malformed', 'fault_estop', 'fault_coordinator_restart', 'fault_cart_drop',
        'fault_coordinator_reset', 'fault_platform_malformed')
#: realtime runs: alone on the machine (make test's serial part)
REALTIME = ('fault_cart_delay',)


def _marks(s):
    return ([pytest.mark.slow] if s in SLOW else []) + ([pytest.mark.serial] if s in REALTIME
                                                         else [])


def test_every_fault_scenario_is_run_here():
    """Each config/scenarios/fault_*.yaml has its KEY_CHECKS entry (so it is run above)."""
    from pathlib import Path
    root = Path(__file__).resolve().parents[2] / 'config' / 'scenarios'
    assert sorted(p.stem for p in root.glob('fault_*.yaml')) == sorted(KEY_CHECKS)


@pytest.mark.parametrize('scenario', [pytest.param(s, marks=_marks(s))
                                      for s in sorted(KEY_CHECKS)])
def test_fault_scenario_checks_pass(tmp_path, scenario):
    p, m = run_scenario_metrics(tmp_path, [scenario], 900)
    assert m is not None, p.stdout + p.stderr
    checks = m['checks']
    missing = [c for c in KEY_CHECKS[scenario] if c not in checks]
    assert not missing, f'{scenario}: checks not evaluated: {missing}'
    assert p.returncode == 0 and m['ok'], json.dumps(checks, indent=1)
    if scenario not in MISSES_EXPECTED:
        assert m['deadline_misses'] <= MISSES_ALLOWED.get(scenario, 0), m['deadline_misses']
