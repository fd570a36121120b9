"""The ``coordinator`` node; for now the EE path task of the arm scenarios (Fig. 5.2's "task").

Ticks on /joint_states (a target on the first joint state of each period of
``publish_every_n`` steps, step index round(stamp / ``joint_state_period_s``): in lockstep, where
every joint state arrives, the steps that are multiples of n, the ones the bridge's ``ee_target``
input waits for; in realtime, where the keep-last-1 reader may skip some, the first one seen in
each period; never on a wall timer): samples the path task at the joint state's
stamp and publishes /ee_target (geometry_msgs/PoseStamped, frame ``arm_base``), /ee_target/twist
(TwistStamped) and /ee_target/accel (AccelStamped) with that stamp, plus /coordinator/state
(named vector: progress, done, desired x, y, z). The task starts at the first joint state: with
``approach_from_measured`` it first moves from the measured EE pose to the path start.
The event-based coordination of Ch. 5 (s from measured outputs, base references, teleop) will
replace the time law here; :class:`mm_coordinator.path_task.PathTask` stays the task model.
"""
from __future__ import annotations

import numpy as np
from geometry_msgs.msg import AccelStamped, PoseStamped, TwistStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState

from mm_common import topics
from mm_common.frames import matrix_from_quat_xyzw, quat_xyzw_from_matrix
from mm_common.puma560 import Puma560
from mm_common.ros.cdr import CdrError, JointStateParser, header_stamp_ns
from mm_common.ros.conversions import ns_to_stamp
from mm_common.ros.diagnostics import DiagnosticsPublisher, NamedStatePublisher, Status
from mm_common.ros.node_main import main_for
from mm_common.ros.params import ParameterSnapshot

from .params import CoordinatorParams
from .path_task import PathTask, line_task, rpy_to_matrix

STATE_CHANNELS = ('elapsed_s', 'done', 'pd_x', 'pd_y', 'pd_z', 'vd_norm')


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
        qos = topics.sensor_qos()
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
        # Raw: only the stamp of each 1 kHz sample is read; the due ones are parsed in full.
        self.create_subscription(JointState, topics.JOINT_STATES, self._on_joint_states,
                                 topics.control_qos(), raw=True)
        self._parser = JointStateParser()

    def _start(self, data) -> bool:
        p = self._params.value
        try:
            msg = self._parser.parse(data)
            names = list(msg.name)
            q = np.array([msg.position[names.index(n)] for n in topics.ARM_JOINT_NAMES])
        except (CdrError, ValueError, IndexError):
            return False
        if not np.all(np.isfinite(q)):
            return False
        M = self._arm.frame_pose(q, 'tool')
        self._task = build_task(p, (M.translation.copy(), M.rotation.copy()))
        self._t0 = _stamp_s(msg.stamp_ns)
        self.get_logger().info(f'EE task {p.task}: {len(self._task.segments)} segment(s), '
                               f'{self._task.duration:.2f} s')
        return True

    def _on_joint_states(self, data) -> None:
        """A serialized /joint_states sample (the raw subscription)."""
        if self._params.value.task == 'none':
            return
        if self._task is None and not self._start(data):
            self._status = CoordStatus.BAD_JOINT_STATE
            self._diag.publish(self._status, {})
            return
        p = self._params.value
        try:
            stamp_ns = header_stamp_ns(data)
        except CdrError:
            return
        t = _stamp_s(stamp_ns)
        # By stamp, not by count: the same steps in every run (and the steps the lockstep bridge
        # waits for with its ee_target input), whichever joint states this node happened to see.
        period = round(t / p.joint_state_period_s) // p.publish_every_n
        if period <= self._last_period:
            return
        self._last_period = period
        self._count += 1
        s = self._task.sample(t - self._t0)
        stamp = ns_to_stamp(stamp_ns)
        pm = self._pose
        pm.header.stamp = stamp
        pm.pose.position.x, pm.pose.position.y, pm.pose.position.z = (float(v) for v in s.p)
        qx, qy, qz, qw = quat_xyzw_from_matrix(s.R)
        o = pm.pose.orientation
        o.x, o.y, o.z, o.w = float(qx), float(qy), float(qz), float(qw)
        tw = self._twist
        tw.header.stamp = stamp
        (tw.twist.linear.x, tw.twist.linear.y, tw.twist.linear.z, tw.twist.angular.x,
         tw.twist.angular.y, tw.twist.angular.z) = (float(v) for v in s.twist)
        ac = self._accel
        ac.header.stamp = stamp
        (ac.accel.linear.x, ac.accel.linear.y, ac.accel.linear.z, ac.accel.angular.x,
         ac.accel.angular.y, ac.accel.angular.z) = (float(v) for v in s.accel)
        self._twist_pub.publish(tw)
        self._accel_pub.publish(ac)
        self._pose_pub.publish(pm)
        self._status = CoordStatus.DONE if s.done else CoordStatus.RUNNING
        self._state_pub.publish([t - self._t0, 1.0 if s.done else 0.0, s.p[0], s.p[1], s.p[2],
                                 float(np.linalg.norm(s.twist[:3]))], stamp=stamp)
        if self._diag.due():
            self._diag.publish(self._status, {'elapsed_s': t - self._t0,
                                              'task_duration_s': self._task.duration})


main = main_for(CoordinatorNode)
