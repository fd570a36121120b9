"""Unit tests of the fail-safe building blocks: the e-stop latch, input health, command guard."""
import math

import numpy as np
import pytest
from hypothesis import given, strategies as st

from mm_common.ros.command_guard import CommandGuard, guard_command
from mm_common.ros.estop import EstopLatch
from mm_common.ros.input_health import InputHealth


# ---------------------------------------------------------------- e-stop latch
def test_true_engages_and_rearm_needs_a_false_first():
    e = EstopLatch()
    assert not e.engaged
    assert e.on_message(True) is True
    assert e.engaged
    ok, why = e.rearm()
    assert not ok and 'still true' in why and e.engaged
    e.on_message(False)
    assert e.engaged and e.release_seen          # a false alone does not release
    ok, why = e.rearm()
    assert ok and not e.engaged
    assert (e.engagements, e.rearms, e.refused_rearms) == (1, 1, 1)


def test_a_true_after_the_false_needs_a_new_false():
    e = EstopLatch()
    e.on_message(True)
    e.on_message(False)
    e.on_message(True)
    assert not e.rearm()[0] and e.engaged
    e.on_message(False)
    assert e.rearm()[0] and not e.engaged


def test_false_or_rearm_when_not_engaged_changes_nothing():
    e = EstopLatch()
    e.on_message(False)
    assert not e.engaged and not e.release_seen
    assert e.rearm() == (True, 'not engaged: nothing to re-arm')
    assert e.rearms == 0


@given(st.lists(st.booleans(), min_size=1, max_size=60))
def test_a_flapping_estop_never_releases_without_rearm(seq):
    """Whatever sequence of /estop samples arrives after a true, the latch stays engaged."""
    e = EstopLatch()
    e.on_message(True)
    for v in seq:
        e.on_message(v)
        assert e.engaged
    # a rearm succeeds exactly when a false came after the last true
    last_true = max((i for i, v in enumerate(seq) if v), default=-1)
    released = any(not v for v in seq[last_true + 1:])
    ok, _ = e.rearm()
    assert ok is released and e.engaged is (not released)


# ---------------------------------------------------------------- input health
class _Log:
    def __init__(self):
        self.lines = []

    def warning(self, s):
        self.lines.append(('W', s))

    def info(self, s):
        self.lines.append(('I', s))


def test_stale_transitions_are_logged_once_and_keyed_per_input():
    log = _Log()
    h = InputHealth(log)
    h.add('ee_target', '/ee_target', 'holding position')
    h.add('odom', '/odom')
    for _ in range(50):
        h.set_stale('ee_target', True)
    d = h.diagnostics()
    assert d['stale_inputs'] == 'ee_target'
    assert d['stale.ee_target'] is True and d['stale.odom'] is False
    assert d['stale_episodes.ee_target'] == 1
    assert len(log.lines) == 1 and 'holding position' in log.lines[0][1]
    h.set_stale('ee_target', False)
    assert h.diagnostics()['stale_inputs'] == 'none'
    assert log.lines[-1][0] == 'I' and len(log.lines) == 2


def test_rejections_counted_per_reason_and_logged_once_per_burst():
    log, now = _Log(), [0.0]
    h = InputHealth(log, throttle_s=5.0, wall=lambda: now[0])
    h.add('joint_states', '/joint_states')
    for i in range(100):                    # 100 Hz for 1 s
        now[0] = i * 0.01
        h.rejected('joint_states', 'non_finite' if i % 2 else 'wrong_size')
    assert len(log.lines) == 1
    now[0] = 6.0
    h.rejected('joint_states', 'wrong_names')
    assert len(log.lines) == 2 and '99 more' in log.lines[1][1]
    d = h.diagnostics()
    assert d['rejected.joint_states.non_finite'] == 50
    assert d['rejected.joint_states.wrong_size'] == 50
    assert d['rejected.joint_states.wrong_names'] == 1
    assert d['rejected_total'] == 101 == h.rejected_count('joint_states')


# ---------------------------------------------------------------- command guard
def test_guard_passes_a_good_command_unchanged():
    out, why = guard_command([1.0, -2.0], [5.0, 5.0])
    assert why is None and out.tolist() == [1.0, -2.0]


@pytest.mark.parametrize('values,reason', [([math.nan, 0.0], 'non_finite'),
                                           ([math.inf, 0.0], 'non_finite'),
                                           ([1.0], 'wrong_size'), (None, 'wrong_size'),
                                           ([1.0, 2.0, 3.0], 'wrong_size')])
def test_guard_replaces_bad_commands_by_the_fallback(values, reason):
    out, why = guard_command(values, [5.0, 5.0], fallback=[0.5, 9.0])
    assert why == reason and out.tolist() == [0.5, 5.0]     # fallback clipped too
    out, _ = guard_command(values, [5.0, 5.0], fallback=[math.nan, 0.0])
    assert out.tolist() == [0.0, 0.0]                       # a bad fallback: zeros


@given(st.lists(st.floats(allow_nan=True, allow_infinity=True, width=64), min_size=0,
                max_size=8),
       st.lists(st.floats(min_value=1e-3, max_value=1e6), min_size=1, max_size=8))
def test_guard_output_is_always_finite_and_within_limits(values, limits):
    out, why = guard_command(values, limits)
    lim = np.asarray(limits)
    assert out.shape == lim.shape and np.all(np.isfinite(out))
    assert np.all(np.abs(out) <= lim)
    if why is None:
        assert out.tolist() == [float(v) for v in values]


def test_command_guard_counts_and_logs_once_per_burst():
    log, now = _Log(), [0.0]
    g = CommandGuard('/cmd_vel', [1.0, 1.0, 3.0], log, wall=lambda: now[0])
    for _ in range(10):
        g.check([math.nan, 0, 0])
    g.check([2.0, 0, 0])
    assert g.diagnostics() == {'command_wrong_size': 0, 'command_non_finite': 10,
                               'command_clamped': 1}
    assert len(log.lines) == 1
    with pytest.raises(ValueError):
        CommandGuard('x', [0.0, 1.0])


def test_stamp_epochs_reset_once_per_jump_back():
    """Each input's stamps are compared with its own: out-of-order inputs are no jump; the first
    older stamp of any input is one reset, and the other inputs' first samples of the new
    timeline do not start another."""
    from mm_common.ros.stamp_epochs import StampEpochs
    e = StampEpochs()
    assert not e.observe('odom', 100) and not e.observe('scan', 90)   # scan behind odom: fine
    assert not e.observe('odom', 110) and not e.observe('scan', 100)
    assert e.observe('scan', 0)                                        # the reset
    assert e.resets == 1 and e.last_jump_ns == 100
    assert not e.observe('odom', 0) and not e.observe('odom', 10) and not e.observe('scan', 10)
    assert e.observe('odom', 5) and e.resets == 2
    assert e.diagnostics() == {'clock_resets': 2, 'clock_jump_back_s': 5e-9}
