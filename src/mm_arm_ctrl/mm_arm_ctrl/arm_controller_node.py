"""The ``arm_controller`` node: 1 kHz singularity-free hybrid PUMA 560 control (Ch. 4), thin wrapper.

Event-driven for the lockstep bridge: exactly one /arm_effort_controller/commands
(std_msgs/Float64MultiArray, 6 torques [N m]) per /joint_states message, computed in its callback
by :class:`mm_arm_ctrl.controller.ArmController` from the latest EE target.

Inputs: /joint_states (sensor_msgs/JointState, joint1..joint6), /ee_target
(geometry_msgs/PoseStamped, frame ``arm_base``), /ee_target/twist (TwistStamped) and
/ee_target/accel (AccelStamped) feed-forward, both in ``arm_base``; the target is extrapolated to
the joint state's stamp with its feed-forward. In lockstep (``lockstep_target_period_s`` > 0) a
tick uses the newest complete target stamped strictly before its joint state and waits for it
(the joint state is kept and processed when the target arrives), so the result does not depend
on arrival order; in realtime the latest target is used as it came. Outputs: the torque command, /arm_controller/state
(named vector, channels :data:`mm_arm_ctrl.controller.STATE_CHANNELS`) and /diagnostics.
No target yet, or a stale target (older than ``target_timeout_s`` of sim time): hold the position
with gravity compensation and say so in the status.

Fail safe (docs/fault_handling.md): every input is checked on arrival
(:mod:`mm_common.ros.validation`); a rejected message is never stored or answered, only counted
per input and reason in /diagnostics (``rejected.<input>.<reason>``) and logged once per burst,
so the tick goes on with the last valid sample until that one is stale. A rejected /joint_states
gets no command (the bridge keeps the previous one, then holds the arm itself after
``arm_command_timeout_s``). ``stale.<input>`` in /diagnostics says which input is stale.
/estop true (:class:`mm_common.ros.estop.Estop`): from the next tick on, every command is the
hold (joint PD with gravity compensation at the pose of engagement) until /estop false and
``/arm_controller/rearm``. Every command passes :class:`mm_common.ros.command_guard.CommandGuard`
(finite, six values, within the torque limits) before it is published.

Mode ``unified`` (Ch. 5, :mod:`mm_arm_ctrl.unified_control`): the EE target is in ``odom``; the
node also takes /odom (base pose and twist, extrapolated to the tick) and /base_target with
/base_target/twist (``odom``), and commands the arm rows of the unified model's torque (5.1) of
§5.3.1 in Ω0, the Ch. 4 hybrid's torque on the target seen from the moving arm base elsewhere.
In lockstep a tick at t uses the newest /odom stamped before t and not before the last multiple
of ``lockstep_odom_period_s`` before t, and the base target of the same stamp rule as the EE
target, waiting for them as for the EE target. Its own state is /arm_controller/unified_state
(:data:`mm_arm_ctrl.unified_control.UNIFIED_CHANNELS`). No /odom, or /odom older than
``odom_timeout_s``: hold position.
"""
from __future__ import annotations

import math
import time

import numpy as np
from geometry_msgs.msg import AccelStamped, PoseStamped, TwistStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState
from nav_msgs.msg import Odometry
from std_msgs.msg import Float64MultiArray

from mm_common import topics
from mm_common.input_buffer import StampedInputs
from mm_common.ros.cdr import CdrError, FixedLayout, JointStateParser, JointStateView
from mm_common.ros.conversions import quat_to_yaw, stamp_to_ns
from mm_common.ros.command_guard import CommandGuard
from mm_common.ros.diagnostics import DiagnosticsPublisher, LoopTimer, NamedStatePublisher, Status
from mm_common.ros.estop import Estop
from mm_common.ros.stamp_epochs import StampEpochs
from mm_common.ros.tick_span import TickSpan
from mm_common.ros.input_health import InputHealth
from mm_common.ros import validation as V
from mm_common.ros.node_main import main_for
from mm_common.ros.params import ParameterSnapshot

from .command_age import CommandAgeTracker
from .controller import STATE_CHANNELS, ArmController, ControllerStatus
from .safe_hold import gravity_damping_torque
from .conversions import joint_index_map, target_from_messages
from .params import ArmControllerParams
from .unified_control import UNIFIED_CHANNELS, BaseMotion, BaseTarget, UnifiedArmController


class NodeStatus(Status):
    """/diagnostics status of the node (the tick's own status adds detail)."""

    WAITING_FOR_JOINT_STATES = ('WARN', 'waiting for the first /joint_states')
    OK = ('OK', 'tracking the EE target')
    JOINT_LEVEL = ('OK', 'joint-level control near a singularity (Omega2)')
    WAITING_FOR_TARGET = ('WARN', 'no /ee_target yet: holding position with gravity compensation')
    STALE_TARGET = ('WARN', '/ee_target older than target_timeout_s: holding position')
    BAD_TARGET = ('ERROR', '/ee_target not finite or not in the expected frame (arm_base; odom in '
                  'mode unified): holding position')
    TARGET_REJECTED = ('WARN', 'the newest /ee_target part was rejected (rejected.* in '
                       '/diagnostics): the last valid target is used until it is stale')
    ESTOP = ('WARN', '/estop engaged: holding position with gravity compensation until /estop '
             'false and ~/rearm')
    WAITING_FOR_ODOM = ('WARN', 'mode unified: no /odom (or older than odom_timeout_s): holding '
                        'position')
    BAD_JOINT_STATE = ('ERROR', '/joint_states malformed or not finite: holding last gravity torque')
    JOINT_STATES_STALE = ('ERROR', '/joint_states older than joint_state_timeout_s (wall)')
    JOINT_STATES_LATE = ('WARN', 'loop late (a state older than joint_state_timeout_s when '
                         'processed, or a command applied later than max_command_age_s): safe '
                         'hold, gravity compensation with joint damping')
    SATURATED = ('WARN', 'torque command clamped to the joint limits')


_I_M7, _I_M8, _I_REGION, _I_STATUS = (STATE_CHANNELS.index(n) for n in ('m7', 'm8', 'region',
                                                                        'status'))
_TARGETS_KEPT = 32       # target stamps kept (0.16 s at 200 Hz)
_NO_LIMIT_NS = 1 << 62
_STEP_NS = 1_000_000     # the bridge's step: /joint_states' effort is the torque of the step before
_ACCEL_MAX_GAP_S = 0.05  # /odom twists further apart give no base acceleration
#: An /ee_target in arm_base farther than this from its origin is rejected as out of reach [m].
TARGET_REACH_M = V.ARM_TARGET_REACH_M


_STATUS_MAP = {
    ControllerStatus.OK: NodeStatus.OK,
    ControllerStatus.JOINT_LEVEL: NodeStatus.JOINT_LEVEL,
    ControllerStatus.WAITING: NodeStatus.WAITING_FOR_TARGET,
    ControllerStatus.STALE_TARGET: NodeStatus.STALE_TARGET,
    ControllerStatus.INVALID_TARGET: NodeStatus.BAD_TARGET,
    ControllerStatus.INVALID_STATE: NodeStatus.BAD_JOINT_STATE,
    ControllerStatus.SATURATED: NodeStatus.SATURATED,
}


class ArmControllerNode(Node):
    """One torque command per /joint_states with :class:`ArmController`."""

    def __init__(self, **kwargs):
        super().__init__('arm_controller', **kwargs)
        self._params = ParameterSnapshot(self, ArmControllerParams, on_change=self._on_params)
        p0 = self._params.value
        self._unified = (UnifiedArmController(p0, p0.base_mass_kg, p0.base_yaw_inertia_kgm2)
                         if p0.mode == 'unified' else None)
        self._core = self._unified.core if self._unified else ArmController(p0)
        self._frame = topics.WORLD_FRAME if self._unified else topics.ARM_BASE_FRAME
        qos = topics.writer_qos()
        self._cmd_pub = self.create_publisher(Float64MultiArray, topics.ARM_EFFORT_CMD, qos)
        self._state_pub = NamedStatePublisher(self, '~/state', STATE_CHANNELS)
        self._diag = DiagnosticsPublisher(self, rate_hz=2.0)
        self._timer = LoopTimer()
        self._cmd_layout = FixedLayout(Float64MultiArray(), {'data': 6}, stamp=None)
        self._parser = JointStateParser()
        self._last_stamp_ns = 0
        self._targets = StampedInputs(('pose', 'twist', 'accel'), keep=_TARGETS_KEPT)
        self._ages = CommandAgeTracker()
        self._index: list[int] | None = None
        self._target = None
        self._target_key = None
        self._index_names: tuple = ()
        self._last_js_wall: float | None = None
        self._status = NodeStatus.WAITING_FOR_JOINT_STATES
        self._ticks = 0
        self._span = TickSpan()
        self._bad_joint_states = 0
        self._bad_targets = 0
        self._saturated = 0
        self._stale_states = 0
        self._loop_late = False
        self._odom_missing = False
        self._estop = Estop(self)
        self._epochs = StampEpochs()
        self._health = InputHealth(self.get_logger())
        h = self._health
        h.add('joint_states', topics.JOINT_STATES, 'no command sent (the bridge holds the arm)')
        h.add('ee_target', topics.EE_TARGET, 'holding position with gravity compensation')
        h.add('ee_target_twist', topics.EE_TARGET_TWIST, 'zero velocity feed-forward')
        h.add('ee_target_accel', topics.EE_TARGET_ACCEL, 'zero acceleration feed-forward')
        if p0.mode == 'unified':
            h.add('odom', topics.ODOM, 'holding position')
            h.add('base_target', topics.BASE_TARGET, 'base rows without a base target')
        self._ff_missing = (True, True)
        self._target_rejected = False
        self._cmd_guard = CommandGuard(topics.ARM_EFFORT_CMD, self._core.limits,
                                       self.get_logger())
        self.create_subscription(PoseStamped, topics.EE_TARGET, self._on_pose, qos)
        if self._unified:
            self._odoms: dict[int, BaseMotion] = {}
            self._base_targets = StampedInputs(('pose', 'twist'), keep=_TARGETS_KEPT)
            self._base_target, self._base_key = None, None
            self._odom_ns = int(round(p0.lockstep_odom_period_s * 1e9))
            self._unified_pub = NamedStatePublisher(self, '~/unified_state', UNIFIED_CHANNELS)
            self.create_subscription(Odometry, topics.ODOM, self._on_odom, qos)
            self.create_subscription(PoseStamped, topics.BASE_TARGET, self._on_base_pose, qos)
            self.create_subscription(TwistStamped, topics.BASE_TARGET_TWIST, self._on_base_twist,
                                     qos)
        self.create_subscription(TwistStamped, topics.EE_TARGET_TWIST, self._on_twist, qos)
        self.create_subscription(AccelStamped, topics.EE_TARGET_ACCEL, self._on_accel, qos)
        # Raw: the bytes are parsed here (mm_common.ros.cdr), without rclpy's conversion.
        # Lockstep (lockstep_target_period_s > 0): a deep reader, so a sample of another
        # publisher arriving right after the bridge's cannot displace it (topics.control_qos).
        self.create_subscription(JointState, topics.JOINT_STATES, self._on_joint_states,
                                 topics.control_qos(lockstep=p0.lockstep_target_period_s > 0.0),
                                 raw=True)
        # Wall-clock (steady) timers: on sim time they would never fire while the lockstep
        # bridge waits for this node, which is exactly when they are needed.
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.2, self._watchdog, clock=steady)
        # Lockstep targets (lockstep_target_period_s > 0): the tick waiting for its target.
        self._lockstep_ns = int(round(self._params.value.lockstep_target_period_s * 1e9))
        self._pending_js: JointStateView | None = None
        self._pending_wall = 0.0
        self._target_waits_expired = 0
        self._last_event = None
        if self._lockstep_ns:
            self.create_timer(0.02, self._check_pending, clock=steady)
        p = self._params.value
        self.get_logger().info(f'arm_controller: variant {p.variant}, tool offset '
                               f'{p.tool_offset_m} m, frame {topics.ARM_BASE_FRAME}')

    def _new_epoch(self, name: str, stamp_ns: int) -> None:
        """A valid ``name`` sample stamped ``stamp_ns``: when it is older than the last one of
        that input (the clock jumped back, a simulation reset), the state of the old timeline
        goes (the controller with its switching state, the stamped targets and /odom, a pending
        joint state, the command ages) and the node starts over as from its first state."""
        if not self._epochs.observe(name, stamp_ns):
            return
        p = self._params.value
        if self._unified:
            self._unified = UnifiedArmController(p, p.base_mass_kg, p.base_yaw_inertia_kgm2)
            self._core = self._unified.core
            self._odoms = {}
            self._base_targets = StampedInputs(('pose', 'twist'), keep=_TARGETS_KEPT)
            self._base_target, self._base_key = None, None
        else:
            self._core = ArmController(p)
        self._targets = StampedInputs(('pose', 'twist', 'accel'), keep=_TARGETS_KEPT)
        self._target, self._target_key = None, None
        self._pending_js = None
        self._ages = CommandAgeTracker()
        self._span.reset()
        self._loop_late = False
        self._last_event = None
        self.get_logger().warning(
            f'clock jumped back {self._epochs.last_jump_ns / 1e9:.3f} s ({name} stamped '
            f'{stamp_ns / 1e9:.3f} s): controller state reset, starting over')

    def _on_params(self, params: ArmControllerParams) -> None:
        (self._unified or self._core).set_params(params)
        self.get_logger().info(f'parameters updated (variant {params.variant})')

    # ------------------------------------------------------------------ targets
    def _on_pose(self, msg: PoseStamped) -> None:
        m = msg.pose
        reach = TARGET_REACH_M if self._frame == topics.ARM_BASE_FRAME else None
        bad = V.pose_problem(V.xyz(m.position), V.xyzw(m.orientation), msg.header.frame_id,
                             self._frame, reach)
        self._target_rejected = bad is not None
        self._on_target_part('pose', msg, 'ee_target', bad)

    def _on_twist(self, msg: TwistStamped) -> None:
        t = msg.twist
        self._on_target_part('twist', msg, 'ee_target_twist', V.twist_problem(
            V.xyz(t.linear), V.xyz(t.angular), msg.header.frame_id, self._frame))

    def _on_accel(self, msg: AccelStamped) -> None:
        a = msg.accel
        self._on_target_part('accel', msg, 'ee_target_accel', V.accel_problem(
            V.xyz(a.linear), V.xyz(a.angular), msg.header.frame_id, self._frame))

    def _on_target_part(self, part: str, msg, name: str = '', bad: str | None = None) -> None:
        """File one part (pose, twist or accel) of a target by its stamp (a rejected part is
        only counted); in lockstep, retry the joint state waiting for a complete target."""
        if bad is not None:
            self._health.rejected(name, bad, f'frame {msg.header.frame_id!r}')
            return
        self._targets.add(part, stamp_to_ns(msg.header.stamp), msg)
        if self._lockstep_ns:
            self._try_pending()

    # ------------------------------------------------------------------ unified mode inputs
    def _on_odom(self, msg: Odometry) -> None:
        po, tw = msg.pose.pose.position, msg.twist.twist
        bad = V.odometry_problem(msg, topics.WORLD_FRAME)
        if bad is not None:
            self._health.rejected('odom', bad)
            return
        yaw = quat_to_yaw(msg.pose.pose.orientation)
        c, s_ = math.cos(yaw), math.sin(yaw)
        t_ns = stamp_to_ns(msg.header.stamp)
        self._new_epoch('odom', t_ns)
        twist = np.array([c * tw.linear.x - s_ * tw.linear.y, s_ * tw.linear.x + c * tw.linear.y,
                          tw.angular.z])
        # the base acceleration from the twist of the previous /odom (by stamp, so lockstep runs
        # are deterministic); none after a gap
        older = [k for k in self._odoms if k < t_ns]
        accel = None
        if older:
            prev = self._odoms[max(older)]
            gap = t_ns / 1e9 - prev.stamp_s
            if 0.0 < gap <= _ACCEL_MAX_GAP_S:
                p = self._params.value
                lim = np.array([p.base_accel_limit_mps2] * 2 + [p.base_yaw_accel_limit_radps2])
                accel = np.clip((twist - prev.twist) / gap, -lim, lim)
        self._odoms[t_ns] = BaseMotion(t_ns / 1e9, np.array([po.x, po.y, yaw]), twist, accel)
        while len(self._odoms) > _TARGETS_KEPT:
            del self._odoms[next(iter(self._odoms))]
        if self._lockstep_ns:
            self._try_pending()

    def _on_base_pose(self, msg: PoseStamped) -> None:
        m = msg.pose
        self._on_base_part('pose', msg, V.pose_problem(
            V.xyz(m.position), V.xyzw(m.orientation), msg.header.frame_id, topics.WORLD_FRAME))

    def _on_base_twist(self, msg: TwistStamped) -> None:
        t = msg.twist
        self._on_base_part('twist', msg, V.twist_problem(
            V.xyz(t.linear), V.xyz(t.angular), msg.header.frame_id, topics.WORLD_FRAME))

    def _on_base_part(self, part: str, msg, bad: str | None = None) -> None:
        if bad is not None:
            self._health.rejected('base_target', bad, f'{part}, frame {msg.header.frame_id!r}')
            return
        self._base_targets.add(part, stamp_to_ns(msg.header.stamp), msg)
        if self._lockstep_ns:
            self._try_pending()

    def _base_target_at(self, stamp_ns: int | None) -> BaseTarget | None:
        """BaseTarget of the parts stamped ``stamp_ns``, rebuilt only when the stamp changes."""
        if stamp_ns is None:
            return None
        if stamp_ns == self._base_key:
            return self._base_target
        self._base_target, self._base_key = self._build_base_target(stamp_ns), stamp_ns
        return self._base_target

    def _build_base_target(self, stamp_ns: int) -> BaseTarget | None:
        pm = self._base_targets.get('pose', stamp_ns)
        tw = self._base_targets.get('twist', stamp_ns)
        if pm is None or tw is None:
            return None
        yaw = quat_to_yaw(pm.pose.orientation)
        return BaseTarget(stamp_ns / 1e9, np.array([pm.pose.position.x, pm.pose.position.y, yaw]),
                          np.array([tw.twist.linear.x, tw.twist.linear.y, tw.twist.angular.z]))

    def _odom_before(self, t_ns: int, expired: bool):
        """(ready, BaseMotion): the newest /odom stamped before t_ns (lockstep: not before the
        last multiple of its period before t_ns, else not ready unless expired)."""
        keys = [k for k in self._odoms if k < t_ns]
        best = max(keys) if keys else None
        per = self._odom_ns
        if self._lockstep_ns and per and not expired and t_ns > per and \
                (best is None or best < ((t_ns - 1) // per) * per):
            return False, None
        return True, (None if best is None else self._odoms[best])

    def _unified_inputs(self, t_ns: int, expired: bool):
        """(ready, base motion, base target) for a unified tick at t_ns."""
        ok, odom = self._odom_before(t_ns, expired)
        if self._lockstep_ns:
            period = self._lockstep_ns
            required = ((t_ns - 1) // period) * period
            bt = self._base_targets.newest_complete_before(t_ns, max(required, 0))
            if bt is None and not expired and required >= 0 and t_ns > period:
                return False, None, None
        else:
            bt = self._base_targets.newest_complete
        return ok, odom, self._base_target_at(bt)

    def _target_at(self, stamp_ns: int):
        """TaskTarget of the target parts stamped ``stamp_ns`` (missing feed-forward parts are
        zero), rebuilt only when the stamp changes."""
        if stamp_ns != self._target_key:
            pose = self._targets.get('pose', stamp_ns)
            tw, ac = self._targets.get('twist', stamp_ns), self._targets.get('accel', stamp_ns)
            target = target_from_messages(pose, (tw,) if tw else (), (ac,) if ac else ())
            self._ff_missing = (tw is None, ac is None)
            if pose.header.frame_id not in ('', self._frame):
                target.p = np.full(3, np.nan)    # wrong frame: treated as an invalid target
            self._target, self._target_key = target, stamp_ns
        return self._target

    def _latest_target(self):
        """Realtime: the newest complete target (else the newest pose alone), as it came."""
        s = self._targets.newest_complete
        if s is None or self._targets.get('pose', s) is None:
            s = self._targets.newest_before('pose', _NO_LIMIT_NS)
        return None if s is None else self._target_at(s)

    def _lockstep_target(self, t_ns: int, expired: bool):
        """(ready, target) for the joint state stamped t_ns in lockstep.

        The target is the newest complete one (pose, twist and accel of one stamp) stamped
        strictly before t_ns and not older than the last multiple of the period before t_ns:
        which messages happened to arrive first does not change it. Not arrived: (False, None)
        unless ``expired``, then the newest pose before t_ns as it is (counted)."""
        period = self._lockstep_ns
        required = ((t_ns - 1) // period) * period
        if required < 0:                          # before the first target is due
            return True, None
        best = self._targets.newest_complete_before(t_ns, required)
        if best is not None:
            return True, self._target_at(best)
        if not expired:
            return False, None
        self._target_waits_expired += 1
        s = self._targets.newest_before('pose', t_ns)
        return True, (None if s is None else self._target_at(s))

    def _try_pending(self, expired: bool = False) -> None:
        msg = self._pending_js
        if msg is None:
            return
        ready, target = self._lockstep_target(msg.stamp_ns, expired)
        extra = None
        if ready and self._unified:
            ok, odom, bt = self._unified_inputs(msg.stamp_ns, expired)
            ready, extra = ok, (odom, bt)
        if ready:
            self._pending_js = None
            self._process(msg, target, extra)

    def _check_pending(self) -> None:
        """Timer: a tick waiting longer than lockstep_target_wait_s (wall) goes on without."""
        if self._pending_js is not None and \
                time.monotonic() - self._pending_wall > self._params.value.lockstep_target_wait_s:
            self._try_pending(expired=True)

    # ------------------------------------------------------------------ joint states
    def _on_joint_states(self, data) -> None:
        """A /joint_states sample: serialized bytes (the raw subscription) or a message."""
        msg = self._view(data)
        bad = 'unreadable' if msg is None else V.joint_state_problem(
            msg.name, msg.position, msg.velocity, topics.ARM_JOINT_NAMES)
        if bad is not None:
            # Not stored, not answered: the drive keeps the previous command (a reply here would
            # be taken as the reply to the bridge's own state in lockstep).
            self._health.rejected('joint_states', bad)
            return
        self._new_epoch('joint_states', msg.stamp_ns)
        self._last_js_wall = time.monotonic()
        self._health.set_stale('joint_states', False)
        if self._lockstep_ns:
            if self._pending_js is not None:      # its target never came: go on without it
                self._try_pending(expired=True)
            self._pending_js, self._pending_wall = msg, self._last_js_wall
            self._try_pending()
            return
        extra = self._unified_inputs(msg.stamp_ns, True)[1:] if self._unified else None
        self._process(msg, self._latest_target(), extra)

    def _view(self, data) -> JointStateView | None:
        """The sample as a :class:`JointStateView`; None for unreadable bytes."""
        if isinstance(data, JointState):
            return JointStateView(stamp_to_ns(data.header.stamp), tuple(data.name),
                                  data.position, data.velocity, data.effort)
        try:
            v = self._parser.parse(data)
        except CdrError:
            return None
        self._last_stamp_ns = v.stamp_ns
        return v

    def _state_arrays(self, msg: JointStateView):
        """(q, dq) of joint1..joint6 by name (NaNs when malformed)."""
        names = tuple(msg.name)
        if names != self._index_names:
            self._index = joint_index_map(names)
            self._index_names = names
        idx = self._index
        if idx is None or len(msg.position) != len(names) or len(msg.velocity) != len(names):
            return np.full(6, np.nan), np.full(6, np.nan)
        pos, vel = msg.position, msg.velocity
        return np.array([pos[i] for i in idx]), np.array([vel[i] for i in idx])

    def _echo(self, msg: JointStateView, stamp_ns: int) -> None:
        """Match the applied effort this state reports to the command that produced it; a
        command applied later than max_command_age_s after its state marks the loop late."""
        idx = self._index
        if idx is not None and len(msg.effort) == len(msg.name):
            eff = msg.effort
            age = self._ages.echoed([eff[i] for i in idx], stamp_ns, _STEP_NS)
            if age is not None:
                self._loop_late = age > self._params.value.max_command_age_s * 1e9

    def _process(self, msg: JointStateView, target, extra=None) -> None:
        self._timer.start()
        p = self._params.value
        stamp_ns = msg.stamp_ns
        t = stamp_ns / 1e9
        q, dq = self._state_arrays(msg)
        self._echo(msg, stamp_ns)
        now_ns = self.get_clock().now().nanoseconds      # once per tick (staleness, diagnostics)
        stale = self._loop_late or self._late(stamp_ns, p.joint_state_timeout_s, now_ns)
        h = self._health
        fresh = target is None or (t - target.stamp_s) <= p.target_timeout_s
        h.set_stale('ee_target', target is None or not fresh)
        h.set_stale('ee_target_twist', target is None or self._ff_missing[0])
        h.set_stale('ee_target_accel', target is None or self._ff_missing[1])
        if self._estop.engaged:
            tau = self._core.tick(t, q, dq, None)       # the hold at the pose of engagement
        elif stale:
            self._stale_states += 1
            tau = self._safe_hold(q, dq)
        else:
            if self._unified:
                odom, bt = extra if extra is not None else (None, None)
                if odom is not None and t - odom.stamp_s > p.odom_timeout_s:
                    odom = None
                self._odom_missing = odom is None
                h.set_stale('odom', odom is None)
                h.set_stale('base_target', bt is None or t - bt.stamp_s > p.target_timeout_s)
                tau = self._unified.tick(t, q, dq, odom, target, bt, fresh)
            else:
                tau = self._core.tick(t, q, dq, target, fresh)
        data = self._cmd_guard.check(tau, self._gravity_fallback).tolist()
        self._cmd_pub.publish(self._cmd_layout.pack(None, data))
        self._ages.sent(data, stamp_ns)
        dt = self._timer.stop()
        self._after_tick(msg, dt, stale, now_ns)

    def _gravity_fallback(self):
        """The command guard's replacement for a bad command: gravity at the last good q."""
        q = self._core._last_q
        return None if q is None else self._core.kin.gravity(q)

    def _safe_hold(self, q, dq):
        """Gravity compensation with joint damping (:mod:`mm_arm_ctrl.safe_hold`): no stiffness
        that delayed states could destabilise. Non-finite states give the last gravity torque."""
        p = self._params.value
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(dq))):
            return self._core.tick(0.0, q, dq, None)
        tau, _ = gravity_damping_torque(self._core.kin.gravity(q), dq,
                                        p.hold_damping_nms_per_rad, self._core.limits)
        return tau

    def _late(self, stamp_ns: int, timeout_s: float, now_ns: int | None = None) -> bool:
        """True when the state of ``stamp_ns`` is older than ``timeout_s`` on this node's clock
        (sim time from /clock, or a robot's wall clock) when it is processed: a loaded machine in
        realtime mode. Stamps more than a day away from the clock (a test's made-up stamps on
        the wall clock) are not judged."""
        if now_ns is None:
            now_ns = self.get_clock().now().nanoseconds
        age_s = (now_ns - stamp_ns) / 1e9
        return timeout_s < age_s < 86400.0

    def _after_tick(self, msg: JointStateView, dt: float, stale: bool,
                    now_ns: int | None = None) -> None:
        """Status, counters, the decimated state vector and diagnostics after a tick."""
        p = self._params.value
        core_status = self._core.status
        self._status = NodeStatus.JOINT_STATES_LATE if stale else _STATUS_MAP[core_status]
        if self._unified and not stale and self._odom_missing:
            self._status = NodeStatus.WAITING_FOR_ODOM
        if self._target_rejected and self._status in (NodeStatus.OK, NodeStatus.JOINT_LEVEL,
                                                      NodeStatus.SATURATED):
            self._status = NodeStatus.TARGET_REJECTED
        if self._estop.engaged:
            self._status = NodeStatus.ESTOP
        if core_status is ControllerStatus.INVALID_STATE:
            self._bad_joint_states += 1
        elif core_status is ControllerStatus.INVALID_TARGET:
            self._bad_targets += 1
        elif core_status is ControllerStatus.SATURATED:
            self._saturated += 1
        self._ticks += 1
        self._span.tick(msg.stamp_ns)
        st = self._core.state
        # Decimated, but every tick where a switching variable, the region or the status
        # changes is published, so switch times and the gammas at each switch stay exact.
        ev = (st[_I_M7], st[_I_M8], st[_I_REGION], st[_I_STATUS])
        if self._ticks % p.state_publish_every == 0 or ev != self._last_event:
            self._last_event = ev
            st[-1] = dt * 1e6
            self._state_pub.publish(st, stamp_ns=msg.stamp_ns)
            if self._unified:
                self._unified_pub.publish(self._unified.state, stamp_ns=msg.stamp_ns)
        if self._diag.due(now_ns):
            self._publish_diagnostics()

    def _watchdog(self) -> None:
        p = self._params.value
        if self._last_js_wall is not None and \
                time.monotonic() - self._last_js_wall > max(p.joint_state_timeout_s, 0.5):
            # No command is sent here: in lockstep an unsolicited command would be taken as the
            # reply to the next step. The bridge holds the arm itself when commands stop.
            self._status = NodeStatus.JOINT_STATES_STALE
            self._health.set_stale('joint_states', True)
            self._publish_diagnostics(force=True)

    def _publish_diagnostics(self, force: bool = False) -> None:
        s = dict(zip(STATE_CHANNELS, self._core.state))
        age = (time.monotonic() - self._last_js_wall) if self._last_js_wall else math.inf
        self._diag.publish(self._status, {
            'variant': self._params.value.variant, 'mode': self._params.value.mode,
            'law': float(self._unified.law) if self._unified else -1.0,
            'region': int(s['region']), 'm7': s['m7'], 'm8': s['m8'],
            'gamma_b': s['gamma_b'], 'gamma_i': s['gamma_i'], 'gamma_w': s['gamma_w'],
            'switches': self._core.switch_count,
            'tick_p50_us': self._timer.percentile_us(50), 'tick_p99_us': self._timer.percentile_us(99),
            'tick_max_us': self._timer.max_s * 1e6, 'joint_states_age_s': age,
            'ticks': self._ticks, 'bad_joint_states': self._bad_joint_states,
            'bad_targets': self._bad_targets, 'saturated_ticks': self._saturated,
            'target_waits_expired': self._target_waits_expired,
            'stale_states': self._stale_states, **self._ages.summary_ms(),
            **self._health.diagnostics(), **self._estop.diagnostics(),
            **self._cmd_guard.diagnostics(), **self._epochs.diagnostics(),
            **self._span.diagnostics(),
        }, force=force)


main = main_for(ArmControllerNode)
