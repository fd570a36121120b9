"""thread_priority in scenario files and --thread-priority: names, priorities, whether this
machine permits SCHED_FIFO, --compose (ROS-free; nothing is started)."""
import pytest

from mm_bringup.errors import ScenarioError
from mm_bringup.scenario import PROCESS_SETTINGS, validate_scenario
from mm_common import thread_priority as tp

NODES = ['sim_bridge', 'arm_controller', 'coordinator']
KIND = PROCESS_SETTINGS['thread_priority']


@pytest.fixture
def permitted(monkeypatch):
    """As if this machine permitted SCHED_FIFO (the check is tested separately)."""
    monkeypatch.setattr(tp, 'check_permitted', lambda prio, what='': None)


def test_scenario_and_cli_merge_cli_wins(permitted):
    plan, notes = KIND.resolve(NODES, False, {'sim_bridge': 20, 'arm_controller': '20'},
                               KIND.parse_args(['arm_controller=30', 'runner=5']))
    assert plan == {'sim_bridge': 20, 'arm_controller': 30, 'runner': 5}
    assert notes == []


def test_nothing_given_is_nothing():
    assert KIND.resolve(NODES, False, None, {}) == ({}, [])


def test_unknown_name_and_bad_priority():
    with pytest.raises(ScenarioError) as e:
        KIND.resolve(NODES, False, None, {'bridge': '20'})
    assert "--thread-priority: no process 'bridge'; valid names: sim_bridge" in str(e.value)
    with pytest.raises(ScenarioError) as e:
        KIND.resolve(NODES, False, {'sim_bridge': 120}, {})
    assert 'thread_priority sim_bridge: priority 120 out of range' in str(e.value)


def test_not_permitted_is_refused_before_anything_starts(monkeypatch):
    def deny(*_a, **_k):
        raise PermissionError(1, 'Operation not permitted')
    monkeypatch.setattr(tp.os, 'sched_setscheduler', deny)
    with pytest.raises(ScenarioError) as e:
        KIND.resolve(NODES, False, None, {'sim_bridge': '20'})
    assert 'thread priority of sim_bridge: SCHED_FIFO priority 20 is not permitted' in str(e.value)


def test_compose_ignores_single_nodes_with_a_note(permitted):
    plan, notes = KIND.resolve(NODES, True, {'sim_bridge': 20}, {'compose': '20'})
    assert plan == {'compose': 20}
    assert notes and 'thread priority of sim_bridge ignored' in notes[0]
    plan, notes = KIND.resolve(NODES, False, None, {'compose': '20'})
    assert plan == {} and 'thread priority of compose ignored (no --compose)' in notes[0]


def test_cli_item_syntax():
    assert KIND.parse_args(['sim_bridge = 20', 'sim_bridge=30']) == {'sim_bridge': '30'}
    for bad in ('sim_bridge', '=20', 'sim_bridge='):
        with pytest.raises(ScenarioError) as e:
            KIND.parse_args([bad])
        assert '--thread-priority expects NAME=VALUE (e.g. sim_bridge=20)' in str(e.value)


def test_scenario_key_is_validated():
    from mm_bringup.scenario import load_scenario
    sc = load_scenario('smoke')
    validate_scenario(dict(sc, thread_priority={'sim_bridge': 20, 'runner': '0'}))
    with pytest.raises(ScenarioError, match='thread_priority must be a mapping'):
        validate_scenario(dict(sc, thread_priority=20))
    with pytest.raises(ScenarioError, match="no process 'arm_controller'"):
        validate_scenario(dict(sc, thread_priority={'arm_controller': 20}))
    with pytest.raises(ScenarioError, match='out of range'):
        validate_scenario(dict(sc, thread_priority={'sim_bridge': 100}))


# --------------------------------------------------------------- the realtime loop's default
from mm_bringup.scenario_cli import (REALTIME_LOOP_PRIORITY, REALTIME_RECORDER_PRIORITY,  # noqa: E402
                                     _process_plan, realtime_loop_priorities)


def _rt(nodes, realtime=True, compose=False, scenario=None, cli=None):
    return realtime_loop_priorities(nodes, compose, realtime, {'thread_priority': scenario},
                                    {'thread_priority': cli or {}})


def test_realtime_loop_gets_sched_fifo_by_default(permitted):
    maps, note = _rt(NODES)
    loop = {'sim_bridge': 50, 'arm_controller': 49, 'coordinator': 47, 'recorder': 10}
    assert maps['thread_priority'] == loop
    assert ('realtime loop under SCHED_FIFO: sim_bridge=50  arm_controller=49  coordinator=47  '
            'recorder=10') in note
    plan = _process_plan(NODES, False, {'thread_priority': None}, {}, quiet=True, realtime=True)
    assert plan['thread_priority'] == loop
    # the bridge above the 1 kHz controller above the 100 Hz one above the target sources
    p = REALTIME_LOOP_PRIORITY
    assert p['sim_bridge'] > p['arm_controller'] > p['platform_controller'] > p['coordinator'] \
        > p['cart_pusher']
    assert 'recorder' not in p and 'runner' not in p
    assert 0 < REALTIME_RECORDER_PRIORITY < min(p.values())    # below the whole loop


def test_realtime_default_only_fills_what_the_run_leaves_unset(permitted):
    maps, _ = _rt(NODES, scenario={'arm_controller': 30}, cli={'sim_bridge': '0'})
    assert maps['thread_priority'] == {'coordinator': 47, 'recorder': 10, 'arm_controller': 30}
    off = {n: '0' for n in NODES}
    plan = _process_plan(NODES, False, {'thread_priority': None}, {'thread_priority': off},
                         quiet=True, realtime=True)
    assert plan['thread_priority'] == {n: 0 for n in NODES}     # opted out: no FIFO recorder
    maps, _ = _rt(NODES, cli={'recorder': '0'})
    assert 'recorder' not in maps['thread_priority']             # the recorder opted out
    maps, _ = _rt(NODES, cli={'sim_bridge': '8', 'arm_controller': '6', 'coordinator': '7'})
    assert maps['thread_priority']['recorder'] == 5              # below the lowest of the loop
    maps, _ = _rt(['sim_bridge', 'platform_controller'], scenario={'sim_bridge': 40})
    assert maps['thread_priority'] == {'platform_controller': 48, 'recorder': 10,
                                       'sim_bridge': 40}


def test_no_default_in_lockstep_composed_or_without_a_loop(permitted):
    for kw in ({'realtime': False}, {'compose': True}):
        maps, note = _rt(NODES, **kw)
        assert maps['thread_priority'] is None and note is None
    maps, note = _rt(['sim_bridge'])                # the bridge alone (smoke): no loop
    assert maps['thread_priority'] is None and note is None


def test_realtime_default_not_permitted_runs_at_sched_other_with_a_note(monkeypatch):
    def deny(*_a, **_k):
        raise PermissionError(1, 'Operation not permitted')
    monkeypatch.setattr(tp.os, 'sched_setscheduler', deny)
    maps, note = _rt(NODES)
    assert maps['thread_priority'] is None
    assert note.startswith('realtime loop at SCHED_OTHER (the default SCHED_FIFO priorities are '
                           'not permitted here: ')
