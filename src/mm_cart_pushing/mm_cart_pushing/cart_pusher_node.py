"""The ``cart_pusher`` node (Ch. 6): cart EKF, s, force planning and the cart-referenced targets.

Thin wrapper around :class:`mm_cart_pushing.cart_pusher.CartPusher` (docs/mm_cart_pushing.md#node).
Inputs: /joint_states (sensor_msgs/JointState), /wrist_ft (geometry_msgs/WrenchStamped, frame
``ft_sensor``), /odom (nav_msgs/Odometry), /scan (sensor_msgs/LaserScan). One tick per
/joint_states whose step index is a multiple of ``publish_every_n`` (200 Hz), stamped with it;
in lockstep (``use_lockstep_inputs``) the tick at t waits for the /wrist_ft stamped t and the /odom
and /scan stamped at the last multiple of their periods, so a run does not depend on arrival order
(a wait longer than ``lockstep_wait_s`` of wall time goes on with what it has, counted; a /scan
sample given up that way is lost, and the later ticks of its period do not wait for it again).
Without lockstep inputs (realtime) a tick takes the newest samples of every input, and its
/joint_states is the first one of a tick period (``publish_every_n`` steps) not yet ticked on,
so a pusher that was busy when the due step's sample came ticks on the next one instead of
skipping the period; with ``joint_states_poll_period_s`` > 0 (what mm-scenario sets in
realtime) /joint_states is read by polling at that steady-clock period and the node is never
woken by the 1 kHz stream.

/wrist_ft (1 kHz) is read by polling (:class:`mm_common.ros.polled.PolledSubscription`, raw CDR):
the node needs its samples only at its own ticks, and an executor wakeup per sample cost more than
the rest of the node. The bridge publishes /wrist_ft right after /joint_states of the same step, so
a tick whose sample is not there yet polls for it for up to ``ft_poll_wait_s``.

Outputs every ``output_every_n``-th tick, on the tick just before each /odom period (the platform's
force tick at an /odom stamp t uses the outputs stamped in (t - 5 ms, t)); /ee_target, the bridge's
lockstep input, every tick. In realtime a tick that follows a skipped output tick gives the
outputs instead.

Outputs, all stamped with the tick:

* /cart/estimate (nav_msgs/Odometry, ``odom`` -> ``cart``): the EKF's axle-midpoint pose and
  twist (linear.x = v1 in the cart frame, angular.z = omega) with their covariance;
* /motion_reference (geometry_msgs/Vector3Stamped, x = s, y = ds/dt, z = d2s/dt2): this node
  publishes it in the cart scenarios;
* /wrench_target (geometry_msgs/WrenchStamped, ``odom``): the planned force of the end effector on
  the cart, force.z = 0 (f_z^d = 0); zero when an input is stale or invalid;
* /cart_pusher/handle_wrench (WrenchStamped, ``odom``): the measured force on the cart (from
  /wrist_ft by the arm's kinematics) and the yaw torque about the handle;
* /base_target (PoseStamped, ``odom``), /base_target/twist (TwistStamped), /base_target/accel
  (AccelStamped): the cart-referenced base target of the platform's force mode;
* /ee_target (PoseStamped, ``arm_base``) with /ee_target/twist and /ee_target/accel (zero): the
  handle pose held relative to the base (the tool pose at the first tick), published last (in
  lockstep the bridge waits for it);
* /cart_pusher/state (named vector, :data:`mm_cart_pushing.cart_pusher.STATE_CHANNELS`),
  /diagnostics.

Input checks (docs/fault_handling.md): a /wrist_ft sample not in ``ft_sensor``, not finite or
beyond the wrench bounds (:func:`wrist_ft_problem`), a /scan not in ``laser``, with a NaN range
or a non-finite angle or range limit, ranges that do not match the angles, or values out of range
(:func:`scan_input`, :func:`mm_common.ros.validation.scan_problem`), an /odom not in ``odom``,
not finite, with a zero quaternion or out of range, and a due /joint_states (a tick's) with a
joint missing, arrays of other lengths, non-finite or out-of-range values are counted
(``rejected.<input>.<reason>``, logged once per burst) and never stored or ticked on: a lockstep
tick waits for the valid sample of its stamp, and a malformed sample of another publisher
stamped like the bridge's cannot take its place. ``stale.<input>`` (wrist_ft, scan,
odom) in /diagnostics is the tick's judgement against the input's timeout (F^d = 0 while one is).

/estop true (:class:`mm_common.ros.estop.Estop`, as the arm controller): from the next tick on
(5 ms) the desired force is zero, s and ds/dt are frozen (ds/dt = 0), the base target is at rest
at the base pose of the engagement and the handle pose is held; the next /wrench_target (every
``output_every_n`` ticks: the one the platform's next 10 ms force tick uses) carries it. This
lasts until /estop false and then ``/cart_pusher/rearm`` (std_srvs/Trigger); the push then
resumes from the estimated cart with ds/dt ramped up from rest.
"""
from __future__ import annotations

import math
import struct
import time

import numpy as np
from geometry_msgs.msg import AccelStamped, PoseStamped, TwistStamped, Vector3Stamped, WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState, LaserScan

from mm_common import topics
from mm_common.frames import quat_xyzw_from_matrix
from mm_common.ros.cdr import CdrError, JointStateParser
from mm_common.ros.conversions import quat_to_yaw, stamp_to_ns
from mm_common.ros.diagnostics import DiagnosticsPublisher, LoopTimer, NamedStatePublisher, Status
from mm_common.ros.estop import Estop
from mm_common.ros.input_health import InputHealth
from mm_common.ros import validation as V
from mm_common.ros.node_main import main_for
from mm_common.ros.params import ParameterSnapshot
from mm_common.ros.polled import PolledSubscription
from mm_common.ros.stamp_epochs import StampEpochs

from .cart_ekf import import_filter
from .cart_pusher import STATE_CHANNELS, CartPusher, PusherStatus
from .params import CartPusherParams

HANDLE_WRENCH = '/cart_pusher/handle_wrench'
BASE_TARGET_ACCEL = '/base_target/accel'
BASE_TARGET_TWIST = '/base_target/twist'
_KEEP = 400


class NodeStatus(Status):
    WAITING = ('WARN', 'waiting for /joint_states and /odom')
    OK = ('OK', 'pushing the cart')
    COMPLETE = ('OK', 'path complete: the cart is at the end of the path')
    HELD = ('WARN', 'cart held back: s frozen, ds/dt ramped to zero')
    STALE_INPUT = ('ERROR', 'an input is stale: desired force zero')
    BAD_INPUT = ('ERROR', 'non-finite input: desired force zero')
    ESTOP = ('WARN', '/estop engaged: desired force zero, s frozen, base target at rest until '
             '/estop false and ~/rearm')


_STATUS = {PusherStatus.OK: NodeStatus.OK, PusherStatus.COMPLETE: NodeStatus.COMPLETE,
           PusherStatus.HELD: NodeStatus.HELD, PusherStatus.STALE_INPUT: NodeStatus.STALE_INPUT,
           PusherStatus.BAD_INPUT: NodeStatus.BAD_INPUT, PusherStatus.ESTOP: NodeStatus.ESTOP}


def parse_wrench_stamped(data) -> tuple[int, str, np.ndarray]:
    """(stamp [ns], frame_id, (fx, fy, fz, tx, ty, tz)) of a serialized
    geometry_msgs/WrenchStamped.

    Raises:
        CdrError: truncated or not little-endian CDR, or a frame_id that is not UTF-8.
    """
    b = memoryview(data)
    if len(b) < 16 or b[0] != 0 or b[1] != 1:
        raise CdrError('not a little-endian CDR message')
    body = b[4:]
    try:
        sec, nsec, flen = struct.unpack_from('<iII', body, 0)
        if 12 + flen > len(body):
            raise CdrError(f'truncated WrenchStamped: frame_id of {flen} bytes')
        frame = bytes(body[12:12 + max(flen - 1, 0)]).decode('utf-8')
        off = 12 + flen
        off += (-off) % 8
        w = struct.unpack_from('<6d', body, off)
    except struct.error as exc:
        raise CdrError(f'truncated WrenchStamped: {exc}') from exc
    except UnicodeDecodeError as exc:
        raise CdrError(f'WrenchStamped frame_id not UTF-8: {exc}') from exc
    return sec * 1_000_000_000 + nsec, frame, np.array(w)


def scan_input(m: LaserScan) -> tuple[str | None, tuple | None]:
    """(reason to reject, None) or (None, (ranges, beam angles)) of one /scan
    (:func:`mm_common.ros.validation.scan_problem`, frame ``laser``)."""
    bad = V.laser_scan_problem(m, topics.LASER_FRAME)
    if bad is not None:
        return bad, None
    ranges = np.asarray(m.ranges, float)
    return None, (ranges, m.angle_min + m.angle_increment * np.arange(ranges.size))


def wrist_ft_problem(frame: str, w: np.ndarray) -> str | None:
    """Reason to reject one /wrist_ft sample (frame ``ft_sensor``; finite, within
    :data:`mm_common.ros.validation.MAX_WRENCH_FORCE_N` / ``MAX_WRENCH_TORQUE_NM``), or None."""
    return V.wrench_problem(w[:3], w[3:], frame, topics.FT_FRAME)


def _set_stamp(header, ns: int, frame: str) -> None:
    header.stamp.sec, header.stamp.nanosec = divmod(int(ns), 1_000_000_000)
    header.frame_id = frame


class CartPusherNode(Node):
    """One tick of :class:`CartPusher` per ``publish_every_n`` joint states."""

    def __init__(self, **kwargs):
        # Seconds of imports (filterpy, scipy.stats) now, not in the first tick (the EKF's
        # start), and before the node is in the graph: a runner or bag player that starts
        # publishing once it sees the node must find its readers there.
        import_filter()
        super().__init__('cart_pusher', **kwargs)
        self._params = ParameterSnapshot(self, CartPusherParams)
        p = self._params.value
        self._core = self._new_core(p)
        self._epochs = StampEpochs()
        qos = topics.writer_qos()     # a starved recorder is repaired from 1000 samples
        pub = self.create_publisher
        self._pub_est = pub(Odometry, topics.CART_ESTIMATE, qos)
        self._pub_ref = pub(Vector3Stamped, topics.MOTION_REFERENCE, qos)
        self._pub_wrench = pub(WrenchStamped, topics.WRENCH_TARGET, qos)
        self._pub_meas = pub(WrenchStamped, HANDLE_WRENCH, qos)
        self._pub_base = pub(PoseStamped, topics.BASE_TARGET, qos)
        self._pub_base_tw = pub(TwistStamped, BASE_TARGET_TWIST, qos)
        self._pub_base_ac = pub(AccelStamped, BASE_TARGET_ACCEL, qos)
        self._pub_ee = pub(PoseStamped, topics.EE_TARGET, qos)
        self._pub_ee_tw = pub(TwistStamped, topics.EE_TARGET_TWIST, qos)
        self._pub_ee_ac = pub(AccelStamped, topics.EE_TARGET_ACCEL, qos)
        self._state = NamedStatePublisher(self, '~/state', STATE_CHANNELS)
        self._diag = DiagnosticsPublisher(self, rate_hz=2.0)
        self._timer = LoopTimer()
        self._estop = Estop(self)
        # Rejected /wrist_ft and /scan by reason (rejected.<input>.<reason>, logged once per
        # burst; never stored, so a malformed sample of another publisher cannot take the place
        # of the bridge's of the same stamp) and the inputs the tick judged stale.
        self._health = InputHealth(self.get_logger())
        self._health.add('wrist_ft', topics.WRIST_FT, 'desired force zero')
        self._health.add('scan', topics.SCAN, 'desired force zero')
        self._health.add('odom', topics.ODOM, 'desired force zero')
        self._health.add('joint_states', topics.JOINT_STATES)   # rejections only: it ticks on them
        self._parser = JointStateParser()
        self._ft: dict[int, np.ndarray] = {}
        self._odom: dict[int, tuple] = {}
        self._scans: dict[int, tuple] = {}
        self._last_scan_used = -1
        self._scan_given_up = -1     # a /scan stamp an expired tick went on without
        self._last_tick_ns: int | None = None
        self._last_output_group = -1     # realtime: (tick period + 1) // output_every_n
        self._pending = None
        self._pending_wall = 0.0
        self._waits_expired = 0
        self._ticks = 0
        self._status = NodeStatus.WAITING
        self._detail = ''
        # Without lockstep inputs (realtime) the newest /joint_states, /odom and /scan win
        # (keep-last 1: docs/architecture.md "Input policy"). With deeper readers a pusher that
        # fell behind worked through 0.1 s of queued joint states while its /odom queue held
        # 1 s: each tick then judged /odom (and /scan) stale and pushed with zero force.
        inputs = topics.sensor_qos() if p.use_lockstep_inputs else topics.control_qos()
        self._js_reader: PolledSubscription | None = None
        if p.joint_states_poll_period_s > 0.0:
            self._js_reader = PolledSubscription(self, JointState, topics.JOINT_STATES, inputs,
                                                 raw=True)
            self.create_timer(p.joint_states_poll_period_s, self._poll_joint_states,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))
        else:
            self.create_subscription(JointState, topics.JOINT_STATES, self._on_joint_states,
                                     inputs, raw=True)
        self._ft_reader = PolledSubscription(self, WrenchStamped, topics.WRIST_FT,
                                             topics.sensor_qos(200), raw=True)
        self.create_subscription(Odometry, topics.ODOM, self._on_odom, inputs)
        self.create_subscription(LaserScan, topics.SCAN, self._on_scan, inputs)
        self.create_timer(0.02, self._check_pending, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f'cart_pusher: path {p.path_type} from {list(p.path_start_xy_m)}, '
                               f'{p.nominal_rate_mps} m/s, cart {p.cart_mass_kg} kg')

    @staticmethod
    def _new_core(p) -> CartPusher:
        return CartPusher(
            p.path(), p.cart_model_params(), p.planner_params(), p.ekf_params(),
            p.speed_law_params(), p.tool_offset_m, p.ft_sensor_offset_m,
            initial_pose_std=p.initial_pose_std,
            timeouts_s={'ft': p.wrist_ft_timeout_s, 'scan': p.laser_timeout_s,
                        'odom': p.odom_timeout_s})

    def _new_epoch(self, name: str, stamp_ns: int) -> None:
        """A valid ``name`` sample stamped ``stamp_ns``: when it is older than the last one of
        that input (the clock jumped back, a simulation reset), the state of the old timeline
        goes (the EKF, s and the force planning, the stamp-keyed /wrist_ft, /odom and /scan, a
        pending tick) and the node starts over as from its first joint state; the e-stop stays
        as it is (docs/fault_handling.md "Clock jumps backwards")."""
        if not self._epochs.observe(name, stamp_ns):
            return
        self._core = self._new_core(self._params.value)
        self._ft.clear()
        self._odom.clear()
        self._scans.clear()
        self._last_scan_used = self._scan_given_up = -1
        self._last_tick_ns = None
        self._last_output_group = -1
        self._pending = None
        self.get_logger().warning(
            f'clock jumped back {self._epochs.last_jump_ns / 1e9:.3f} s ({name} stamped '
            f'{stamp_ns / 1e9:.3f} s): cart estimate and push reset, starting over')

    # ------------------------------------------------------------------ inputs
    @staticmethod
    def _trim(d: dict) -> None:
        while len(d) > _KEEP:
            del d[next(iter(d))]

    def _poll_ft(self) -> None:
        for data in self._ft_reader.take_all():
            try:
                stamp, frame, w = parse_wrench_stamped(data)
            except CdrError:
                self._health.rejected('wrist_ft', 'unreadable')
                continue
            bad = wrist_ft_problem(frame, w)
            if bad is not None:
                self._health.rejected('wrist_ft', bad, f'frame {frame!r}')
                continue
            self._ft[stamp] = w
        self._trim(self._ft)

    def destroy_node(self):
        self._ft_reader.destroy()
        if self._js_reader is not None:
            self._js_reader.destroy()
        return super().destroy_node()

    def _on_odom(self, m: Odometry) -> None:
        pos, q = m.pose.pose.position, m.pose.pose.orientation
        bad = V.odometry_problem(m, topics.WORLD_FRAME)
        if bad is not None:
            self._health.rejected('odom', bad, f'frame {m.header.frame_id!r}')
            return
        t_ns = stamp_to_ns(m.header.stamp)
        self._new_epoch('odom', t_ns)
        self._odom[t_ns] = (pos.x, pos.y, quat_to_yaw(q))
        self._trim(self._odom)
        self._try_pending()

    def _on_scan(self, m: LaserScan) -> None:
        bad, scan = scan_input(m)
        if bad is not None:
            self._health.rejected('scan', bad, V.laser_scan_detail(m))
            return
        t_ns = stamp_to_ns(m.header.stamp)
        self._new_epoch('scan', t_ns)
        self._scans[t_ns] = scan
        while len(self._scans) > 8:
            del self._scans[next(iter(self._scans))]
        self._try_pending()

    def _poll_joint_states(self) -> None:
        """``joint_states_poll_period_s`` > 0: the newest waiting /joint_states, if any."""
        data = self._js_reader.take_newest()
        if data is not None:
            self._on_joint_states(data)

    def _step(self, stamp_ns: int) -> int:
        """The bridge step index of a /joint_states stamp."""
        return int(round(stamp_ns * 1e-9 / self._params.value.joint_state_period_s))

    def _tick_period(self, stamp_ns: int) -> int:
        """The tick period (``publish_every_n`` steps) a /joint_states stamp falls in."""
        return self._step(stamp_ns) // self._params.value.publish_every_n

    def _on_joint_states(self, data) -> None:
        try:
            v = self._parser.parse(data) if not isinstance(data, JointState) else None
        except CdrError:
            self._health.rejected('joint_states', 'unreadable')
            return
        if v is None:
            return
        p = self._params.value
        if p.use_lockstep_inputs:
            # lockstep: exactly the due steps (every sample comes, in order)
            if self._step(v.stamp_ns) % p.publish_every_n:
                return
        elif self._last_tick_ns is not None and \
                self._tick_period(v.stamp_ns) == self._tick_period(self._last_tick_ns):
            return       # realtime: this tick period is done
        # a candidate is checked before it can start a tick (or expire the pending one)
        bad = V.joint_state_problem(v.name, v.position, v.velocity, topics.ARM_JOINT_NAMES)
        if bad is not None:
            self._health.rejected('joint_states', bad)
            return
        self._new_epoch('joint_states', v.stamp_ns)
        if not p.use_lockstep_inputs and self._last_tick_ns is not None and \
                self._tick_period(v.stamp_ns) < self._tick_period(self._last_tick_ns):
            return       # an older period than the last tick's (another publisher's stamp)
        if self._pending is not None:
            self._try_pending(expired=True)
        self._pending, self._pending_wall = v, time.monotonic()
        self._try_pending()

    # ------------------------------------------------------------------ lockstep matching
    @staticmethod
    def _newest_at_or_before(d: dict, t_ns: int):
        best = None
        for s in d:
            if s <= t_ns and (best is None or s > best):
                best = s
        return best

    def _ready(self, t_ns: int) -> bool:
        p = self._params.value
        self._poll_ft()
        if not p.use_lockstep_inputs:
            return True
        if t_ns not in self._ft:
            deadline = time.monotonic() + p.ft_poll_wait_s
            while t_ns not in self._ft and time.monotonic() < deadline:
                time.sleep(5e-5)
                self._poll_ft()
            if t_ns not in self._ft:
                return False
        need_odom = (t_ns // int(p.odom_period_s * 1e9)) * int(p.odom_period_s * 1e9)
        if need_odom not in self._odom:
            return False
        need_scan = (t_ns // int(p.scan_period_s * 1e9)) * int(p.scan_period_s * 1e9)
        return need_scan in self._scans or need_scan <= max(self._last_scan_used,
                                                            self._scan_given_up)

    def _try_pending(self, expired: bool = False) -> None:
        v = self._pending
        if v is None:
            return
        if not expired and not self._ready(v.stamp_ns):
            return
        if expired:
            self._waits_expired += 1
            self._poll_ft()        # the samples that came since the last poll take part
            p = self._params.value
            if p.use_lockstep_inputs:
                # A sample waited for until expiry was lost (a dropped publication): the later
                # ticks that need the same /scan do not wait for it again.
                period = int(p.scan_period_s * 1e9)
                need_scan = (v.stamp_ns // period) * period
                if need_scan not in self._scans:
                    self._scan_given_up = max(self._scan_given_up, need_scan)
        self._pending = None
        self._tick(v)

    def _check_pending(self) -> None:
        if self._pending is None:
            return
        # /wrist_ft is polled, not a callback: a sample that came after the tick's last poll
        # makes it ready here, instead of the tick expiring without it
        self._try_pending()
        if self._pending is not None and \
                time.monotonic() - self._pending_wall > self._params.value.lockstep_wait_s:
            self._try_pending(expired=True)

    # ------------------------------------------------------------------ the tick
    def _tick(self, v) -> None:
        self._timer.start()
        p = self._params.value
        t_ns = v.stamp_ns
        lo = self._last_tick_ns if self._last_tick_ns is not None else t_ns - 1
        for s in sorted(k for k in self._ft if lo < k <= t_ns):
            self._core.add_wrist_ft(self._ft[s])
        ft_s = self._newest_at_or_before(self._ft, t_ns)
        od_s = self._newest_at_or_before(self._odom, t_ns)
        sc_s = self._newest_at_or_before(self._scans, t_ns)
        self._last_tick_ns = t_ns
        if od_s is None:
            self._set_status(NodeStatus.WAITING)
            self._timer.stop()
            return
        scan = None
        if sc_s is not None and sc_s > self._last_scan_used:
            scan = self._scans[sc_s]
            self._last_scan_used = sc_s
        inf = math.inf
        ages = {'ft': inf if ft_s is None else (t_ns - ft_s) / 1e9,
                'odom': (t_ns - od_s) / 1e9,
                'scan': inf if sc_s is None and self._last_scan_used < 0
                else (t_ns - max(sc_s or 0, self._last_scan_used)) / 1e9}
        tmo = self._core.timeouts_s
        for key, name in (('ft', 'wrist_ft'), ('scan', 'scan'), ('odom', 'odom')):
            self._health.set_stale(name, ages[key] > tmo.get(key, inf))
        q = self._joint_positions(v)
        out = self._core.tick(t_ns / 1e9, q, self._odom[od_s], ages, scan,
                              estop=self._estop.engaged)
        # Every output_every_n-th tick, the one just before each multiple of n ticks (2: the
        # tick 5 ms before each /odom stamp, whose outputs the platform's force tick uses): the
        # first of each group of n tick periods (period + 1) // n; realtime: the first tick of
        # the group that came (a skipped one is made up by the next tick of its group).
        group, rest = divmod(self._tick_period(t_ns) + 1, p.output_every_n)
        if p.use_lockstep_inputs:
            outputs = rest == 0
        else:
            outputs = group > self._last_output_group
        if outputs:
            self._last_output_group = group
        self._publish(out, t_ns, outputs)
        self._ticks += 1
        self._timer.stop()
        if outputs or scan is not None:
            self._state.publish([out.channels[n] for n in STATE_CHANNELS], stamp_ns=t_ns)
        self._set_status(_STATUS[out.status], out.detail)

    def _joint_positions(self, v) -> np.ndarray:
        idx = {n: i for i, n in enumerate(v.name)}
        try:
            return np.array([v.position[idx[n]] for n in topics.ARM_JOINT_NAMES], float)
        except (KeyError, IndexError):
            return np.full(6, np.nan)

    def _publish(self, out, t_ns: int, outputs: bool = True) -> None:
        W = topics.WORLD_FRAME
        x, P = out.x, out.P
        if not outputs:
            self._publish_ee(out, t_ns)
            return
        est = Odometry()
        _set_stamp(est.header, t_ns, W)
        est.child_frame_id = 'cart'
        est.pose.pose.position.x, est.pose.pose.position.y = float(x[0]), float(x[1])
        est.pose.pose.orientation.z = math.sin(0.5 * float(x[2]))
        est.pose.pose.orientation.w = math.cos(0.5 * float(x[2]))
        cov = np.zeros((6, 6))
        idx = (0, 1, 5)
        for i, a in enumerate(idx):
            for j, b in enumerate(idx):
                cov[a, b] = P[i, j]
        est.pose.covariance = [float(c) for c in cov.ravel()]
        est.twist.twist.linear.x, est.twist.twist.angular.z = float(x[3]), float(x[4])
        tcov = np.zeros((6, 6))
        tcov[0, 0], tcov[0, 5], tcov[5, 0], tcov[5, 5] = P[3, 3], P[3, 4], P[4, 3], P[4, 4]
        est.twist.covariance = [float(c) for c in tcov.ravel()]
        self._pub_est.publish(est)
        ref = Vector3Stamped()
        _set_stamp(ref.header, t_ns, W)
        ref.vector.x, ref.vector.y, ref.vector.z = float(out.s), float(out.s_dot), float(out.s_ddot)
        self._pub_ref.publish(ref)
        for pub, F, tz in ((self._pub_wrench, out.force_desired, 0.0),
                           (self._pub_meas, out.force_measured, out.channels.get('tau_z', 0.0))):
            m = WrenchStamped()
            _set_stamp(m.header, t_ns, W)
            m.wrench.force.x, m.wrench.force.y, m.wrench.force.z = float(F[0]), float(F[1]), 0.0
            m.wrench.torque.z = float(tz)
            pub.publish(m)
        if np.all(np.isfinite(out.base_target)):
            b = PoseStamped()
            _set_stamp(b.header, t_ns, W)
            b.pose.position.x, b.pose.position.y = float(out.base_target[0]), float(out.base_target[1])
            b.pose.orientation.z = math.sin(0.5 * float(out.base_target[2]))
            b.pose.orientation.w = math.cos(0.5 * float(out.base_target[2]))
            self._pub_base.publish(b)
            tw = TwistStamped()
            _set_stamp(tw.header, t_ns, W)
            tw.twist.linear.x, tw.twist.linear.y, tw.twist.angular.z = (
                float(v) for v in out.base_twist)
            self._pub_base_tw.publish(tw)
            ac = AccelStamped()
            _set_stamp(ac.header, t_ns, W)
            ac.accel.linear.x, ac.accel.linear.y, ac.accel.angular.z = (
                float(v) for v in out.base_accel)
            self._pub_base_ac.publish(ac)
        self._publish_ee(out, t_ns)

    def _publish_ee(self, out, t_ns: int) -> None:
        if out.ee_target is not None:
            # The arm's target is complete with its (zero) feed-forward of the same stamp.
            etw, eac = TwistStamped(), AccelStamped()
            _set_stamp(etw.header, t_ns, topics.ARM_BASE_FRAME)
            _set_stamp(eac.header, t_ns, topics.ARM_BASE_FRAME)
            self._pub_ee_tw.publish(etw)
            self._pub_ee_ac.publish(eac)
            pe, R = out.ee_target
            e = PoseStamped()
            _set_stamp(e.header, t_ns, topics.ARM_BASE_FRAME)
            e.pose.position.x, e.pose.position.y, e.pose.position.z = (float(v) for v in pe)
            qx, qy, qz, qw = quat_xyzw_from_matrix(R)
            e.pose.orientation.x, e.pose.orientation.y = float(qx), float(qy)
            e.pose.orientation.z, e.pose.orientation.w = float(qz), float(qw)
            self._pub_ee.publish(e)

    def _set_status(self, status: NodeStatus, detail: str = '') -> None:
        if status is not self._status or detail != self._detail:
            text = f'{status.name}: {status.message}{" (" + detail + ")" if detail else ""}'
            if status.value[0] == 'ERROR':
                self.get_logger().error(text)
            else:
                self.get_logger().info(text)
            self._status, self._detail = status, detail
        if not self._diag.due():
            return
        self._diag.publish(self._status, {
            'ticks': self._ticks, 'waits_expired': self._waits_expired,
            's': float(self._core.projector.s), 'held': bool(self._core.speed.held),
            'tick_p50_us': self._timer.percentile_us(50),
            'tick_p99_us': self._timer.percentile_us(99), **self._health_values(),
            **self._estop.diagnostics(), **self._epochs.diagnostics()})

    def _health_values(self) -> dict:
        """The InputHealth values without a stale flag of /joint_states (the node ticks on
        them: no state, no tick; its rejections are kept)."""
        return {k: v for k, v in self._health.diagnostics().items()
                if not k.endswith('.joint_states') or k.startswith('rejected.')}


main = main_for(CartPusherNode)
