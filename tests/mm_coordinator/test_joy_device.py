"""joy_device: js_event parsing (ROS-free) and the node reading a FIFO as its device (tier 2)."""
import os
import struct
import time

import pytest

from mm_common.errors import InvalidParameter
from mm_coordinator.joy_device import JS_AXIS, JS_BUTTON, JS_EVENT, JS_INIT, JoyDeviceParams, JoyState


def _rec(value: int, kind: int, number: int, t_ms: int = 0) -> bytes:
    """One 8-byte js_event record (little endian u32 time, s16 value, u8 type, u8 number)."""
    return struct.pack('<IhBB', t_ms, value, kind, number)


def test_record_layout_is_the_kernel_js_event():
    """The record is 8 bytes: u32 time [ms], s16 value, u8 type, u8 number."""
    assert JS_EVENT.size == 8
    assert JS_EVENT.unpack(_rec(-5, JS_AXIS, 3, 77)) == (77, -5, JS_AXIS, 3)


@pytest.mark.parametrize('value, expected', [
    (0, 0.0), (32767, 1.0), (-32767, -1.0), (-32768, -1.0),
    (int(0.05 * 32767), 0.0),                      # inside the dead zone
    (int(0.525 * 32767), pytest.approx(0.5, abs=1e-4)),   # rescaled: (0.525 - 0.05) / 0.95
])
def test_axis_scaling_and_deadzone(value, expected):
    """Axes scale to [-1, 1]; |v| <= deadzone is 0, the rest keeps the full range."""
    s = JoyState(0.05)
    assert s.apply(_rec(value, JS_AXIS | JS_INIT, 0))
    assert s.axes == [expected]


def test_buttons_initial_state_and_growth():
    """Buttons are 0/1; initial-state records (0x80) always count as a change, other records
    only when the value changes; the arrays grow to the highest number seen; an unknown record
    type changes nothing."""
    s = JoyState()
    s.apply(_rec(1, JS_BUTTON | JS_INIT, 2))
    s.apply(_rec(12000, JS_AXIS | JS_INIT, 1))
    assert s.buttons == [0, 0, 1] and len(s.axes) == 2 and s.axes[0] == 0.0
    assert s.apply(_rec(0, JS_BUTTON, 2))
    assert s.buttons == [0, 0, 0]
    assert not s.apply(_rec(0, JS_BUTTON, 2))           # no change: nothing to publish
    assert not s.apply(_rec(12000, JS_AXIS, 1))
    assert not s.apply(_rec(1, 0x04, 0))


def test_params_refuse_an_empty_device():
    """An empty device name is refused with the reason."""
    with pytest.raises(InvalidParameter, match='device'):
        JoyDeviceParams(device='')


@pytest.mark.node
def test_node_publishes_joy_from_a_fifo(ctx, tmp_path):
    """The node opens a FIFO as its device; js_event records written into it become /joy
    messages with the scaled axes and the buttons (a dead-man press and release), and a record
    split across two writes is assembled (autorepeat republishes the state while it holds)."""
    rclpy = pytest.importorskip('rclpy')
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from sensor_msgs.msg import Joy

    from mm_common import topics
    from mm_coordinator.joy_device import JoyDeviceNode

    fifo = tmp_path / 'js0'
    os.mkfifo(fifo)
    node = JoyDeviceNode(context=ctx, parameter_overrides=[
        Parameter('device', value=str(fifo)), Parameter('autorepeat_rate', value=50.0),
        Parameter('deadzone', value=0.0)])
    probe = rclpy.create_node('probe', context=ctx)
    got = []
    probe.create_subscription(Joy, topics.JOY, got.append, topics.sensor_qos(100))
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    ex.add_node(probe)

    def spin_until(cond, timeout=10.0):
        t0 = time.monotonic()
        while not cond() and time.monotonic() - t0 < timeout:
            ex.spin_once(timeout_sec=0.02)
        return cond()

    try:
        spin_until(lambda: node._fd is not None, 5.0)      # opened (non-blocking, no writer yet)
        assert node._fd is not None
        w = os.open(fifo, os.O_WRONLY)
        assert spin_until(lambda: node.count_subscribers(topics.JOY) > 0
                          and probe.count_publishers(topics.JOY) > 0)
        spin_until(lambda: False, 0.3)                      # both ends matched
        os.write(w, _rec(1, JS_BUTTON | JS_INIT, 0) + _rec(0, JS_AXIS | JS_INIT, 1))
        assert spin_until(lambda: got and list(got[-1].buttons[:1]) == [1])
        rec = _rec(-32767, JS_AXIS, 1)
        os.write(w, rec[:3])                                # a record split across two writes
        spin_until(lambda: False, 0.1)
        os.write(w, rec[3:])
        assert spin_until(lambda: got and len(got[-1].axes) == 2 and got[-1].axes[1] == -1.0)
        os.write(w, _rec(0, JS_BUTTON, 0))                  # dead-man released
        assert spin_until(lambda: got[-1].buttons[0] == 0)
        assert got[-1].axes[1] == -1.0 and got[-1].header.frame_id == 'joy'
        os.close(w)
    finally:
        ex.shutdown()
        node.destroy_node()
        probe.destroy_node()
