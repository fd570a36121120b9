"""mm_arm_ctrl.command_age: applied-effort echoes matched to the commands that produced them."""
import pytest

from mm_arm_ctrl.command_age import CommandAgeTracker

STEP = 1_000_000


def test_lockstep_echo_is_age_zero_and_realtime_one_step():
    """The command answering step j, applied at j (echoed at j+1), has age 0; applied one step
    later (echoed at j+2), one step."""
    tr = CommandAgeTracker()
    tr.sent([1.0, 2, 3, 4, 5, 6], 5 * STEP)
    assert tr.echoed([1.0, 2, 3, 4, 5, 6], 6 * STEP, STEP) == 0
    tr.sent([1.5, 2, 3, 4, 5, 6], 7 * STEP)
    assert tr.echoed([1.5, 2, 3, 4, 5, 6], 9 * STEP, STEP) == STEP
    s = tr.summary_ms()
    assert s['command_age_matched'] == 2 and s['command_age_max_ms'] == pytest.approx(1.0)


def test_unmatched_echoes_are_counted_not_aged():
    """A clamped or held torque matches no sent command: counted as unmatched."""
    tr = CommandAgeTracker()
    tr.sent([1.0] * 6, 0)
    assert tr.echoed([0.5] * 6, STEP, STEP) is None
    assert tr.summary_ms() == {'command_age_matched': 0.0, 'command_age_unmatched': 1.0}


def test_only_the_last_commands_are_kept():
    """Beyond ``keep`` sent commands the oldest are forgotten."""
    tr = CommandAgeTracker(keep=2)
    for k in range(3):
        tr.sent([float(k)] * 6, k * STEP)
    assert tr.echoed([0.0] * 6, 5 * STEP, STEP) is None
    assert tr.echoed([2.0] * 6, 5 * STEP, STEP) == 2 * STEP


def test_percentiles_from_the_histogram():
    """99 commands of age 1 step and one of 5 steps: p50 = p99 = 1 step, max 5."""
    tr = CommandAgeTracker(keep=200)
    for k in range(100):
        tr.sent([float(k)] * 6, k * STEP)
        tr.echoed([float(k)] * 6, (k + (6 if k == 50 else 2)) * STEP, STEP)
    s = tr.summary_ms()
    assert (s['command_age_p50_ms'], s['command_age_p99_ms'], s['command_age_max_ms']) == \
        (1.0, 1.0, 5.0)
    assert tr.percentile_ns(100) == 5 * STEP
