"""A recording that misses messages fails the run (metrics.incomplete_recording), and what
mm-scenario prints about it (scenario_cli._report)."""
from pathlib import Path

from mm_bringup.metrics import incomplete_recording
from mm_bringup.scenario_cli import _report


def _metrics(**kw):
    m = {'scenario': 'x', 'variant': None, 'sim_time_s': 1.0, 'wall_time_s': 1.0,
         'real_time_factor': 1.0, 'deadline_misses': 0, 'checks': {},
         'recording': {'lost': {}, 'dropped': 0}, 'failures': [], 'failed_checks': [],
         'thread_priority': {}}
    m.update(kw)
    return m


def test_a_complete_recording_is_no_failure():
    assert incomplete_recording({'lost': {}, 'dropped': 0}) is None
    assert incomplete_recording({'lost': {'/clock': 0}, 'dropped': 0}) is None
    assert incomplete_recording({}) is None                  # no metadata: nothing to say


def test_lost_or_dropped_messages_are_a_failure_that_names_them():
    msg = incomplete_recording({'lost': {'/clock': 5, '/odom': 0, '/joint_states': 2},
                                'dropped': 3})
    assert msg.startswith('the recording is incomplete: 7 messages lost in DDS '
                          '(/clock: 5, /joint_states: 2), 3 dropped by the recorder')
    assert 'checks were computed from part of the run' in msg
    assert 'dropped by the recorder' in incomplete_recording({'lost': {}, 'dropped': 1})


def test_under_sched_fifo_the_processes_are_named(capsys):
    _report(_metrics(recording={'lost': {'/clock': 5}, 'dropped': 0},
                     failures=[incomplete_recording({'lost': {'/clock': 5}})],
                     thread_priority={'sim_bridge': 20, 'platform_controller': 20,
                                      'recorder': 30}), Path('/tmp/r'))
    err = capsys.readouterr().err
    assert 'note: sim_bridge, platform_controller ran under SCHED_FIFO' in err
    assert 'FAILURE: the recording is incomplete: 5 messages lost' in err


def test_nothing_lost_nothing_said(capsys):
    _report(_metrics(thread_priority={'sim_bridge': 20}), Path('/tmp/r'))
    err = capsys.readouterr().err
    assert 'SCHED_FIFO' not in err and 'FAILURE' not in err


def test_reported_comparisons_are_printed_as_info(capsys):
    """An evaluation's reported comparisons (not checks) are printed as INFO lines with both
    values and whether they hold; a run without any prints no INFO."""
    reported = {'lower_passage_error_than_dls': {'value': 1.0e-3, 'limit': 0.9e-3, 'op': '<=',
                                                 'ok': False},
                'lower_peak_torque_than_dls': {'value': 26.0, 'limit': 27.0, 'op': '<=',
                                               'ok': True}}
    _report(_metrics(reported=reported), Path('/tmp/r'))
    out = capsys.readouterr().out
    assert ('INFO lower_passage_error_than_dls: 0.001 <= 0.0009 (does not hold; reported, not a '
            'check)') in out
    assert 'INFO lower_peak_torque_than_dls: 26.0 <= 27.0 (holds; reported, not a check)' in out
    _report(_metrics(), Path('/tmp/r'))
    assert 'INFO' not in capsys.readouterr().out
