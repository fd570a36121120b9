"""Link faults of the bridge (mm_sim_bridge.link_faults, SimBridgeParams drop/delay fields): ROS-free."""

import numpy as np
import pytest

from mm_common.errors import InvalidParameter
from mm_sim_bridge.link_faults import DROPPABLE_TOPICS, DelayLine, drop_uniform, dropped
from mm_sim_bridge.params import SimBridgeParams


def test_drops_are_seeded_deterministic_and_near_the_fraction():
    steps = range(0, 200_000, 1)
    a = [dropped(17, 'wrist_ft', k, 0.1) for k in steps]
    assert a == [dropped(17, 'wrist_ft', k, 0.1) for k in steps]        # same seed: same drops
    assert a != [dropped(18, 'wrist_ft', k, 0.1) for k in steps]        # another seed: others
    share = np.mean(a)
    assert abs(share - 0.1) < 0.005                       # 200k Bernoulli(0.1): sd 0.00067
    # topics are independent streams (a scan at step k is not dropped because F/T is)
    b = [dropped(17, 'scan', k, 0.1) for k in steps]
    assert abs(np.mean(np.array(a) & np.array(b)) - 0.01) < 0.002
    assert not any(dropped(17, 'scan', k, 0.0) for k in range(1000))


def test_drop_uniform_in_unit_interval_and_unknown_topic_refused():
    u = [drop_uniform(3, t, k) for t in DROPPABLE_TOPICS for k in range(2000)]
    assert 0.0 <= min(u) and max(u) < 1.0
    assert abs(np.mean(u) - 0.5) < 0.02
    with pytest.raises(ValueError):
        drop_uniform(3, 'cmd_vel', 0)


def test_params_refuse_drops_that_break_the_lockstep_and_lockstep_delays():
    p = SimBridgeParams(drop_topics=('scan', 'wrist_ft'), drop_fraction=0.1,
                        lockstep_inputs=('arm_effort', 'cmd_vel', 'ee_target'))
    assert p.dropped_topics == ('scan', 'wrist_ft')
    assert SimBridgeParams().dropped_topics == ()
    with pytest.raises(InvalidParameter, match='odom cannot be dropped'):
        SimBridgeParams(drop_topics=('odom',), drop_fraction=0.1, lockstep_inputs=('cmd_vel',))
    with pytest.raises(InvalidParameter, match='joint_states cannot be dropped'):
        SimBridgeParams(drop_topics=('joint_states',), drop_fraction=0.1,
                        lockstep_inputs=('arm_effort',))
    with pytest.raises(InvalidParameter, match='drop_topics must be a subset'):
        SimBridgeParams(drop_topics=('cmd_vel',), drop_fraction=0.1)
    with pytest.raises(InvalidParameter, match='needs mode realtime'):
        SimBridgeParams(delay_topics=('joint_states',), publish_delay_s=0.002)
    p = SimBridgeParams(mode='realtime', delay_topics=('joint_states',), publish_delay_s=0.002)
    assert p.delayed_topics == ('joint_states',)


def test_delay_line_publishes_in_order_after_the_delay():
    """Held samples go out at the first pump at or after due time + delay, oldest first; the
    stepping loop sleeps no later than next_due."""
    got = []
    line = DelayLine(0.002)
    for i in range(5):            # due at 10.000, 10.001, ... s (the steps' scheduled times)
        line.push(got.append, i, 10.0 + 0.001 * i)
    assert line.next_due() == pytest.approx(10.002)
    assert line.pump(10.0019) == 0 and got == []
    assert line.pump(10.0035) == 2 and got == [0, 1]
    assert line.next_due() == pytest.approx(10.004)
    assert line.pump(11.0) == 3 and got == [0, 1, 2, 3, 4]
    assert line.next_due() is None and line.pump(12.0) == 0
    assert line.published == 5 and len(line.lateness_s) == 5
    line.push(got.append, 5, 20.0)
    line.close()                  # what is still held is never published
    assert line.next_due() is None and line.pump(30.0) == 0 and got[-1] == 4
    with pytest.raises(ValueError):
        DelayLine(0.0)
