"""The ``platform_controller`` node: non-time-based base tracking (Ch. 2-3), thin ROS wrapper.

Event-driven for the lockstep bridge: exactly one /cmd_vel per /odom message (computed in the /odom
callback from the newest /scan stamped before that /odom: a scan of the same sim step is used from
the next /odom on, so which scan a tick sees does not depend on the order the two messages arrive
in, and a lockstep run or a replay of it is bit-identical). Subscribes /odom (nav_msgs/Odometry, odom -> base_link) and
/scan (sensor_msgs/LaserScan); publishes /cmd_vel (geometry_msgs/Twist, base frame: linear.x = the
virtual car's v, angular.z = its heading rate), /motion_reference (geometry_msgs/Vector3Stamped,
x = s, y = ds/dt, z = d2s/dt2), /platform_controller/state (named vector, channels in
:data:`mm_platform_ctrl.platform_controller.STATE_CHANNELS`) and /diagnostics.
Bad input (NaN pose, stale /odom) gives a zero twist and an ERROR status; a stale /scan freezes s.

Fail safe (docs/fault_handling.md): /odom that is not finite, has a zero quaternion, is in another
frame than ``odom`` or is out of range is counted (``rejected.odom.<reason>``) and, in realtime,
answered with a zero twist (one per /odom, as ever); in lockstep (``lockstep_target_period_s`` >
0, a keep-last-100 reader) it is neither stored nor answered, so the lockstep bridge never takes
a reply to it for its step's /cmd_vel; a rejected /scan or target message is only counted and not
stored, so the tick uses the last valid one until it is stale. /scan (read by the path mode only:
the unified and force modes do not subscribe to it) is checked by
:func:`mm_common.ros.validation.scan_problem` (frame ``laser``; ``rejected.scan.<reason>``), the
force mode's inputs by :func:`force_input_problem` (``rejected.force_inputs.<part>.<reason>``,
e.g. ``rejected.force_inputs.wrench.wrong_frame`` for a /wrench_target not in ``odom``).
``stale.<input>`` in /diagnostics
per input (odom, scan, base_target, force_inputs). /estop true
(:class:`mm_common.ros.estop.Estop`): every following /odom is answered with a zero twist (the
law is not advanced: s and its integrators are frozen) until /estop false and
``/platform_controller/rearm``. Every /cmd_vel passes
:class:`mm_common.ros.command_guard.CommandGuard` (finite, within max_linear_vel_mps and
max_angular_vel_radps); the bridge's drive brings the base to rest at its acceleration limits.

Mode ``unified`` (Ch. 5, :mod:`mm_platform_ctrl.unified_base`): one /cmd_vel (linear.x, linear.y,
angular.z in base_link) per /odom from /base_target and /base_target/twist (``odom``): the base
rows u_b of the unified law integrated into a velocity reference. In lockstep
(``lockstep_target_period_s`` > 0) a tick at t uses the newest complete base target stamped
before t and not before the last multiple of the period before t, waiting for it. State:
/platform_controller/state with :data:`mm_platform_ctrl.unified_base.UNIFIED_CHANNELS`. No /scan
is used; /motion_reference is the coordinator's.
"""
from __future__ import annotations

import math
import time

from geometry_msgs.msg import (AccelStamped, PoseStamped, Twist, TwistStamped, Vector3Stamped,
                               WrenchStamped)
from rclpy.clock import Clock, ClockType
from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import LaserScan

from mm_common import topics
from mm_common.input_buffer import LatestInput, StampedInputs
from mm_common.ros.command_guard import CommandGuard
from mm_common.ros.diagnostics import DiagnosticsPublisher, LoopTimer, NamedStatePublisher, Status
from mm_common.ros.estop import Estop
from mm_common.ros.stamp_epochs import StampEpochs
from mm_common.ros.tick_span import TickSpan
from mm_common.ros.input_health import InputHealth
from mm_common.ros import validation as V
from mm_common.ros.node_main import main_for
from mm_common.ros.conversions import quat_to_yaw, stamp_to_ns, stamp_to_s
from mm_common.ros.params import ParameterSnapshot

from .params import PlatformControllerParams
from .platform_controller import STATE_CHANNELS, PlatformController, TickStatus
from .speed_law import nearest_obstacle_ahead
from .unified_base import UNIFIED_CHANNELS, UnifiedBaseController
from .laws.force_push import FORCE_CHANNELS, ForcePushController

#: Force mode (Ch. 6): cart_pusher's outputs of one stamp, (name, type, topic).
FORCE_INPUTS = (('wrench', WrenchStamped, topics.WRENCH_TARGET),
                ('measured', WrenchStamped, '/cart_pusher/handle_wrench'),
                ('pose', PoseStamped, topics.BASE_TARGET),
                ('twist', TwistStamped, '/base_target/twist'),
                ('accel', AccelStamped, '/base_target/accel'))


class NodeStatus(Status):
    WAITING_FOR_ODOM = ('WARN', 'waiting for the first /odom')
    TRACKING = ('OK', 'tracking the path')
    FROZEN = ('OK', 's frozen by the laser speed law (obstacle near)')
    COMPLETE = ('OK', 'path complete, holding still')
    ODOM_INVALID = ('ERROR', 'non-finite /odom pose: commanding zero twist')
    ODOM_STALE = ('ERROR', '/odom older than odom_timeout_s: commanded zero twist')
    SCAN_STALE = ('WARN', '/scan older than scan_timeout_s: s frozen')
    LAW_FAULT = ('ERROR', 'control law raised: commanding zero twist')
    UNIFIED = ('OK', 'unified: realising the base rows of u from /base_target')
    NO_BASE_TARGET = ('WARN', 'unified: no /base_target (or stale): braking to rest')
    FORCE = ('OK', 'force: base driven by the force error (6.2) toward /wrench_target')
    NO_FORCE_TARGET = ('WARN', 'force: no /wrench_target (or stale, or not finite): braking to rest')
    ESTOP = ('WARN', '/estop engaged: commanding zero twist until /estop false and ~/rearm')


class PlatformControllerNode(Node):
    """Computes one body twist per /odom with :class:`PlatformController`."""

    def __init__(self, **kwargs):
        super().__init__('platform_controller', **kwargs)
        self._params = ParameterSnapshot(self, PlatformControllerParams, on_change=self._rebuild)
        p0 = self._params.value
        self._unified = p0.mode in ('unified', 'force')   # both follow cart/coordinator targets
        self._force = p0.mode == 'force'
        self._core = self._new_core(p0)
        qos = topics.sensor_qos()
        # writer history of 1000 samples (10 s at 100 Hz): a starved recorder is repaired from it
        self._cmd_pub = self.create_publisher(Twist, topics.CMD_VEL, topics.writer_qos())
        self._ref_pub = self.create_publisher(Vector3Stamped, topics.MOTION_REFERENCE,
                                              topics.writer_qos())
        self._state_pub = NamedStatePublisher(self, '~/state', FORCE_CHANNELS if self._force
                                              else UNIFIED_CHANNELS if self._unified
                                              else STATE_CHANNELS)
        self._diag = DiagnosticsPublisher(self, rate_hz=2.0)
        self._timer = LoopTimer()
        self._scans = StampedInputs(('scan',), keep=8)   # a tick at t: the newest stamped < t
        self._odom: LatestInput[Odometry] = LatestInput()
        self._stale_stopped = False
        self._status = NodeStatus.WAITING_FOR_ODOM
        self._ticks = 0
        self._span = TickSpan()
        self._faults = 0
        self._last_channels: dict = {}
        self._estop = Estop(self)
        self._epochs = StampEpochs()
        self._health = InputHealth(self.get_logger())
        self._health.add('odom', topics.ODOM, 'commanded zero twist')
        if self._force:
            self._health.add('force_inputs', topics.WRENCH_TARGET, 'braking to rest')
        elif self._unified:
            self._health.add('base_target', topics.BASE_TARGET, 'braking to rest')
        else:
            self._health.add('scan', topics.SCAN, 's frozen')
        self._cmd_guard = CommandGuard(topics.CMD_VEL, (p0.max_linear_vel_mps,
                                                        p0.max_linear_vel_mps,
                                                        p0.max_angular_vel_radps),
                                       self.get_logger())
        if not self._unified:       # only the path mode's laser speed law reads /scan
            self.create_subscription(LaserScan, topics.SCAN, self._on_scan, qos)
        # Lockstep (lockstep_target_period_s > 0): a deep reader, so a sample of another
        # publisher arriving right after the bridge's cannot displace it (topics.control_qos),
        # and a rejected /odom is not answered (the bridge waits for the reply to its own).
        self._lockstep = p0.lockstep_target_period_s > 0.0
        self.create_subscription(Odometry, topics.ODOM, self._on_odom,
                                 topics.control_qos(lockstep=self._lockstep))
        # Wall-clock (steady) timer: on sim time it would never fire once /clock stops (a dead
        # bridge), which is exactly when it is needed.
        self.create_timer(0.1, self._watchdog, clock=Clock(clock_type=ClockType.STEADY_TIME))
        if self._unified:
            self._targets = self._new_targets()
            self._target_ns = int(round(p0.lockstep_target_period_s * 1e9))
            self._pending: Odometry | None = None
            self._pending_wall = 0.0
            self._target_waits_expired = 0
            if self._force:
                for name, typ, topic in FORCE_INPUTS:
                    self.create_subscription(typ, topic, self._force_input(name), qos)
            else:
                self.create_subscription(PoseStamped, topics.BASE_TARGET, self._on_target_pose, qos)
                self.create_subscription(TwistStamped, topics.BASE_TARGET_TWIST,
                                         self._on_target_twist, qos)
            if self._target_ns:
                self.create_timer(0.02, self._check_pending,
                                  clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _new_core(self, p: PlatformControllerParams):
        return (ForcePushController(p.force_gains()) if self._force else
                UnifiedBaseController(p.unified_gains()) if self._unified
                else PlatformController(p))

    def _new_targets(self) -> StampedInputs:
        return StampedInputs(tuple(n for n, _, _ in FORCE_INPUTS) if self._force
                             else ('pose', 'twist'), keep=32)

    def _new_epoch(self, name: str, stamp_ns: int) -> None:
        """A valid ``name`` sample stamped ``stamp_ns``: when it is older than the last one of
        that input (the clock jumped back, a simulation reset), the state of the old timeline
        goes (the law with s and its integrators, the stamped scans and targets, a pending
        /odom) and the node starts over as from its first /odom."""
        if not self._epochs.observe(name, stamp_ns):
            return
        self._core = self._new_core(self._params.value)
        self._span.reset()
        self._scans = StampedInputs(('scan',), keep=8)
        self._last_channels = {}
        if self._unified:
            self._targets = self._new_targets()
            self._pending = None
        self.get_logger().warning(
            f'clock jumped back {self._epochs.last_jump_ns / 1e9:.3f} s ({name} stamped '
            f'{stamp_ns / 1e9:.3f} s): controller state reset, starting over')

    # ------------------------------------------------------------------ unified mode
    def _on_target_pose(self, msg: PoseStamped) -> None:
        m = msg.pose
        bad = V.pose_problem(V.xyz(m.position), V.xyzw(m.orientation), msg.header.frame_id,
                             topics.WORLD_FRAME)
        if bad is not None:
            self._health.rejected('base_target', bad, f'pose, frame {msg.header.frame_id!r}')
            return
        self._targets.add('pose', stamp_to_ns(msg.header.stamp), msg)
        self._try_pending()

    def _on_target_twist(self, msg: TwistStamped) -> None:
        t = msg.twist
        bad = V.twist_problem(V.xyz(t.linear), V.xyz(t.angular), msg.header.frame_id,
                              topics.WORLD_FRAME)
        if bad is not None:
            self._health.rejected('base_target', bad, f'twist, frame {msg.header.frame_id!r}')
            return
        self._targets.add('twist', stamp_to_ns(msg.header.stamp), msg)
        self._try_pending()

    def _target_for(self, t_ns: int, expired: bool):
        """(ready, stamp of the base target for a tick at t_ns or None)."""
        if not self._target_ns:
            return True, self._targets.newest_complete
        period = self._target_ns
        required = ((t_ns - 1) // period) * period
        best = self._targets.newest_complete_before(t_ns, max(required, 0))
        if best is None and not expired and t_ns > period:
            return False, None
        if best is None:
            best = self._targets.newest_complete_before(t_ns)
        return True, best

    def _try_pending(self, expired: bool = False) -> None:
        msg = self._pending
        if msg is None:
            return
        ready, key = self._target_for(stamp_to_ns(msg.header.stamp), expired)
        if not ready:
            return
        self._pending = None
        if expired:
            self._target_waits_expired += 1
        (self._force_tick if self._force else self._unified_tick)(msg, key)

    # ------------------------------------------------------------------ force mode (Ch. 6)
    def _force_input(self, name: str):
        def on_msg(msg) -> None:
            bad = force_input_problem(name, msg)
            if bad is not None:
                # not stored: the tick uses the newest complete valid set until it is stale
                self._health.rejected('force_inputs', f'{name}.{bad}',
                                      f'frame {msg.header.frame_id!r}')
                return
            self._targets.add(name, stamp_to_ns(msg.header.stamp), msg)
            self._try_pending()
        return on_msg

    def _force_tick(self, msg: Odometry, key) -> None:
        """One /cmd_vel of :class:`~.laws.force_push.ForcePushController` from cart_pusher's
        outputs stamped ``key`` (none or older than force_target_timeout_s: brake to rest)."""
        self._timer.start()
        p = self._params.value
        t_ns = stamp_to_ns(msg.header.stamp)
        pos, q, tw = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
        pose = (pos.x, pos.y, quat_to_yaw(q))
        body = (tw.linear.x, tw.linear.y, tw.angular.z)
        target = None
        if key is not None and (t_ns - key) / 1e9 <= p.force_target_timeout_s:
            g = {n: self._targets.get(n, key) for n, _, _ in FORCE_INPUTS}
            fd, fm = g['wrench'].wrench.force, g['measured'].wrench.force
            target = {'force_desired': (fd.x, fd.y), 'force_measured': (fm.x, fm.y),
                      'accel_ff': (g['accel'].accel.linear.x, g['accel'].accel.linear.y),
                      'yaw': quat_to_yaw(g['pose'].pose.orientation),
                      'yaw_rate': g['twist'].twist.angular.z,
                      'velocity_target': (g['twist'].twist.linear.x, g['twist'].twist.linear.y)}
            vals = [*target['force_desired'], *target['force_measured'], *target['accel_ff'],
                    target['yaw'], target['yaw_rate'], *target['velocity_target']]
            if not all(math.isfinite(v) for v in vals):
                target = None
        self._health.set_stale('force_inputs', target is None)
        if self._odom_rejected(self._odom_problem(msg)) or self._estop_tick():
            self._timer.stop()
            return
        cmd, ch = self._core.tick(t_ns / 1e9, pose, body, target)
        self._send(*cmd)
        self._state_pub.publish([ch[n] for n in FORCE_CHANNELS], msg.header.stamp)
        self._last_channels = ch
        self._count_tick(msg)
        self._set_status(NodeStatus.FORCE if target is not None else NodeStatus.NO_FORCE_TARGET)
        self._timer.stop()

    def _check_pending(self) -> None:
        if self._pending is not None and \
                time.monotonic() - self._pending_wall > self._params.value.lockstep_target_wait_s:
            self._try_pending(expired=True)

    def _on_odom_unified(self, msg: Odometry) -> None:
        if self._pending is not None:
            self._try_pending(expired=True)
        self._pending, self._pending_wall = msg, time.monotonic()
        self._try_pending()

    def _unified_tick(self, msg: Odometry, key) -> None:
        self._timer.start()
        p = self._params.value
        t_ns = stamp_to_ns(msg.header.stamp)
        pos, q, tw = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
        pose = (pos.x, pos.y, quat_to_yaw(q))
        body = (tw.linear.x, tw.linear.y, tw.angular.z)
        if self._odom_rejected(self._odom_problem(msg)) or self._estop_tick():
            self._timer.stop()
            return
        target = twist = None
        if key is not None and (t_ns - key) / 1e9 <= p.base_target_timeout_s:
            pm = self._targets.get('pose', key)
            tm = self._targets.get('twist', key)
            dt = (t_ns - key) / 1e9
            tv = (tm.twist.linear.x, tm.twist.linear.y, tm.twist.angular.z)
            target = (pm.pose.position.x + tv[0] * dt, pm.pose.position.y + tv[1] * dt,
                      quat_to_yaw(pm.pose.orientation) + tv[2] * dt)
            twist = tv
        self._health.set_stale('base_target', target is None)
        cmd, ch = self._core.tick(t_ns / 1e9, pose, body, target, twist)
        self._send(*cmd)
        self._state_pub.publish([ch[n] for n in UNIFIED_CHANNELS], msg.header.stamp)
        self._last_channels = ch
        self._count_tick(msg)
        self._set_status(NodeStatus.UNIFIED if target is not None else NodeStatus.NO_BASE_TARGET)
        self._timer.stop()

    def _rebuild(self, params: PlatformControllerParams) -> None:
        if params.mode == 'unified':
            self._core.gains = params.unified_gains()
            return
        if params.mode == 'force':
            self._core.gains = params.force_gains()
            return
        self._core = PlatformController(params)
        self.get_logger().info('parameters changed: controller restarted from the current pose')

    def _on_scan(self, msg: LaserScan) -> None:
        bad = V.laser_scan_problem(msg, topics.LASER_FRAME)
        if bad is not None:
            # not stored, no epoch: the law goes on with the last valid scan until it is stale
            self._health.rejected('scan', bad, V.laser_scan_detail(msg))
            return
        # +-inf ranges are readings (REP 117: too close / no return)
        t_ns = stamp_to_ns(msg.header.stamp)
        self._new_epoch('scan', t_ns)
        self._scans.add('scan', t_ns, msg)

    def _obstacle_distance(self, t_ns: int, p: PlatformControllerParams) -> tuple[float, bool]:
        if not p.use_laser_speed_law:
            return math.inf, False
        stamp = self._scans.newest_before('scan', t_ns)
        if stamp is None or (t_ns - stamp) / 1e9 > p.scan_timeout_s:
            return float('nan'), True
        m = self._scans.get('scan', stamp)
        d = nearest_obstacle_ahead(m.ranges, m.angle_min, m.angle_increment, m.range_min,
                                   m.range_max, p.speed_law_corridor_half_width_m)
        return d, False

    def _publish_twist(self, v: float, w: float) -> None:
        self._send(v, 0.0, w)

    def _send(self, vx: float, vy: float, wz: float) -> None:
        """Publish one /cmd_vel after the command guard (finite, within the limits)."""
        vx, vy, wz = self._cmd_guard.check((vx, vy, wz)).tolist()
        msg = Twist()
        msg.linear.x, msg.linear.y, msg.angular.z = vx, vy, wz
        self._cmd_pub.publish(msg)

    @staticmethod
    def _odom_problem(msg: Odometry) -> str | None:
        return V.odometry_problem(msg, topics.WORLD_FRAME)

    def _odom_rejected(self, bad: str | None, answer: bool = True) -> bool:
        """An /odom with problem ``bad`` (:meth:`_odom_problem`; None: valid, False returned) is
        counted and, with ``answer``, answered with a zero twist (ODOM_INVALID)."""
        if bad is None:
            return False
        self._health.rejected('odom', bad)
        if answer:
            self._publish_twist(0.0, 0.0)
        self._faults += 1
        self._set_status(NodeStatus.ODOM_INVALID)
        return True

    def _count_tick(self, msg: Odometry) -> None:
        """One /odom answered by the law: the node's tick count and the epoch's span."""
        self._ticks += 1
        self._span.tick(stamp_to_ns(msg.header.stamp))

    def _estop_tick(self) -> bool:
        """/estop engaged: answer with a zero twist, the law not advanced."""
        if not self._estop.engaged:
            return False
        self._publish_twist(0.0, 0.0)
        self._set_status(NodeStatus.ESTOP)
        return True

    def _on_odom(self, msg: Odometry) -> None:
        t_ns = stamp_to_ns(msg.header.stamp)
        bad = self._odom_problem(msg)
        # lockstep: not stored, not answered: the bridge's own /odom of the step gets the reply
        if self._lockstep and self._odom_rejected(bad, answer=False):
            return
        if bad is None:     # another publisher's bad sample starts nothing
            self._new_epoch('odom', t_ns)
        self._odom.set(t_ns, msg, time.monotonic())
        self._stale_stopped = False
        self._health.set_stale('odom', False)
        if self._unified:
            self._on_odom_unified(msg)
            return
        self._timer.start()
        p = self._params.value
        t = stamp_to_s(msg.header.stamp)
        pos, q = msg.pose.pose.position, msg.pose.pose.orientation
        pose = (pos.x, pos.y, quat_to_yaw(q))
        if self._odom_rejected(bad) or self._estop_tick():
            self._timer.stop()
            return
        d, scan_stale = self._obstacle_distance(t_ns, p)
        self._health.set_stale('scan', scan_stale)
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
        self._count_tick(msg)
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
            'mode': p.mode, 'variant': p.variant, 'path_type': p.path_type, 'ticks': self._ticks,
            'faults': self._faults, 'odom_age_wall_s': age, **self._span.diagnostics(),
            's': ch.get('s', float('nan')), 'speed_scale': ch.get('speed_scale', float('nan')),
            'cross_track_m': ch.get('cross_track_m', float('nan')),
            'tick_p50_us': self._timer.percentile_us(50), 'tick_p99_us': self._timer.percentile_us(99),
            'tick_max_us': 1e6 * self._timer.max_s, **self._health.diagnostics(),
            **self._estop.diagnostics(), **self._cmd_guard.diagnostics(),
            **self._epochs.diagnostics()}, force=force)

    def _watchdog(self) -> None:
        p = self._params.value
        if self._odom.get() is None or self._stale_stopped:
            return
        if self._odom.wall_age_s(time.monotonic()) > p.odom_timeout_s:
            self._publish_twist(0.0, 0.0)     # once per stale episode (lockstep: one extra at most)
            self._stale_stopped = True
            self._health.set_stale('odom', True)
            self._set_status(NodeStatus.ODOM_STALE)
            self._publish_diagnostics(force=True)   # the sim clock may have stopped


def force_input_problem(name: str, msg) -> str | None:
    """Reason to reject one of cart_pusher's outputs of :data:`FORCE_INPUTS` (``name``: wrench,
    measured, pose, twist, accel), all in ``odom``: the checks of
    :mod:`mm_common.ros.validation` (frame, non-finite, out of range, zero quaternion)."""
    W = topics.WORLD_FRAME
    frame = msg.header.frame_id
    if name in ('wrench', 'measured'):
        w = msg.wrench
        return V.wrench_problem(V.xyz(w.force), V.xyz(w.torque), frame, W)
    if name == 'pose':
        return V.pose_problem(V.xyz(msg.pose.position), V.xyzw(msg.pose.orientation), frame, W)
    if name == 'twist':
        return V.twist_problem(V.xyz(msg.twist.linear), V.xyz(msg.twist.angular), frame, W)
    return V.accel_problem(V.xyz(msg.accel.linear), V.xyz(msg.accel.angular), frame, W)


main = main_for(PlatformControllerNode)
