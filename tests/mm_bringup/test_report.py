"""What mm-scenario prints about a run (scenario_cli._report): lost messages and SCHED_FIFO."""
from pathlib import Path

from mm_bringup.scenario_cli import _report


def _metrics(**kw):
    m = {'scenario': 'x', 'variant': None, 'sim_time_s': 1.0, 'wall_time_s': 1.0,
         'real_time_factor': 1.0, 'deadline_misses': 0, 'checks': {},
         'recording': {'lost': {}, 'dropped': 0}, 'failures': [], 'failed_checks': [],
         'thread_priority': {}}
    m.update(kw)
    return m


def test_lost_messages_are_a_warning(capsys):
    _report(_metrics(recording={'lost': {'/clock': 5}, 'dropped': 2}), Path('/tmp/r'))
    err = capsys.readouterr().err
    assert 'WARNING: the recording misses 7 messages' in err
    assert 'SCHED_FIFO' not in err


def test_lost_messages_under_sched_fifo_name_the_processes(capsys):
    _report(_metrics(recording={'lost': {'/clock': 5}, 'dropped': 0},
                     thread_priority={'sim_bridge': 20, 'platform_controller': 20,
                                      'recorder': 30}), Path('/tmp/r'))
    err = capsys.readouterr().err
    assert 'WARNING: sim_bridge, platform_controller ran under SCHED_FIFO' in err
    assert 'Thread priority' in err


def test_nothing_lost_nothing_said(capsys):
    _report(_metrics(thread_priority={'sim_bridge': 20}), Path('/tmp/r'))
    assert 'WARNING' not in capsys.readouterr().err
