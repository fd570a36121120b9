"""evaluation.loop.loop_checks: the realtime loop's checks, and the command-age limit of a run
whose bridge delays /joint_states."""
from types import SimpleNamespace

from mm_bringup.evaluation.loop import (REALTIME_LIMITS, injected_joint_state_delay_ms,
                                        loop_checks)


def _run(bridge):
    return SimpleNamespace(params={'sim_bridge': {'mode': 'realtime', **bridge},
                                   'arm_controller': {}})


def test_the_injected_delay_is_read_from_the_bridge_parameters():
    assert injected_joint_state_delay_ms({}) == 0.0
    assert injected_joint_state_delay_ms({'delay_topics': ['none'],
                                          'publish_delay_s': 0.002}) == 0.0
    assert injected_joint_state_delay_ms({'delay_topics': ['wrist_ft'],
                                          'publish_delay_s': 0.002}) == 0.0
    assert injected_joint_state_delay_ms({'delay_topics': ['joint_states']}) == 0.0
    assert injected_joint_state_delay_ms({'delay_topics': ['scan', 'joint_states'],
                                          'publish_delay_s': 0.002}) == 2.0


def test_a_joint_states_delay_adds_to_the_command_age_limit_only():
    """The age counts from the state's stamp: a 2 ms delay is in every age, so the limit is
    2 ms + 2 ms; ticks answered and deadline misses keep their limits."""
    m = {'arm_controller.command_age_p99_ms': 3.0, 'arm_controller.ticks_answered': 0.99,
         'sim_bridge.deadline_misses': 0.0}
    plain = loop_checks(_run({}), m)
    assert plain['realtime_command_age_p99_ms'].limit == REALTIME_LIMITS['command_age_p99_ms']
    assert not plain['realtime_command_age_p99_ms'].ok
    late = loop_checks(_run({'delay_topics': ['joint_states'], 'publish_delay_s': 0.002}), m)
    age = late['realtime_command_age_p99_ms']
    assert age.limit == REALTIME_LIMITS['command_age_p99_ms'] + 2.0 and age.ok
    assert 'injected /joint_states delay' in age.note
    assert late['realtime_arm_controller_ticks_answered'].limit == \
        plain['realtime_arm_controller_ticks_answered'].limit
    m['arm_controller.command_age_p99_ms'] = 5.0
    assert not loop_checks(_run({'delay_topics': ['joint_states'], 'publish_delay_s': 0.002}),
                           m)['realtime_command_age_p99_ms'].ok
    assert loop_checks(SimpleNamespace(params={'sim_bridge': {}, 'arm_controller': {}}), m) == {}
