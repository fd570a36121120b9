"""The ``coordinator`` node (Fig. 5.2): the EE tasks, the motion reference s and the base references.

Ticks on /joint_states (a target on the first joint state of each period of
``publish_every_n`` steps, step index round(stamp / ``joint_state_period_s``): in lockstep, where
every joint state arrives, the steps that are multiples of n, the ones the bridge's ``ee_target``
input waits for; in realtime, where the keep-last-1 reader may skip some, the first one seen in
each period; never on a wall timer, except with ``joint_states_poll_period_s`` > 0, realtime
only, where a steady timer of that period takes the newest sample from a polled reader):
samples the path task at the joint state's
stamp and publishes /ee_target (geometry_msgs/PoseStamped, frame ``arm_base``), /ee_target/twist
(TwistStamped) and /ee_target/accel (AccelStamped) with that stamp, plus /coordinator/state
(named vector: progress, done, desired x, y, z). The task starts at the first joint state: with
``approach_from_measured`` it first moves from the measured EE pose to the path start.

World tasks (``task`` = ``goals`` or ``teleop``, Ch. 5): ticks on the same /joint_states steps;
each tick takes the measured q, q̇ of that joint state, the /odom stamped at or before it (in
lockstep, ``lockstep_odom_period_s`` > 0, the one of the last multiple of the /odom period, waited
for) and, for teleop, the /joy of the same rule (``lockstep_joy_period_s``), so the target of step
k uses the state of step k and the run is deterministic. :class:`UnifiedCoordinator` gives the EE
reference (published in ``odom`` on /ee_target, /ee_target/twist, /ee_target/accel), the base
target (5.6) of §5.3.2 (/base_target PoseStamped and /base_target/twist TwistStamped, ``odom``),
/motion_reference (Vector3Stamped x = s, y = ṡ, z = s̈) and /coordinator/state
(:data:`WORLD_STATE_CHANNELS`). Without a valid /odom newer than ``odom_timeout_s`` nothing is
published (the controllers hold on their stale targets) and the status says so. In lockstep the
world tasks read /joint_states through a :class:`~mm_common.ros.polled.PolledSubscription` (the
executor is not woken 1000 times a second for the 100 due samples): each /odom of a due step
takes the newest joint state, and a 0.5 ms wall timer, running only until that step's joint
state has arrived, takes it if it came after the /odom. The bridge publishes the next joint
state only after this node's /ee_target of the due step, so no due sample is skipped.

E-stop (world tasks; :class:`mm_common.ros.estop.Estop`, docs/fault_handling.md): while engaged
s is frozen and every due step gets the held output (the EE target of the engagement with zero
twist, the base target at rest at the measured base pose), so a lockstep bridge does not stall;
after /estop false and ``/coordinator/rearm`` the task goes on from the measured state, its
speed ramping up from rest (:func:`resume_speed_scale`).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import time

from geometry_msgs.msg import AccelStamped, PoseStamped, TwistStamped, Vector3Stamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState, Joy

from mm_common import topics
from mm_common.frames import matrix_from_quat_xyzw, quat_xyzw_from_matrix
from mm_common.puma560 import Puma560
from mm_common.ros.cdr import CdrError, JointStateParser, header_stamp_ns
from mm_common.ros.conversions import ns_to_stamp, quat_to_yaw, stamp_to_ns
from mm_common.ros.diagnostics import DiagnosticsPublisher, NamedStatePublisher, Status
from mm_common.ros.estop import Estop
from mm_common.ros.input_health import InputHealth
from mm_common.ros import validation as V
from mm_common.ros.stamp_epochs import StampEpochs
from mm_common.ros.node_main import main_for
from mm_common.ros.params import ParameterSnapshot
from mm_common.ros.polled import PolledSubscription

from .motion_reference import MotionReferenceParams
from .params import WORLD_TASKS, CoordinatorParams
from .path_task import PathTask, line_task, rpy_to_matrix
from .teleop import JoyInput, TeleopParams, joy_problem
from .unified_coordinator import UnifiedCoordinator, measured_tool_pose
from .world_tasks import GoalSequenceTask, TeleopTask, flat_goals, resume_task_goals

STATE_CHANNELS = ('elapsed_s', 'done', 'pd_x', 'pd_y', 'pd_z', 'vd_norm')
#: /coordinator/state of the world tasks.
WORLD_STATE_CHANNELS = ('s', 'ds', 'dds', 'r', 'r_case', 'gamma_b', 'gamma_i', 'gamma_w',
                        'manipulability_ratio', 'goal', 'done', 'sigma', 'p_x', 'p_y', 'p_z',
                        'pd_x', 'pd_y', 'pd_z', 'xb_d', 'yb_d', 'thb_d', 'input_waits_expired')
_KEEP = 16          # /odom and /joy samples kept by stamp


def _stamp_s(stamp_ns: int) -> float:
    """Seconds of a stamp, computed as sec + 1e-9 nanosec (as :func:`stamp_to_s` of its
    message): the same floating-point value the task is sampled at in every run."""
    sec, nsec = divmod(stamp_ns, 1_000_000_000)
    return sec + 1e-9 * nsec


class CoordStatus(Status):
    IDLE = ('OK', 'no task')
    WAITING = ('WARN', 'waiting for the first /joint_states')
    RUNNING = ('OK', 'publishing the EE path')
    DONE = ('OK', 'path complete: holding the end pose')
    BAD_JOINT_STATE = ('ERROR', 'first /joint_states not usable: task not started')
    WAITING_FOR_ODOM = ('WARN', 'no valid /odom (or older than odom_timeout_s): no target')
    COORDINATING = ('OK', 'world task: publishing EE and base references')
    ESTOP = ('WARN', 'emergency stop: s frozen, the held target published (until /estop false '
             'and /coordinator/rearm)')


def joint_state_needs_check(stamp_ns: int, last_valid_ns: int, period: int,
                            last_period: int) -> bool:
    """Whether a /joint_states sample can change the node's state, so it must pass the input
    checks (:func:`mm_common.ros.validation.joint_state_problem`) first: it is due (the first of
    a new target period, ``period`` > ``last_period``) or stamped before the last valid sample
    (a jump back of the clock, if it is valid). Any other sample is skipped unread.

    Only a checked sample moves the period or starts a new epoch: a malformed sample of another
    publisher (the fault injector stamps its messages with the sim time it has seen, a few steps
    behind the bridge) is rejected, not taken for a reset of the sim clock.
    """
    return period > last_period or stamp_ns < last_valid_ns


def resume_speed_scale(ds: float, elapsed_s: float, accel: float) -> float:
    """The scale in [0, 1] of the reference's ṡ_d (and twist) ``elapsed_s`` after a re-arm.

    The robot is at rest after an e-stop, but the speed law (2.3)-(2.4) gives ṡ_d as a function
    of the progress σ, so mid-segment it asks for the cruise speed at once. After a re-arm the
    reference starts from rest instead: ṡ_d ≤ a τ (the acceleration phase of (2.3), τ the time
    since the re-arm), i.e. the scale min(1, a τ / ṡ_d).
    """
    if ds <= 0.0:
        return 1.0
    return min(1.0, max(0.0, accel * max(elapsed_s, 0.0)) / ds)


def build_task(p: CoordinatorParams, measured_pose=None) -> PathTask:
    """The PathTask the parameters describe (optionally starting at ``measured_pose`` (p, R))."""
    if len(p.orientation_quat_xyzw) == 4:
        R = matrix_from_quat_xyzw(p.orientation_quat_xyzw)
    else:
        R = rpy_to_matrix(*p.orientation_rpy_rad)
    start = np.array(p.start_xyz_m)
    end = np.array(p.end_xyz_m)
    if p.task == 'line':
        return line_task(start, end, R, p.speed_mps, p.accel_mps2, p.start_delay_s,
                         approach_from=measured_pose if p.approach_from_measured else None,
                         approach_speed_mps=p.approach_speed_mps)
    pts = [start] + [np.array(p.waypoints_xyz_m[i:i + 3])
                     for i in range(0, len(p.waypoints_xyz_m), 3)] + [end]
    poses = [(x, R) for x in pts]
    if p.approach_from_measured and measured_pose is not None:
        poses.insert(0, measured_pose)
    return PathTask(poses, p.speed_mps, p.accel_mps2, p.start_delay_s)


class CoordinatorNode(Node):
    """Publishes the EE path task, one target per /joint_states."""

    def __init__(self, **kwargs):
        super().__init__('coordinator', **kwargs)
        self._params = ParameterSnapshot(self, CoordinatorParams)
        p = self._params.value
        qos = topics.writer_qos()
        self._pose_pub = self.create_publisher(PoseStamped, topics.EE_TARGET, qos)
        self._twist_pub = self.create_publisher(TwistStamped, topics.EE_TARGET_TWIST, qos)
        self._accel_pub = self.create_publisher(AccelStamped, topics.EE_TARGET_ACCEL, qos)
        self._state_pub = NamedStatePublisher(self, '~/state', STATE_CHANNELS)
        self._diag = DiagnosticsPublisher(self, rate_hz=2.0)
        self._arm = Puma560.create(p.tool_offset_m)
        self._task: PathTask | None = None
        self._t0: float | None = None
        self._count = 0
        self._last_period = -1
        self._status = CoordStatus.IDLE if p.task == 'none' else CoordStatus.WAITING
        self._pose = PoseStamped()
        self._pose.header.frame_id = p.frame_id
        self._twist = TwistStamped()
        self._twist.header.frame_id = p.frame_id
        self._accel = AccelStamped()
        self._accel.header.frame_id = p.frame_id
        self._parser = JointStateParser()
        self._world = p.task in WORLD_TASKS
        # E-stop (docs/fault_handling.md): while engaged s is frozen (the held target is
        # published on the due steps, so a lockstep bridge does not stall); after the re-arm the
        # task goes on from the measured state.
        self._estop = Estop(self)
        self._held = None          # the output held while the e-stop is engaged
        self._held_since_s: float | None = None
        self._resumed_s: float | None = None
        # The sim clock jumping back (a bridge reset): the task starts over (_new_epoch).
        self._epochs = StampEpochs()
        # Rejected inputs by reason (rejected.<input>.<reason>, logged once per burst) and the
        # stale world inputs (docs/fault_handling.md).
        self._health = InputHealth(self.get_logger())
        self._health.add('joint_states', topics.JOINT_STATES)
        self._js_valid_ns = -1     # stamp of the newest /joint_states that passed the checks
        self._js_reader: PolledSubscription | None = None
        if self._world and p.lockstep_odom_period_s > 0.0:
            # Lockstep world task: the joint state of a due step is taken when that step's
            # /odom arrives (both are published by the bridge in the same step, which then
            # waits for this node's /ee_target), so the executor never wakes for the 1 kHz
            # stream (module docstring). Keep-last LOCKSTEP_CONTROL_DEPTH, every sample read in
            # order: another publisher's sample right after the bridge's cannot displace it.
            self._js_reader = PolledSubscription(self, JointState, topics.JOINT_STATES,
                                                 topics.control_qos(lockstep=True), raw=True)
        elif not self._world and p.joint_states_poll_period_s > 0.0:
            # Realtime path task: the newest joint state at the node's own (steady) rate.
            self._js_reader = PolledSubscription(self, JointState, topics.JOINT_STATES,
                                                 topics.control_qos(), raw=True)
            self.create_timer(p.joint_states_poll_period_s, self._poll_newest_joint_state,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))
        else:
            # Raw: only the stamp of each 1 kHz sample is read; the due ones are parsed and
            # checked in full (joint_state_needs_check). A path task here is event-driven on
            # the exact due steps (lockstep): keep-last LOCKSTEP_CONTROL_DEPTH, so a sample of
            # another publisher right after the bridge's due one cannot displace it; a realtime
            # world task keeps the newest only.
            self.create_subscription(JointState, topics.JOINT_STATES, self._on_joint_states,
                                     topics.control_qos(lockstep=not self._world), raw=True)
        if self._world:
            self._init_world(p)

    # ------------------------------------------------------------------ world tasks (Ch. 5)
    def _init_world(self, p: CoordinatorParams) -> None:
        qos = topics.writer_qos()
        for m in (self._pose, self._twist, self._accel):
            m.header.frame_id = topics.WORLD_FRAME
        self._base_pub = self.create_publisher(PoseStamped, topics.BASE_TARGET, qos)
        self._base_twist_pub = self.create_publisher(TwistStamped, topics.BASE_TARGET_TWIST, qos)
        self._ref_pub = self.create_publisher(Vector3Stamped, topics.MOTION_REFERENCE, qos)
        self._state_pub = NamedStatePublisher(self, '~/state', WORLD_STATE_CHANNELS)
        self._base_msg = PoseStamped()
        self._base_msg.header.frame_id = topics.WORLD_FRAME
        self._base_tw = TwistStamped()
        self._base_tw.header.frame_id = topics.WORLD_FRAME
        self._ref = Vector3Stamped()
        self._ref.header.frame_id = topics.WORLD_FRAME
        self._odoms: dict[int, tuple] = {}
        self._joys: dict[int, JoyInput] = {}
        self._health.add('odom', topics.ODOM, 'no target published (the controllers hold)')
        self._teleop: TeleopParams | None = p.teleop() if p.task == 'teleop' else None
        if self._teleop is not None:
            self._health.add('joy', topics.JOY, 'the last valid /joy until joy_timeout_s, then '
                             'the target comes to rest')
        self._core: UnifiedCoordinator | None = None
        self._goal_offset = 0        # goals skipped at the start (resume_goal_index)
        self._last_out = None
        self._pending = None
        self._pending_wall = 0.0
        self._waits_expired = 0
        self._odom_ns = int(round(p.lockstep_odom_period_s * 1e9))
        self._joy_ns = int(round(p.lockstep_joy_period_s * 1e9)) if p.task == 'teleop' else 0
        self.create_subscription(Odometry, topics.ODOM, self._on_odom, qos)
        if p.task == 'teleop':
            self.create_subscription(Joy, topics.JOY, self._on_joy, qos)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if self._odom_ns or self._joy_ns:
            self.create_timer(0.02, self._check_pending, clock=steady)
        self._due_ns = -1        # stamp of the newest /odom: its joint state is due
        self._js_stamp_ns = -1   # stamp of the newest joint state taken
        if self._js_reader is not None:
            # runs only while a due joint state has not arrived yet (cancelled otherwise)
            self._js_retry = self.create_timer(0.0005, self._poll_joint_states, clock=steady)
            self._js_retry.cancel()

    def _new_epoch(self, name: str, stamp_ns: int) -> bool:
        """A sample of ``name`` stamped ``stamp_ns``: when it is older than the last one of that
        input (the sim clock jumped back, a bridge reset), the old timeline's state goes (the
        task and its s, the stamped /odom and /joy, a pending tick, an e-stop hold) and the
        task starts over from the measured state of the next due joint state, as at start-up."""
        if not self._epochs.observe(name, stamp_ns):
            return False
        self._last_period = -1
        self._js_valid_ns = -1
        self._task, self._t0 = None, None
        self._held, self._held_since_s, self._resumed_s = None, None, None
        if self._world:
            self._core, self._last_out, self._pending = None, None, None
            self._odoms.clear()
            self._joys.clear()
            self._due_ns, self._js_stamp_ns = -1, -1
        self.get_logger().warning(
            f'clock jumped back {self._epochs.last_jump_ns / 1e9:.3f} s ({name} stamped '
            f'{stamp_ns / 1e9:.3f} s): the task starts over from the measured state')
        return True

    def _health_values(self) -> dict:
        """The InputHealth values for /diagnostics without a stale flag of /joint_states: the
        node ticks on them (no state, no tick), so it has no timeout of its own for them."""
        return {k: v for k, v in self._health.diagnostics().items()
                if not k.endswith('.joint_states') or k.startswith('rejected.')}

    @staticmethod
    def _keep(d: dict, key: int, value) -> None:
        d[key] = value
        while len(d) > _KEEP:
            del d[next(iter(d))]

    def _on_odom(self, msg: Odometry) -> None:
        po, o, tw = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
        bad = V.odometry_problem(msg, topics.WORLD_FRAME)
        if bad is not None:
            # not stored, no epoch, no due step: another publisher's bad sample changes nothing
            self._health.rejected('odom', bad)
            return
        yaw = quat_to_yaw(o)
        c, s_ = math.cos(yaw), math.sin(yaw)
        vx, vy = tw.linear.x, tw.linear.y
        pose = np.array([po.x, po.y, yaw])
        world_twist = np.array([c * vx - s_ * vy, s_ * vx + c * vy, tw.angular.z])
        t_ns = stamp_to_ns(msg.header.stamp)
        self._new_epoch('odom', t_ns)
        self._keep(self._odoms, t_ns, (pose, world_twist))
        if self._js_reader is not None:
            self._due_ns = max(self._due_ns, t_ns)
            self._poll_joint_states()
        self._try_pending()

    def _poll_joint_states(self) -> None:
        """Lockstep world task: take the waiting joint states and use the newest valid one
        (the ones after it are rejected and counted, the older ones dropped unread, as a
        keep-last-1 reader would: among them the old timeline's after a reset); until a valid
        one stamped at or after the newest /odom is there, poll again every 0.5 ms (wall)."""
        for data in reversed(self._js_reader.take_all(topics.LOCKSTEP_CONTROL_DEPTH)):
            valid = self._valid_joint_state(data)
            if valid is not None:
                self._accept_joint_state(valid[0])
                self._world_js_tick(*valid)
                self._js_stamp_ns = max(self._js_stamp_ns, valid[0])
                break
        if self._js_stamp_ns >= self._due_ns:
            self._js_retry.cancel()
        elif self._js_retry.is_canceled():
            self._js_retry.reset()

    def _on_joy(self, msg: Joy) -> None:
        bad = joy_problem(msg.axes, msg.buttons, self._teleop)
        if bad is not None:
            # not stored, no epoch: the tick goes on with the last valid /joy until it is stale
            self._health.rejected('joy', bad, f'{len(msg.axes)} axes, {len(msg.buttons)} buttons')
            return
        t_ns = stamp_to_ns(msg.header.stamp)
        self._new_epoch('joy', t_ns)
        self._keep(self._joys, t_ns, JoyInput(t_ns / 1e9, list(msg.axes), list(msg.buttons)))
        self._try_pending()

    @staticmethod
    def _newest(d: dict, t_ns: int, period_ns: int, expired: bool):
        """(ready, key): the newest key <= t_ns; in lockstep (period > 0) it must be at least
        the last multiple of the period at or before t_ns, else not ready (unless expired)."""
        keys = [k for k in d if k <= t_ns]
        best = max(keys) if keys else None
        if period_ns and not expired and (best is None or best < (t_ns // period_ns) * period_ns):
            return False, None
        return True, best

    def _try_pending(self, expired: bool = False) -> None:
        if self._pending is None:
            return
        msg = self._pending
        ok_o, ko = self._newest(self._odoms, msg.stamp_ns, self._odom_ns, expired)
        ok_j, kj = self._newest(self._joys, msg.stamp_ns, self._joy_ns, expired)
        if not (ok_o and ok_j):
            return
        self._pending = None
        if expired:
            self._waits_expired += 1
        self._world_tick(msg, None if ko is None else (ko, *self._odoms[ko]),
                         None if kj is None else self._joys[kj])

    def _check_pending(self) -> None:
        if self._pending is not None and \
                time.monotonic() - self._pending_wall > self._params.value.lockstep_input_wait_s:
            self._try_pending(expired=True)

    def _js_period(self, stamp_ns: int) -> int:
        p = self._params.value
        return round(_stamp_s(stamp_ns) / p.joint_state_period_s) // p.publish_every_n

    def _checked_joint_state(self, data):
        """(stamp_ns, the parsed sample or None) of a serialized /joint_states sample. The
        sample is parsed and checked when it can change the node's state
        (:func:`joint_state_needs_check`); a rejected one is counted
        (``rejected.joint_states.<reason>``) and given as (None, None), a skipped one as
        (stamp_ns, None). A valid sample is noted for the clock-jump detection, which may
        reset the task (:meth:`_new_epoch`)."""
        try:
            stamp_ns = header_stamp_ns(data)
        except CdrError:
            self._health.rejected('joint_states', 'unreadable')
            return None, None
        if not joint_state_needs_check(
                stamp_ns, self._js_valid_ns, self._js_period(stamp_ns), self._last_period):
            return stamp_ns, None
        valid = self._valid_joint_state(data)
        if valid is None:
            return None, None
        self._accept_joint_state(stamp_ns)
        return valid

    def _valid_joint_state(self, data):
        """(stamp_ns, the parsed sample) of a serialized /joint_states sample that passes the
        input checks, else None (counted as ``rejected.joint_states.<reason>``)."""
        try:
            stamp_ns = header_stamp_ns(data)
            msg = self._parser.parse(data)
        except CdrError:
            self._health.rejected('joint_states', 'unreadable')
            return None
        bad = V.joint_state_problem(msg.name, msg.position, msg.velocity,
                                    topics.ARM_JOINT_NAMES)
        if bad is not None:
            self._health.rejected('joint_states', bad)
            return None
        return stamp_ns, msg

    def _accept_joint_state(self, stamp_ns: int) -> None:
        """A valid sample: noted for the clock-jump detection (which may reset the task)."""
        self._new_epoch('joint_states', stamp_ns)
        self._js_valid_ns = stamp_ns

    def _world_js(self, data) -> None:
        """A /joint_states sample of a realtime world task (the subscription)."""
        stamp_ns, msg = self._checked_joint_state(data)
        if msg is not None:
            self._world_js_tick(stamp_ns, msg)

    def _world_js_tick(self, stamp_ns: int, msg) -> None:
        """A valid joint state of a world task: the pending tick of its period (if new)."""
        period = self._js_period(stamp_ns)
        if period <= self._last_period:
            return
        self._last_period = period
        if self._pending is not None:
            self._try_pending(expired=True)
        self._pending, self._pending_wall = msg, time.monotonic()
        self._try_pending()

    def _joint_arrays(self, msg):
        names = list(msg.name)
        try:
            idx = [names.index(n) for n in topics.ARM_JOINT_NAMES]
            q = np.array([msg.position[i] for i in idx])
            dq = np.array([msg.velocity[i] for i in idx])
        except (ValueError, IndexError):
            return None, None
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(dq))):
            return None, None
        return q, dq

    def _make_core(self, t: float, q, base_pose) -> UnifiedCoordinator:
        p = self._params.value
        ee, R_meas = measured_tool_pose(self._arm, q, base_pose)
        if p.task == 'goals':
            R = rpy_to_matrix(*p.orientation_rpy_rad)
            # started again in the middle of the task (a restart): on the segment the measured
            # tool point is on, at its progress there (the non-time property)
            goals, self._goal_offset = resume_task_goals(ee, flat_goals(p.goals_xyz_m),
                                                         p.reference_law)
            mrp = MotionReferenceParams(p.speed_mps, p.accel_mps2, p.arrive_tol_m, True)
            task = GoalSequenceTask(goals, R, mrp, p.goal_dwell_s, p.base_lookahead_m,
                                    p.reference_law, t)
            first = (f', from goal {self._goal_offset + 1} (the measured tool point is on the '
                     f'segment from goal {self._goal_offset})' if self._goal_offset else '')
            self.get_logger().info(f'goals task: {len(goals) - 1} goal(s){first}, '
                                   f'{task.ref.total_length:.2f} m, law {p.reference_law}')
        else:
            task = TeleopTask(p.teleop(), ee, R_meas, t, p.teleop_speed_law(), p.reference_law)
            self.get_logger().info(f'teleop task from {np.round(ee, 3).tolist()}, frame '
                                   f'{p.teleop_frame}, law {p.reference_law}')
        return UnifiedCoordinator(task, p.coordination(), self._arm, p.use_base)

    def _world_tick(self, msg, odom, joy) -> None:
        p = self._params.value
        stamp_ns = msg.stamp_ns
        t = _stamp_s(stamp_ns)
        q, dq = self._joint_arrays(msg)
        if q is None:
            self._status = CoordStatus.BAD_JOINT_STATE
            self._diag.publish(self._status, self._health_values()) \
                if self._diag.due() else None
            return
        if self._teleop is not None:
            self._health.set_stale('joy', joy is None or
                                   t - joy.stamp_s > self._teleop.joy_timeout_s)
        if self._health.set_stale('odom', odom is None or
                                  (stamp_ns - odom[0]) / 1e9 > p.odom_timeout_s or
                                  not (np.all(np.isfinite(odom[1])) and
                                       np.all(np.isfinite(odom[2])))):
            self._status = CoordStatus.WAITING_FOR_ODOM
            if self._diag.due():
                self._diag.publish(self._status, {'input_waits_expired': self._waits_expired,
                                                  **self._health_values()})
            return
        _, pose, twist = odom
        base_pose = pose + twist * ((stamp_ns - odom[0]) / 1e9)
        if self._core is None:
            self._core = self._make_core(t, q, base_pose)
            self._t0 = t
        if self._estop.engaged:
            if self._held is None:
                self._held_since_s = t
                last = self._last_out if self._last_out is not None else \
                    self._core.tick(t, q, dq, base_pose, joy)
                z = np.zeros(6)
                self._held = dataclasses.replace(
                    last, task=dataclasses.replace(last.task, twist=z, accel=z, ds=0.0, dds=0.0))
            # the base target at rest at the measured pose
            held = dataclasses.replace(self._held, base_pose=np.asarray(base_pose, float).copy(),
                                       base_twist=np.zeros(3))
            self._publish_world(stamp_ns, held, CoordStatus.ESTOP)
            return
        if self._held is not None:
            self._resume_after_estop(t)
        out = self._core.tick(t, q, dq, base_pose, joy)
        if self._resumed_s is not None:
            k = resume_speed_scale(float(out.task.ds), t - self._resumed_s, p.accel_mps2)
            if k >= 1.0:
                self._resumed_s = None
            else:
                smp = out.task
                # ramping: ṡ_d = a τ, s̈_d = a along the reference's direction of motion
                direction = smp.twist[:3] / float(smp.ds)
                accel = np.concatenate([direction * p.accel_mps2, np.zeros(3)])
                out = dataclasses.replace(
                    out, task=dataclasses.replace(smp, twist=smp.twist * k, ds=smp.ds * k,
                                                  accel=accel, dds=p.accel_mps2),
                    base_twist=out.base_twist * k)
        self._last_out = out
        self._publish_world(stamp_ns, out)

    def _resume_after_estop(self, t: float) -> None:
        """After the re-arm: the task goes on from the measured state (the non-time law projects
        the measured tool point; a time-based law's clock skips the stopped time), its speed
        ramping up from rest (:func:`resume_speed_scale`)."""
        stopped = t - self._held_since_s if self._held_since_s is not None else 0.0
        task = self._core.task if self._core is not None else None
        if task is not None and getattr(task, 'law', '') == 'time_based' and hasattr(task, 't0'):
            task.t0 += stopped
        self._held, self._held_since_s = None, None
        self._resumed_s = t
        self.get_logger().info(f'e-stop released after {stopped:.3f} s: resuming from the '
                               'measured state')

    def _publish_world(self, stamp_ns: int, out, status=None) -> None:
        stamp = ns_to_stamp(stamp_ns)
        smp = out.task
        bm = self._base_msg
        bm.header.stamp = stamp
        xb, yb, th = (float(v) for v in out.base_pose)
        bm.pose.position.x, bm.pose.position.y = xb, yb
        bm.pose.orientation.z, bm.pose.orientation.w = math.sin(th / 2), math.cos(th / 2)
        bt = self._base_tw
        bt.header.stamp = stamp
        bt.twist.linear.x, bt.twist.linear.y, bt.twist.angular.z = (float(v)
                                                                     for v in out.base_twist)
        ref = self._ref
        ref.header.stamp = stamp
        ref.vector.x, ref.vector.y, ref.vector.z = float(smp.s), float(smp.ds), float(smp.dds)
        # base target and references first, /ee_target last: the bridge waits for /ee_target
        self._base_twist_pub.publish(bt)
        self._base_pub.publish(bm)
        self._ref_pub.publish(ref)
        self._publish_targets(stamp, smp)
        g = out.gammas
        goal = smp.goal + self._goal_offset if smp.goal >= 0 else smp.goal   # in goals_xyz_m
        self._state_pub.publish([smp.s, smp.ds, smp.dds, out.r, float(int(out.case)), g[0], g[1],
                                 g[2], out.ratio, float(goal), float(smp.done), smp.sigma,
                                 *out.ee, *smp.p, xb, yb, th, float(self._waits_expired)],
                                stamp=stamp)
        self._count += 1
        self._status = status or CoordStatus.COORDINATING
        if self._diag.due():
            self._diag.publish(self._status, {'s': smp.s, 'r': out.r, 'case': out.case.name,
                                              'manipulability_ratio': out.ratio,
                                              'input_waits_expired': self._waits_expired,
                                              **self._estop.diagnostics(),
                                              **self._epochs.diagnostics(),
                                              **self._health_values()})

    def _publish_targets(self, stamp, smp) -> None:
        """/ee_target/twist, /ee_target/accel, then /ee_target (the one the lockstep bridge
        waits for) with ``stamp``, from a sample with p (3,), R (3, 3), twist (6,), accel (6,)
        (a :class:`PathTask` sample or a world task's :class:`TaskSample`)."""
        pm = self._pose
        pm.header.stamp = stamp
        pm.pose.position.x, pm.pose.position.y, pm.pose.position.z = (float(v) for v in smp.p)
        qx, qy, qz, qw = quat_xyzw_from_matrix(smp.R)
        o = pm.pose.orientation
        o.x, o.y, o.z, o.w = float(qx), float(qy), float(qz), float(qw)
        tw = self._twist
        tw.header.stamp = stamp
        (tw.twist.linear.x, tw.twist.linear.y, tw.twist.linear.z, tw.twist.angular.x,
         tw.twist.angular.y, tw.twist.angular.z) = (float(v) for v in smp.twist)
        ac = self._accel
        ac.header.stamp = stamp
        (ac.accel.linear.x, ac.accel.linear.y, ac.accel.linear.z, ac.accel.angular.x,
         ac.accel.angular.y, ac.accel.angular.z) = (float(v) for v in smp.accel)
        self._twist_pub.publish(tw)
        self._accel_pub.publish(ac)
        self._pose_pub.publish(pm)

    def destroy_node(self):
        if self._js_reader is not None:
            self._js_reader.destroy()
        return super().destroy_node()

    # ------------------------------------------------------------------ path tasks (Ch. 4)
    def _start(self, msg) -> None:
        """The path task from the measured pose of ``msg``, a checked joint state."""
        p = self._params.value
        names = list(msg.name)
        q = np.array([msg.position[names.index(n)] for n in topics.ARM_JOINT_NAMES])
        M = self._arm.frame_pose(q, 'tool')
        self._task = build_task(p, (M.translation.copy(), M.rotation.copy()))
        self._t0 = _stamp_s(msg.stamp_ns)
        self.get_logger().info(f'EE task {p.task}: {len(self._task.segments)} segment(s), '
                               f'{self._task.duration:.2f} s')

    def _poll_newest_joint_state(self) -> None:
        """Realtime path task (``joint_states_poll_period_s`` > 0): tick on the newest sample."""
        data = self._js_reader.take_newest()
        if data is not None:
            self._on_joint_states(data)

    def _on_joint_states(self, data) -> None:
        """A serialized /joint_states sample (the raw subscription)."""
        if self._params.value.task == 'none':
            return
        if self._world:
            self._world_js(data)
            return
        stamp_ns, msg = self._checked_joint_state(data)
        if msg is None:
            if stamp_ns is None and self._task is None:
                self._status = CoordStatus.BAD_JOINT_STATE
                if self._diag.due():
                    self._diag.publish(self._status, self._health_values())
            return
        # By stamp, not by count: the same steps in every run (and the steps the lockstep bridge
        # waits for with its ee_target input), whichever joint states this node happened to see.
        period = self._js_period(stamp_ns)
        if period <= self._last_period:
            return
        if self._task is None:
            self._start(msg)
        self._last_period = period
        t = _stamp_s(stamp_ns)
        self._count += 1
        s = self._task.sample(t - self._t0)
        stamp = ns_to_stamp(stamp_ns)
        self._publish_targets(stamp, s)
        self._status = CoordStatus.DONE if s.done else CoordStatus.RUNNING
        self._state_pub.publish([t - self._t0, 1.0 if s.done else 0.0, s.p[0], s.p[1], s.p[2],
                                 float(np.linalg.norm(s.twist[:3]))], stamp=stamp)
        if self._diag.due():
            self._diag.publish(self._status, {'elapsed_s': t - self._t0,
                                              'task_duration_s': self._task.duration,
                                              **self._epochs.diagnostics(),
                                              **self._health_values()})


main = main_for(CoordinatorNode)
