"""The node in-process (tier 2): one /cmd_vel per /odom, NaN odom -> zero twist + ERROR (counted
per reason), /estop -> zero twist until false and ~/rearm, a stale /scan named in /diagnostics,
malformed /scan and force-mode targets rejected by reason and not stored, bad parameters refuse
to start."""
import math
import time

import pytest

rclpy = pytest.importorskip('rclpy')

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from geometry_msgs.msg import Twist, Vector3Stamped  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from mm_common import topics  # noqa: E402
from mm_common.errors import InvalidParameter  # noqa: E402

# ctx: the rclpy context fixture of tests/conftest.py


def _odom(t, x, y, yaw):
    m = Odometry()
    m.header.stamp.sec = int(t)
    m.header.stamp.nanosec = int(round((t - int(t)) * 1e9))
    m.pose.pose.position.x, m.pose.pose.position.y = x, y
    m.pose.pose.orientation.z, m.pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    return m


def _setup(ctx, **params):
    from mm_platform_ctrl.platform_controller_node import PlatformControllerNode
    overrides = [Parameter(k, value=v) for k, v in params.items()]
    node = PlatformControllerNode(context=ctx, parameter_overrides=overrides)
    probe = rclpy.create_node('probe', context=ctx)
    got = {'cmd': [], 'ref': [], 'diag': []}
    probe.create_subscription(Twist, topics.CMD_VEL, got['cmd'].append, topics.sensor_qos(100))
    probe.create_subscription(Vector3Stamped, topics.MOTION_REFERENCE, got['ref'].append,
                              topics.sensor_qos(100))
    probe.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, got['diag'].append, 10)
    pub = probe.create_publisher(Odometry, topics.ODOM, topics.sensor_qos(100))
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    ex.add_node(probe)
    t0 = time.monotonic()
    while pub.get_subscription_count() == 0 or node.count_publishers(topics.CMD_VEL) == 0:
        ex.spin_once(timeout_sec=0.05)
        assert time.monotonic() - t0 < 10.0, 'discovery timed out'
    return node, probe, pub, ex, got


def _spin_until(ex, cond, timeout=10.0):
    t0 = time.monotonic()
    while not cond() and time.monotonic() - t0 < timeout:
        ex.spin_once(timeout_sec=0.02)


def test_one_command_per_odom(ctx):
    """Each /odom produces exactly one /cmd_vel and one /motion_reference (s = x)."""
    node, probe, pub, ex, got = _setup(ctx, use_laser_speed_law=False)
    for k in range(5):
        pub.publish(_odom(0.01 * k, 0.002 * k, 0.002 * k, math.pi / 4))
        _spin_until(ex, lambda: len(got['cmd']) > k)
    _spin_until(ex, lambda: False, timeout=0.3)
    assert len(got['cmd']) == 5 and len(got['ref']) == 5
    assert got['ref'][-1].vector.x == pytest.approx(0.008)
    assert got['cmd'][-1].linear.x > 0.0
    node.destroy_node()
    probe.destroy_node()


def test_nan_odom_gives_zero_twist_and_error(ctx):
    """A NaN pose is answered with a zero twist and an ERROR status on /diagnostics."""
    node, probe, pub, ex, got = _setup(ctx, use_laser_speed_law=False)
    pub.publish(_odom(0.0, float('nan'), 0.0, 0.0))
    _spin_until(ex, lambda: got['cmd'] and got['diag'])
    assert got['cmd'][-1].linear.x == 0.0 and got['cmd'][-1].angular.z == 0.0
    st = got['diag'][-1].status[0]
    assert st.level == DiagnosticStatus.ERROR
    assert dict((kv.key, kv.value) for kv in st.values)['status'] == 'ODOM_INVALID'
    assert node._health.rejected_count('odom', 'non_finite') == 1
    m = _odom(0.01, 0.0, 0.0, 0.0)
    m.pose.pose.orientation.w = 0.0                       # zero quaternion
    pub.publish(m)
    _spin_until(ex, lambda: len(got['cmd']) == 2)
    m = _odom(0.02, 0.0, 0.0, 0.0)
    m.header.frame_id = 'map'
    pub.publish(m)
    _spin_until(ex, lambda: len(got['cmd']) == 3)
    assert [node._health.rejected_count('odom', r) for r in ('zero_quaternion', 'wrong_frame')] \
        == [1, 1]
    assert all(c.linear.x == 0.0 and c.angular.z == 0.0 for c in got['cmd'])
    node.destroy_node()
    probe.destroy_node()


def test_estop_zero_twist_until_false_and_rearm(ctx):
    """/estop true: every /odom answered with a zero twist and s not advanced; rearm refused
    before the false; after false + rearm the law moves the base again."""
    from std_msgs.msg import Bool
    from std_srvs.srv import Trigger
    node, probe, pub, ex, got = _setup(ctx, use_laser_speed_law=False)
    estop = probe.create_publisher(Bool, topics.ESTOP, topics.latched_qos())
    rearm = probe.create_client(Trigger, '/platform_controller/rearm')
    k = [0]

    def tick():
        n = len(got['cmd'])
        k[0] += 1
        pub.publish(_odom(0.01 * k[0], 0.0, 0.0, math.pi / 4))
        _spin_until(ex, lambda: len(got['cmd']) > n)
        return got['cmd'][-1]

    assert tick().linear.x > 0.0
    estop.publish(Bool(data=True))
    _spin_until(ex, lambda: node._estop.engaged)
    n_ref = len(got['ref'])
    for _ in range(3):
        c = tick()
        assert (c.linear.x, c.linear.y, c.angular.z) == (0.0, 0.0, 0.0)
    assert len(got['ref']) == n_ref and node._status.name == 'ESTOP'
    assert rearm.wait_for_service(timeout_sec=5.0)

    def call():
        fut = rearm.call_async(Trigger.Request())
        _spin_until(ex, fut.done)
        return fut.result()
    assert not call().success
    estop.publish(Bool(data=False))
    _spin_until(ex, lambda: node._estop.release_seen)
    assert tick().linear.x == 0.0
    assert call().success
    assert tick().linear.x > 0.0
    node.destroy_node()
    probe.destroy_node()


def test_stale_scan_is_named_and_recovers(ctx):
    """The laser speed law without /scan: s frozen, stale.scan True; a scan: fresh again."""
    from sensor_msgs.msg import LaserScan
    node, probe, pub, ex, got = _setup(ctx, use_laser_speed_law=True)
    scan_pub = probe.create_publisher(LaserScan, topics.SCAN, topics.sensor_qos(100))
    pub.publish(_odom(0.01, 0.0, 0.0, math.pi / 4))
    _spin_until(ex, lambda: len(got['cmd']) == 1)
    assert node._health.is_stale('scan') and node._status.name == 'SCAN_STALE'
    t0 = time.monotonic()
    while scan_pub.get_subscription_count() == 0 and time.monotonic() - t0 < 10:
        ex.spin_once(timeout_sec=0.05)
    sc = LaserScan()
    sc.header.stamp.nanosec = 15_000_000
    sc.angle_min, sc.angle_max, sc.angle_increment = -1.0, 1.0, 0.1
    sc.range_min, sc.range_max = 0.05, 10.0
    sc.ranges = [float('inf')] * 21
    bad = LaserScan()
    bad.angle_increment = float('nan')
    scan_pub.publish(bad)
    _spin_until(ex, lambda: node._health.rejected_count('scan') == 1)
    # ranges that do not match the angles, a NaN range, another frame: rejected, not stored
    for ranges, frame in (([1.0] * 11, ''), ([float('nan')] * 21, ''), ([1.0] * 21, 'map')):
        b = LaserScan()
        b.header.stamp.nanosec, b.header.frame_id = 12_000_000, frame
        b.angle_min, b.angle_max, b.angle_increment = -1.0, 1.0, 0.1
        b.range_min, b.range_max, b.ranges = 0.05, 10.0, ranges
        scan_pub.publish(b)
    _spin_until(ex, lambda: node._health.rejected_count('scan') == 4)
    assert [node._health.rejected_count('scan', r) for r in
            ('non_finite', 'wrong_size', 'wrong_frame')] == [2, 1, 1]
    assert node._scans.newest_before('scan', 1 << 62) is None and node._epochs.resets == 0
    scan_pub.publish(sc)
    _spin_until(ex, lambda: node._scans.newest_before('scan', 1 << 62) is not None)
    pub.publish(_odom(0.02, 0.0, 0.0, math.pi / 4))
    _spin_until(ex, lambda: len(got['cmd']) == 2)
    assert not node._health.is_stale('scan')
    assert node._health.rejected_count('scan') == 4        # the valid scan was not counted
    node.destroy_node()
    probe.destroy_node()


def test_force_mode_rejects_malformed_cart_targets_and_reads_no_scan(ctx):
    """Force mode: a /wrench_target not in odom, not finite or huge, stamped like cart_pusher's
    valid one, is rejected (rejected.force_inputs.wrench.<reason>) and not stored; the valid
    set of that stamp is the one the tick uses (a finite /cmd_vel per /odom). The unified and
    force modes do not subscribe to /scan."""
    from geometry_msgs.msg import AccelStamped, PoseStamped, TwistStamped, WrenchStamped
    from mm_platform_ctrl.platform_controller_node import force_input_problem
    node, probe, pub, ex, got = _setup(ctx, mode='force')
    assert topics.SCAN not in [s.topic_name for s in node.subscriptions]
    qos = topics.sensor_qos(100)
    pubs = {'wrench': probe.create_publisher(WrenchStamped, topics.WRENCH_TARGET, qos),
            'measured': probe.create_publisher(WrenchStamped, '/cart_pusher/handle_wrench', qos),
            'pose': probe.create_publisher(PoseStamped, topics.BASE_TARGET, qos),
            'twist': probe.create_publisher(TwistStamped, '/base_target/twist', qos),
            'accel': probe.create_publisher(AccelStamped, '/base_target/accel', qos)}
    t0 = time.monotonic()
    while any(p.get_subscription_count() == 0 for p in pubs.values()) and \
            time.monotonic() - t0 < 10:
        ex.spin_once(timeout_sec=0.05)
    stamp_ns = 5_000_000

    def stamped(m, frame=topics.WORLD_FRAME):
        m.header.stamp.nanosec, m.header.frame_id = stamp_ns, frame
        return m
    bad = []
    for frame, fx in (('map', 5.0), (topics.WORLD_FRAME, float('nan')),
                      (topics.WORLD_FRAME, float('inf')), (topics.WORLD_FRAME, 1e9)):
        w = stamped(WrenchStamped(), frame)
        w.wrench.force.x = fx
        bad.append(w)
    good = stamped(WrenchStamped())
    good.wrench.force.x = 5.0
    pubs['wrench'].publish(bad[0])
    pubs['wrench'].publish(good)
    for w in bad[1:]:
        pubs['wrench'].publish(w)
    pubs['measured'].publish(stamped(WrenchStamped()))
    pose = stamped(PoseStamped())
    pose.pose.orientation.w = 1.0
    pubs['pose'].publish(pose)
    pubs['twist'].publish(stamped(TwistStamped()))
    pubs['accel'].publish(stamped(AccelStamped()))
    h = node._health
    _spin_until(ex, lambda: h.rejected_count('force_inputs') == 4 and
                node._targets.newest_complete == stamp_ns)
    assert [h.rejected_count('force_inputs', f'wrench.{r}') for r in
            ('wrong_frame', 'non_finite', 'out_of_range')] == [1, 2, 1]
    assert node._targets.get('wrench', stamp_ns).wrench.force.x == 5.0
    pub.publish(_odom(0.01, 0.0, 0.0, 0.0))
    _spin_until(ex, lambda: len(got['cmd']) == 1)
    c = got['cmd'][-1]
    assert all(math.isfinite(v) for v in (c.linear.x, c.linear.y, c.angular.z))
    assert node._status.name == 'FORCE'
    # the check of every force input (frames, non-finite, zero quaternion)
    zero_q = stamped(PoseStamped())
    zero_q.pose.orientation.w = 0.0
    assert force_input_problem('pose', zero_q) == 'zero_quaternion'
    assert force_input_problem('twist', stamped(TwistStamped(), 'map')) == 'wrong_frame'
    acc = stamped(AccelStamped())
    acc.accel.linear.x = float('nan')
    assert force_input_problem('accel', acc) == 'non_finite'
    assert force_input_problem('measured', stamped(WrenchStamped())) is None
    node.destroy_node()
    probe.destroy_node()
    node, probe, pub, ex, got = _setup(ctx, mode='unified')
    assert topics.SCAN not in [s.topic_name for s in node.subscriptions]
    node.destroy_node()
    probe.destroy_node()


def test_bad_poles_refuse_to_start(ctx):
    """A non-Hurwitz pole set raises InvalidParameter at construction (main exits 2)."""
    from mm_platform_ctrl.platform_controller_node import PlatformControllerNode
    with pytest.raises(InvalidParameter, match='negative real part'):
        PlatformControllerNode(context=ctx, parameter_overrides=[
            Parameter('curve_poles_real', value=[-3.0, 2.0, 2.0])])
