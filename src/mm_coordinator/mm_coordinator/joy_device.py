"""The ``joy_device`` node: /joy (sensor_msgs/Joy) from a Linux joystick (/dev/input/js*).

The ROS ``joy`` package is not installable from PyPI; on a ROS install ``ros2 run joy joy_node``
does the same. The device delivers 8-byte ``js_event`` records (little endian): u32 time [ms],
s16 value, u8 type (0x01 button, 0x02 axis, 0x80 the initial-state flag), u8 number. Axes are
scaled to [-1, 1] (value / 32767) with the ``deadzone`` of the joy node (values inside it are 0,
the rest rescaled to keep the range), buttons are 0/1; the arrays grow to the highest number
seen. A message is published on every change (initial-state records included) and, with
``autorepeat_rate`` > 0 [Hz], repeated at that rate while nothing changes, stamped with the
node's clock. A device that cannot be opened, or disappears, is retried every second (logged
once); a short read is discarded.
"""
from __future__ import annotations

import dataclasses
import os
import struct

from rclpy.node import Node
from sensor_msgs.msg import Joy

from mm_common import topics
from mm_common.errors import InvalidParameter
from mm_common.param_fields import field, float_field
from mm_common.ros.node_main import main_for
from mm_common.ros.params import ParameterSnapshot

JS_EVENT = struct.Struct('<IhBB')
JS_BUTTON, JS_AXIS, JS_INIT = 0x01, 0x02, 0x80


@dataclasses.dataclass(frozen=True)
class JoyDeviceParams:
    """Parameters of ``joy_device`` (the joy node's names)."""

    device: str = field('/dev/input/js0', 'joystick device (a js_event stream)', read_only=True)
    deadzone: float = float_field(0.05, 'axis dead zone around 0, as a fraction of full scale',
                                  0.0, 0.99)
    autorepeat_rate: float = float_field(20.0, 'republish the last state at this rate while '
                                         'nothing changes (0: only on changes) [Hz]', 0.0, 1000.0)
    frame_id: str = field('joy', 'header frame_id of /joy')

    def __post_init__(self):
        if not self.device:
            raise InvalidParameter('device must name a joystick device, got an empty string')


class JoyState:
    """Axes and buttons from js_event records (ROS-free)."""

    def __init__(self, deadzone: float = 0.05):
        self.deadzone = float(deadzone)
        self.axes: list[float] = []
        self.buttons: list[int] = []

    def scale(self, value: int) -> float:
        v = max(-1.0, min(1.0, value / 32767.0))
        if abs(v) <= self.deadzone:
            return 0.0
        return (abs(v) - self.deadzone) / (1.0 - self.deadzone) * (1.0 if v > 0 else -1.0)

    def apply(self, record: bytes) -> bool:
        """Apply one 8-byte record; True when the state changed (or was initialised)."""
        _t, value, kind, number = JS_EVENT.unpack(record)
        init = bool(kind & JS_INIT)
        kind &= ~JS_INIT
        if kind == JS_AXIS:
            while len(self.axes) <= number:
                self.axes.append(0.0)
            new = self.scale(value)
            changed = new != self.axes[number]
            self.axes[number] = new
            return changed or init
        if kind == JS_BUTTON:
            while len(self.buttons) <= number:
                self.buttons.append(0)
            new = 1 if value else 0
            changed = new != self.buttons[number]
            self.buttons[number] = new
            return changed or init
        return False


class JoyDeviceNode(Node):
    """Reads the device without blocking from a 10 ms timer and publishes /joy."""

    def __init__(self, **kwargs):
        super().__init__('joy_device', **kwargs)
        self._params = ParameterSnapshot(self, JoyDeviceParams)
        p = self._params.value
        self._state = JoyState(p.deadzone)
        self._pub = self.create_publisher(Joy, topics.JOY, topics.sensor_qos())
        self._fd: int | None = None
        self._buf = b''
        self._logged = False
        self._last_pub_ns = 0
        self._open_retry_ns = 0
        self.create_timer(0.01, self._poll)

    def _open(self) -> None:
        p = self._params.value
        now = self.get_clock().now().nanoseconds
        if now < self._open_retry_ns:
            return
        try:
            self._fd = os.open(p.device, os.O_RDONLY | os.O_NONBLOCK)
            self.get_logger().info(f'reading {p.device}')
            self._logged = False
        except OSError as exc:
            self._open_retry_ns = now + 1_000_000_000
            if not self._logged:
                self.get_logger().error(f'cannot open {p.device}: {exc}; retrying every second')
                self._logged = True

    def _poll(self) -> None:
        if self._fd is None:
            self._open()
            if self._fd is None:
                return
        changed = False
        try:
            while True:
                data = os.read(self._fd, 8 * 64)
                if not data:
                    break
                self._buf += data
                while len(self._buf) >= 8:
                    rec, self._buf = self._buf[:8], self._buf[8:]
                    changed |= self._state.apply(rec)
        except BlockingIOError:
            pass
        except OSError as exc:
            self.get_logger().error(f'{self._params.value.device}: {exc}; reopening')
            os.close(self._fd)
            self._fd = None
            return
        self._state.deadzone = self._params.value.deadzone
        now = self.get_clock().now().nanoseconds
        rate = self._params.value.autorepeat_rate
        if changed or (rate > 0 and now - self._last_pub_ns >= 1e9 / rate and
                       (self._state.axes or self._state.buttons)):
            self._publish(now)

    def _publish(self, now_ns: int) -> None:
        m = Joy()
        m.header.stamp = self.get_clock().now().to_msg()
        m.header.frame_id = self._params.value.frame_id
        m.axes = [float(a) for a in self._state.axes]
        m.buttons = [int(b) for b in self._state.buttons]
        self._pub.publish(m)
        self._last_pub_ns = now_ns

    def destroy_node(self):
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None
        return super().destroy_node()


main = main_for(JoyDeviceNode)
