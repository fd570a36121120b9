"""The node in-process (tier 2): one /cmd_vel per /odom, NaN odom -> zero twist + ERROR, bad
parameters refuse to start."""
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
    node.destroy_node()
    probe.destroy_node()


def test_bad_poles_refuse_to_start(ctx):
    """A non-Hurwitz pole set raises InvalidParameter at construction (main exits 2)."""
    from mm_platform_ctrl.platform_controller_node import PlatformControllerNode
    with pytest.raises(InvalidParameter, match='negative real part'):
        PlatformControllerNode(context=ctx, parameter_overrides=[
            Parameter('curve_poles_real', value=[-3.0, 2.0, 2.0])])
