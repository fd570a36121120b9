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
No target yet, a stale target (older than ``target_timeout_s`` of sim time), a target in another
frame or with NaNs: hold the position with gravity compensation and say so in the status.
Malformed or non-finite joint states: the last gravity torque, ERROR status.
"""
from __future__ import annotations

import math
import time
from collections import deque

import numpy as np
from geometry_msgs.msg import AccelStamped, PoseStamped, TwistStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from mm_common import topics
from mm_common.ros.conversions import stamp_to_s
from mm_common.ros.diagnostics import DiagnosticsPublisher, LoopTimer, NamedStatePublisher, Status
from mm_common.ros.node_main import main_for
from mm_common.ros.params import ParameterSnapshot

from .controller import STATE_CHANNELS, ArmController, ControllerStatus
from .conversions import joint_index_map, target_from_messages
from .params import ArmControllerParams


class NodeStatus(Status):
    """/diagnostics status of the node (the tick's own status adds detail)."""

    WAITING_FOR_JOINT_STATES = ('WARN', 'waiting for the first /joint_states')
    OK = ('OK', 'tracking the EE target')
    JOINT_LEVEL = ('OK', 'joint-level control near a singularity (Omega2)')
    WAITING_FOR_TARGET = ('WARN', 'no /ee_target yet: holding position with gravity compensation')
    STALE_TARGET = ('WARN', '/ee_target older than target_timeout_s: holding position')
    BAD_TARGET = ('ERROR', '/ee_target not finite or not in frame arm_base: holding position')
    BAD_JOINT_STATE = ('ERROR', '/joint_states malformed or not finite: holding last gravity torque')
    JOINT_STATES_STALE = ('ERROR', '/joint_states older than joint_state_timeout_s (wall)')
    SATURATED = ('WARN', 'torque command clamped to the joint limits')


_I_M7, _I_M8, _I_REGION, _I_STATUS = (STATE_CHANNELS.index(n) for n in ('m7', 'm8', 'region',
                                                                        'status'))
_LOCKSTEP_KEEP = 32      # targets kept by stamp in lockstep (0.16 s at 200 Hz)


def _stamp_ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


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
        self._core = ArmController(self._params.value)
        qos = topics.sensor_qos()
        self._cmd_pub = self.create_publisher(Float64MultiArray, topics.ARM_EFFORT_CMD, qos)
        self._state_pub = NamedStatePublisher(self, '~/state', STATE_CHANNELS)
        self._diag = DiagnosticsPublisher(self, rate_hz=2.0)
        self._timer = LoopTimer()
        self._cmd = Float64MultiArray()
        self._pose: PoseStamped | None = None
        self._twists: deque = deque(maxlen=16)     # recent feed-forwards: matched by stamp
        self._accels: deque = deque(maxlen=16)
        self._index: list[int] | None = None
        self._target = None
        self._target_key = None
        self._index_names: tuple = ()
        self._last_js_wall: float | None = None
        self._status = NodeStatus.WAITING_FOR_JOINT_STATES
        self._ticks = 0
        self._bad_joint_states = 0
        self._bad_targets = 0
        self._saturated = 0
        self.create_subscription(PoseStamped, topics.EE_TARGET, self._on_pose, qos)
        self.create_subscription(TwistStamped, topics.EE_TARGET_TWIST, self._on_twist, qos)
        self.create_subscription(AccelStamped, topics.EE_TARGET_ACCEL, self._on_accel, qos)
        self.create_subscription(JointState, topics.JOINT_STATES, self._on_joint_states, qos)
        # Wall-clock (steady) timers: on sim time they would never fire while the lockstep
        # bridge waits for this node, which is exactly when they are needed.
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.2, self._watchdog, clock=steady)
        # Lockstep targets (lockstep_target_period_s > 0): by stamp [ns], the tick waiting for one.
        self._lockstep_ns = int(round(self._params.value.lockstep_target_period_s * 1e9))
        self._ls_poses: dict = {}
        self._ls_twists: dict = {}
        self._ls_accels: dict = {}
        self._pending_js: JointState | None = None
        self._pending_wall = 0.0
        self._target_waits_expired = 0
        self._last_event = None
        if self._lockstep_ns:
            self.create_timer(0.02, self._check_pending, clock=steady)
        p = self._params.value
        self.get_logger().info(f'arm_controller: variant {p.variant}, tool offset '
                               f'{p.tool_offset_m} m, frame {topics.ARM_BASE_FRAME}')

    def _on_params(self, params: ArmControllerParams) -> None:
        self._core.set_params(params)
        self.get_logger().info(f'parameters updated (variant {params.variant})')

    # ------------------------------------------------------------------ targets
    def _on_pose(self, msg: PoseStamped) -> None:
        self._pose = msg
        self._keep_lockstep_part(self._ls_poses, msg)

    def _on_twist(self, msg: TwistStamped) -> None:
        self._twists.append(msg)
        self._keep_lockstep_part(self._ls_twists, msg)

    def _on_accel(self, msg: AccelStamped) -> None:
        self._accels.append(msg)
        self._keep_lockstep_part(self._ls_accels, msg)

    def _keep_lockstep_part(self, by_stamp: dict, msg) -> None:
        """Lockstep: file one part (pose, twist or accel) of a target by its stamp and retry the
        joint state waiting for a complete target."""
        if self._lockstep_ns:
            by_stamp[_stamp_ns(msg.header.stamp)] = msg
            self._trim(by_stamp)
            self._try_pending()

    @staticmethod
    def _trim(d: dict) -> None:
        while len(d) > _LOCKSTEP_KEEP:
            del d[next(iter(d))]                  # oldest inserted first

    def _target_for(self, key, pose, twists, accels):
        """TaskTarget of these messages, rebuilt only when ``key`` changes."""
        if key != self._target_key:
            target = target_from_messages(pose, twists, accels)
            if pose.header.frame_id not in ('', topics.ARM_BASE_FRAME):
                target.p = np.full(3, np.nan)    # wrong frame: treated as an invalid target
            self._target, self._target_key = target, key
        return self._target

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
        best = None
        for s in self._ls_poses:
            if required <= s < t_ns and s in self._ls_twists and s in self._ls_accels and \
                    (best is None or s > best):
                best = s
        if best is not None:
            m = self._ls_poses[best]
            return True, self._target_for(('ls', best), m, (self._ls_twists[best],),
                                          (self._ls_accels[best],))
        if not expired:
            return False, None
        self._target_waits_expired += 1
        older = [s for s in self._ls_poses if s < t_ns]
        if not older:
            return True, None
        s = max(older)
        m = self._ls_poses[s]
        tw = (self._ls_twists[s],) if s in self._ls_twists else ()
        ac = (self._ls_accels[s],) if s in self._ls_accels else ()
        return True, self._target_for(('ls', s), m, tw, ac)

    def _try_pending(self, expired: bool = False) -> None:
        msg = self._pending_js
        if msg is None:
            return
        ready, target = self._lockstep_target(_stamp_ns(msg.header.stamp), expired)
        if ready:
            self._pending_js = None
            self._process(msg, target)

    def _check_pending(self) -> None:
        """Timer: a tick waiting longer than lockstep_target_wait_s (wall) goes on without."""
        if self._pending_js is not None and \
                time.monotonic() - self._pending_wall > self._params.value.lockstep_target_wait_s:
            self._try_pending(expired=True)

    # ------------------------------------------------------------------ joint states
    def _on_joint_states(self, msg: JointState) -> None:
        self._last_js_wall = time.monotonic()
        if self._lockstep_ns:
            if self._pending_js is not None:      # its target never came: go on without it
                self._try_pending(expired=True)
            self._pending_js, self._pending_wall = msg, self._last_js_wall
            self._try_pending()
            return
        target = None
        if self._pose is not None:               # realtime: the latest target as it came
            key = (id(self._pose), id(self._twists[-1]) if self._twists else 0,
                   id(self._accels[-1]) if self._accels else 0)
            target = self._target_for(key, self._pose, self._twists, self._accels)
        self._process(msg, target)

    def _process(self, msg: JointState, target) -> None:
        self._timer.start()
        p = self._params.value
        t = stamp_to_s(msg.header.stamp)
        names = tuple(msg.name)
        if names != self._index_names:
            self._index = joint_index_map(names)
            self._index_names = names
        idx = self._index
        if idx is None or len(msg.position) != len(names) or len(msg.velocity) != len(names):
            q = dq = np.full(6, np.nan)
        else:
            pos, vel = msg.position, msg.velocity
            q = np.array([pos[i] for i in idx])
            dq = np.array([vel[i] for i in idx])
        fresh = target is None or (t - target.stamp_s) <= p.target_timeout_s
        tau = self._core.tick(t, q, dq, target, fresh)
        self._cmd.data = tau.tolist()
        self._cmd_pub.publish(self._cmd)
        dt = self._timer.stop()
        core_status = self._core.status
        self._status = _STATUS_MAP[core_status]
        if core_status is ControllerStatus.INVALID_STATE:
            self._bad_joint_states += 1
        elif core_status is ControllerStatus.INVALID_TARGET:
            self._bad_targets += 1
        elif core_status is ControllerStatus.SATURATED:
            self._saturated += 1
        self._ticks += 1
        st = self._core.state
        # Decimated, but every tick where a switching variable, the region or the status
        # changes is published, so switch times and the gammas at each switch stay exact.
        ev = (st[_I_M7], st[_I_M8], st[_I_REGION], st[_I_STATUS])
        if self._ticks % p.state_publish_every == 0 or ev != self._last_event:
            self._last_event = ev
            st[-1] = dt * 1e6
            self._state_pub.publish(st, stamp=msg.header.stamp)
        if self._diag.due():
            self._publish_diagnostics()

    def _watchdog(self) -> None:
        p = self._params.value
        if self._last_js_wall is not None and \
                time.monotonic() - self._last_js_wall > max(p.joint_state_timeout_s, 0.5):
            # No command is sent here: in lockstep an unsolicited command would be taken as the
            # reply to the next step. The bridge holds the arm itself when commands stop.
            self._status = NodeStatus.JOINT_STATES_STALE
            self._publish_diagnostics(force=True)

    def _publish_diagnostics(self, force: bool = False) -> None:
        s = dict(zip(STATE_CHANNELS, self._core.state))
        age = (time.monotonic() - self._last_js_wall) if self._last_js_wall else math.inf
        self._diag.publish(self._status, {
            'variant': self._params.value.variant,
            'region': int(s['region']), 'm7': s['m7'], 'm8': s['m8'],
            'gamma_b': s['gamma_b'], 'gamma_i': s['gamma_i'], 'gamma_w': s['gamma_w'],
            'switches': self._core.switch_count,
            'tick_p50_us': self._timer.percentile_us(50), 'tick_p99_us': self._timer.percentile_us(99),
            'tick_max_us': self._timer.max_s * 1e6, 'joint_states_age_s': age,
            'ticks': self._ticks, 'bad_joint_states': self._bad_joint_states,
            'bad_targets': self._bad_targets, 'saturated_ticks': self._saturated,
            'target_waits_expired': self._target_waits_expired,
        }, force=force)


main = main_for(ArmControllerNode)
