"""Topic names of the node graph (the README's topic table, the contract tests rely on) and their QoS.

``/motion_reference`` is a ``geometry_msgs/Vector3Stamped``: x = s, y = ds/dt, z = d²s/dt²
(units of s: metres for s = x paths, radians for polar paths), stamped with sim time.
Controllers' state for plots: ``/<node>/state`` as named vectors (see
:mod:`mm_common.ros.diagnostics`).

Lockstep protocol (mm_sim_bridge, mode ``lockstep``): at step k the bridge publishes /clock and the
sensors due at k, then waits until each *synchronous input* due at k has delivered one new
message: the arm effort command every ``arm_command_period_steps`` (1, reply to /joint_states),
/cmd_vel every ``base_command_period_steps`` (10, reply to /odom) and, when the coordinator is in
the loop, /ee_target every ``ee_target_period_steps`` (reply to /joint_states). Controllers are therefore
event-driven: the arm controller computes one command per /joint_states message, the platform
controller one per /odom message. An input late by more than ``lockstep_timeout_s`` (wall) counts
as a deadline miss and the last command is held.
"""
CLOCK = '/clock'
JOINT_STATES = '/joint_states'
ODOM = '/odom'
SCAN = '/scan'
WRIST_FT = '/wrist_ft'
ARM_EFFORT_CMD = '/arm_effort_controller/commands'
CMD_VEL = '/cmd_vel'
MOTION_REFERENCE = '/motion_reference'
EE_TARGET = '/ee_target'
EE_TARGET_TWIST = '/ee_target/twist'    # geometry_msgs/TwistStamped feed-forward (arm_base frame)
EE_TARGET_ACCEL = '/ee_target/accel'    # geometry_msgs/AccelStamped feed-forward (arm_base frame)
BASE_TARGET = '/base_target'
BASE_TARGET_TWIST = '/base_target/twist'  # geometry_msgs/TwistStamped feed-forward (odom frame)
WRENCH_TARGET = '/wrench_target'
CART_ESTIMATE = '/cart/estimate'
JOY = '/joy'
ESTOP = '/estop'
DIAGNOSTICS = '/diagnostics'
GT_BASE_POSE = '/sim/ground_truth/base_pose'
GT_EE_POSE = '/sim/ground_truth/ee_pose'
GT_CART_POSE = '/sim/ground_truth/cart_pose'

#: Joint names as published on /joint_states (arm only; the base is on /odom).
ARM_JOINT_NAMES = ('joint1', 'joint2', 'joint3', 'joint4', 'joint5', 'joint6')

#: Frame ids.
WORLD_FRAME = 'odom'
BASE_FRAME = 'base_link'
ARM_BASE_FRAME = 'arm_base'
FT_FRAME = 'ft_sensor'
LASER_FRAME = 'laser'


def sensor_qos(depth: int = 100):
    """QoS for streams: reliable keep-last (lockstep needs every command; depth bounds memory).

    The default depth of 100 gives a subscriber that stalls (the recorder on a loaded machine)
    100 ms of a 1 kHz stream, 1 s of a 100 Hz one, before a sample is lost; the writer never blocks.
    """
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                      history=HistoryPolicy.KEEP_LAST)


#: History depth of every stream publisher (:func:`writer_qos`).
WRITER_DEPTH = 1000


def writer_qos():
    """QoS of a stream publisher: :func:`sensor_qos` with a history of :data:`WRITER_DEPTH`
    samples (1 s of a 1 kHz stream). A reliable keep-last writer never blocks; a reader that fell
    behind (the recorder on a loaded machine: its transport's queue overflowed) is repaired from
    that history, and loses samples only when it is more than the depth behind. Memory only: a
    thousand small samples per topic. Readers choose their own depth (:func:`control_qos`)."""
    return sensor_qos(WRITER_DEPTH)


#: Depth of a lockstep controller's synchronous reader (:func:`control_qos` with ``lockstep``).
LOCKSTEP_CONTROL_DEPTH = 100


def control_qos(lockstep: bool = False):
    """QoS of a controller's synchronous inputs and of the bridge's command inputs: reliable,
    keep-last 1, or keep-last :data:`LOCKSTEP_CONTROL_DEPTH` for a lockstep reader (the input
    policy of docs/architecture.md).

    Realtime (``lockstep`` False): the newest sample wins; a reader that fell behind (a loaded
    machine) takes the newest state or command, never a queue of old ones.
    Lockstep (``lockstep`` True): every sample is read in order. The bridge publishes the next
    sample of a synchronous stream only after the reply to this one, so the queue holds one
    bridge sample at most; the depth keeps it when another publisher (a faulty node, the fault
    injector) sends samples right after it, which a keep-last-1 reader would let displace it,
    leaving that step unanswered. The reader rejects those samples on arrival and answers the
    bridge's.
    Publishers keep their deep history (:func:`sensor_qos`) for observers such as the recorder.
    """
    return sensor_qos(depth=LOCKSTEP_CONTROL_DEPTH if lockstep else 1)


def latched_qos():
    """QoS for /estop and other latched state: reliable, transient local, depth 1."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      history=HistoryPolicy.KEEP_LAST, durability=DurabilityPolicy.TRANSIENT_LOCAL)
