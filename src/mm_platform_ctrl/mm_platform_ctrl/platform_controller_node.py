"""The ``platform_controller`` node: non-time-based base tracking (Ch. 2-3), thin ROS wrapper.

Event-driven for the lockstep bridge: exactly one /cmd_vel per /odom message (computed in the /odom
callback from the stored latest /scan). Subscribes /odom (nav_msgs/Odometry, odom -> base_link) and
/scan (sensor_msgs/LaserScan); publishes /cmd_vel (geometry_msgs/Twist, base frame: linear.x = the
virtual car's v, angular.z = its heading rate), /motion_reference (geometry_msgs/Vector3Stamped,
x = s, y = ds/dt, z = d2s/dt2), /platform_controller/state (named vector, channels in
:data:`mm_platform_ctrl.platform_controller.STATE_CHANNELS`) and /diagnostics.
Bad input (NaN pose, stale /odom) gives a zero twist and an ERROR status; a stale /scan freezes s.
"""
from __future__ import annotations

import math
import time

from geometry_msgs.msg import Twist, Vector3Stamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import LaserScan

from mm_common import topics
from mm_common.input_buffer import LatestInput
from mm_common.ros.diagnostics import DiagnosticsPublisher, LoopTimer, NamedStatePublisher, Status
from mm_common.ros.node_main import main_for
from mm_common.ros.conversions import quat_to_yaw, stamp_to_ns, stamp_to_s
from mm_common.ros.params import ParameterSnapshot

from .params import PlatformControllerParams
from .platform_controller import STATE_CHANNELS, PlatformController, TickStatus
from .speed_law import nearest_obstacle_ahead


class NodeStatus(Status):
    WAITING_FOR_ODOM = ('WARN', 'waiting for the first /odom')
    TRACKING = ('OK', 'tracking the path')
    FROZEN = ('OK', 's frozen by the laser speed law (obstacle near)')
    COMPLETE = ('OK', 'path complete, holding still')
    ODOM_INVALID = ('ERROR', 'non-finite /odom pose: commanding zero twist')
    ODOM_STALE = ('ERROR', '/odom older than odom_timeout_s: commanded zero twist')
    SCAN_STALE = ('WARN', '/scan older than scan_timeout_s: s frozen')
    LAW_FAULT = ('ERROR', 'control law raised: commanding zero twist')


class PlatformControllerNode(Node):
    """Computes one body twist per /odom with :class:`PlatformController`."""

    def __init__(self, **kwargs):
        super().__init__('platform_controller', **kwargs)
        self._params = ParameterSnapshot(self, PlatformControllerParams, on_change=self._rebuild)
        self._core = PlatformController(self._params.value)
        qos = topics.sensor_qos()
        self._cmd_pub = self.create_publisher(Twist, topics.CMD_VEL, qos)
        self._ref_pub = self.create_publisher(Vector3Stamped, topics.MOTION_REFERENCE, qos)
        self._state_pub = NamedStatePublisher(self, '~/state', STATE_CHANNELS)
        self._diag = DiagnosticsPublisher(self, rate_hz=2.0)
        self._timer = LoopTimer()
        self._scan: LatestInput[LaserScan] = LatestInput()
        self._odom: LatestInput[Odometry] = LatestInput()
        self._stale_stopped = False
        self._status = NodeStatus.WAITING_FOR_ODOM
        self._ticks = 0
        self._faults = 0
        self._last_channels: dict = {}
        self.create_subscription(LaserScan, topics.SCAN, self._on_scan, qos)
        self.create_subscription(Odometry, topics.ODOM, self._on_odom, topics.control_qos())
        self.create_timer(0.1, self._watchdog)

    def _rebuild(self, params: PlatformControllerParams) -> None:
        self._core = PlatformController(params)
        self.get_logger().info('parameters changed: controller restarted from the current pose')

    def _on_scan(self, msg: LaserScan) -> None:
        self._scan.set(stamp_to_ns(msg.header.stamp), msg, time.monotonic())

    def _obstacle_distance(self, t_ns: int, p: PlatformControllerParams) -> tuple[float, bool]:
        if not p.use_laser_speed_law:
            return math.inf, False
        if self._scan.is_stale(t_ns, p.scan_timeout_s):
            return float('nan'), True
        m = self._scan.get().value
        d = nearest_obstacle_ahead(m.ranges, m.angle_min, m.angle_increment, m.range_min,
                                   m.range_max, p.speed_law_corridor_half_width_m)
        return d, False

    def _publish_twist(self, v: float, w: float) -> None:
        msg = Twist()
        msg.linear.x = float(v)
        msg.angular.z = float(w)
        self._cmd_pub.publish(msg)

    def _on_odom(self, msg: Odometry) -> None:
        self._timer.start()
        t_ns = stamp_to_ns(msg.header.stamp)
        self._odom.set(t_ns, msg, time.monotonic())
        self._stale_stopped = False
        p = self._params.value
        t = stamp_to_s(msg.header.stamp)
        pos, q = msg.pose.pose.position, msg.pose.pose.orientation
        pose = (pos.x, pos.y, quat_to_yaw(q))
        if not all(math.isfinite(v) for v in (*pose, q.x, q.y, q.z, q.w)):
            self._publish_twist(0.0, 0.0)
            self._faults += 1
            self._set_status(NodeStatus.ODOM_INVALID)
            self._timer.stop()
            return
        d, scan_stale = self._obstacle_distance(t_ns, p)
        try:
            res = self._core.tick(t, pose, d, msg.twist.twist.linear.x)
        except (ArithmeticError, ValueError) as exc:
            self._publish_twist(0.0, 0.0)
            self._faults += 1
            self._set_status(NodeStatus.LAW_FAULT, str(exc))
            self._timer.stop()
            return
        self._publish_twist(res.v_mps, res.omega_radps)
        ch = res.channels
        ref = Vector3Stamped()
        ref.header.stamp = msg.header.stamp
        ref.header.frame_id = topics.WORLD_FRAME
        ref.vector.x, ref.vector.y, ref.vector.z = (float(ch['s']), float(ch['ds']),
                                                    float(ch['dds']))
        self._ref_pub.publish(ref)
        self._state_pub.publish([ch[n] for n in STATE_CHANNELS], msg.header.stamp)
        self._last_channels = ch
        self._ticks += 1
        if scan_stale:
            self._set_status(NodeStatus.SCAN_STALE)
        else:
            self._set_status({TickStatus.TRACKING: NodeStatus.TRACKING,
                              TickStatus.FROZEN: NodeStatus.FROZEN,
                              TickStatus.COMPLETE: NodeStatus.COMPLETE}[res.status])
        self._timer.stop()

    def _set_status(self, status: NodeStatus, detail: str = '') -> None:
        if status is not self._status:
            text = f'{status.name}: {status.message}{" (" + detail + ")" if detail else ""}'
            # rclpy binds a severity to each call site: one call per severity.
            if status.value[0] == 'ERROR':
                self.get_logger().error(text)
            else:
                self.get_logger().info(text)
            self._status = status
        self._publish_diagnostics()

    def _publish_diagnostics(self, force: bool = False) -> None:
        p = self._params.value
        age = self._odom.wall_age_s(time.monotonic()) if self._odom.get() is not None else -1.0
        ch = self._last_channels
        self._diag.publish(self._status, {
            'variant': p.variant, 'path_type': p.path_type, 'ticks': self._ticks,
            'faults': self._faults, 'odom_age_wall_s': age,
            's': ch.get('s', float('nan')), 'speed_scale': ch.get('speed_scale', float('nan')),
            'cross_track_m': ch.get('cross_track_m', float('nan')),
            'tick_p50_us': self._timer.percentile_us(50), 'tick_p99_us': self._timer.percentile_us(99),
            'tick_max_us': 1e6 * self._timer.max_s}, force=force)

    def _watchdog(self) -> None:
        p = self._params.value
        if self._odom.get() is None or self._stale_stopped:
            return
        if self._odom.wall_age_s(time.monotonic()) > p.odom_timeout_s:
            self._publish_twist(0.0, 0.0)     # once per stale episode (lockstep: one extra at most)
            self._stale_stopped = True
            self._set_status(NodeStatus.ODOM_STALE)


main = main_for(PlatformControllerNode)
