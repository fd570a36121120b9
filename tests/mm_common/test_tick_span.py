"""TickSpan / answered_share: the share of sensor messages a controller answered, counted by
the controller itself (ROS-free)."""
import pytest

from mm_common.ros.tick_span import TickSpan, answered_share

MS = 1_000_000


def test_every_message_answered_is_one():
    s = TickSpan()
    for k in range(500, 1500):            # first tick at 0.5 s (a late start is not counted)
        s.tick(k * MS)
    d = s.diagnostics()
    assert d == {'span_ticks': 1000.0, 'span_first_stamp_s': 0.5, 'span_last_stamp_s': 1.499}
    assert answered_share(d['span_ticks'], d['span_first_stamp_s'], d['span_last_stamp_s'],
                          0.001) == 1.0


def test_missed_messages_lower_the_share():
    s = TickSpan()
    for k in range(1000):
        if k % 4:                         # every fourth state missed
            s.tick(k * MS)
    d = s.diagnostics()
    share = answered_share(d['span_ticks'], d['span_first_stamp_s'], d['span_last_stamp_s'], 1e-3)
    assert share == pytest.approx(750 / 999)


def test_reset_counts_the_new_epoch_only():
    s = TickSpan()
    for k in range(100):
        s.tick(k * 10 * MS)
    s.reset()
    assert s.diagnostics()['span_ticks'] == 0.0 and s.diagnostics()['span_first_stamp_s'] == -1.0
    for k in range(10):
        s.tick(k * 10 * MS)
    d = s.diagnostics()
    assert answered_share(d['span_ticks'], d['span_first_stamp_s'], d['span_last_stamp_s'],
                          0.01) == 1.0


@pytest.mark.parametrize('args', [(0, -1.0, -1.0, 1e-3), (5, 1.0, 0.5, 1e-3), (5, 0.0, 1.0, 0.0)])
def test_no_tick_or_nonsense_gives_none(args):
    assert answered_share(*args) is None
