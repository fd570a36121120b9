"""cpu_affinity in scenario files and --cpu-affinity: names, CPU lists, this machine's CPUs,
--compose (ROS-free; nothing is started)."""
import os

import pytest

from mm_bringup.errors import ScenarioError
from mm_bringup.scenario import (parse_cpu_affinity_args, resolve_cpu_affinity,
                                 validate_scenario)

NODES = ['sim_bridge', 'arm_controller', 'coordinator']
ALLOWED = frozenset({0, 1})


def test_scenario_and_cli_merge_cli_wins():
    plan, notes = resolve_cpu_affinity(
        NODES, False, {'sim_bridge': 0, 'arm_controller': [0], 'recorder': '1'},
        parse_cpu_affinity_args(['recorder=0-1', 'runner=1', 'coordinator=1']), ALLOWED)
    assert plan == {'sim_bridge': {0}, 'arm_controller': {0}, 'recorder': {0, 1},
                    'runner': {1}, 'coordinator': {1}}
    assert notes == []


def test_nothing_given_is_nothing():
    assert resolve_cpu_affinity(NODES, False, None, {}) == ({}, [])


def test_unknown_name_lists_the_valid_ones():
    with pytest.raises(ScenarioError) as e:
        resolve_cpu_affinity(NODES, False, None, {'bridge': '0'}, ALLOWED)
    assert "'bridge'" in str(e.value)
    assert 'sim_bridge, arm_controller, coordinator, compose, recorder, runner' in str(e.value)


@pytest.mark.parametrize('value', ['1-0', 'x', '', -1, [], True])
def test_bad_cpu_list(value):
    with pytest.raises(ScenarioError):
        resolve_cpu_affinity(NODES, False, {'sim_bridge': value}, None, ALLOWED)


def test_cpu_this_machine_does_not_allow():
    beyond = max(os.sched_getaffinity(0)) + 1
    with pytest.raises(ScenarioError) as e:
        resolve_cpu_affinity(NODES, False, None, {'sim_bridge': str(beyond)})
    assert f'CPU {beyond} not available' in str(e.value)


def test_compose_ignores_single_nodes_with_a_note():
    plan, notes = resolve_cpu_affinity(NODES, True, {'sim_bridge': 0, 'arm_controller': 0},
                                       {'compose': '0', 'recorder': '1'}, ALLOWED)
    assert plan == {'compose': {0}, 'recorder': {1}}
    assert len(notes) == 1 and 'sim_bridge, arm_controller ignored' in notes[0]
    plan, notes = resolve_cpu_affinity(NODES, False, None, {'compose': '0'}, ALLOWED)
    assert plan == {} and 'compose ignored' in notes[0]


def test_cli_item_syntax():
    assert parse_cpu_affinity_args([' a = 0-1 ', 'a=2']) == {'a': '2'}
    for bad in ('a', 'a=', '=0'):
        with pytest.raises(ScenarioError):
            parse_cpu_affinity_args([bad])


def test_scenario_key_is_validated():
    sc = {'duration_s': 1.0, 'nodes': ['sim_bridge'], 'smoke': True}
    validate_scenario(dict(sc, cpu_affinity={'sim_bridge': 0, 'runner': '1'}))
    with pytest.raises(ScenarioError, match='mapping'):
        validate_scenario(dict(sc, cpu_affinity='0'))
    with pytest.raises(ScenarioError, match="no process 'arm_controller'"):
        validate_scenario(dict(sc, cpu_affinity={'arm_controller': 0}))
    with pytest.raises(ScenarioError, match='reversed'):
        validate_scenario(dict(sc, cpu_affinity={'sim_bridge': '3-1'}))
