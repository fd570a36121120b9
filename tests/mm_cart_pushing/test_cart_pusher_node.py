"""The cart_pusher node in-process (tier 2): /estop true -> /wrench_target zero and ds/dt = 0 from
the next tick, the base target at rest; ~/rearm refused before /estop false; after false and the
re-arm the push resumes (F^d nonzero again, ds/dt ramped up from rest)."""
import math

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')

from geometry_msgs.msg import TwistStamped, Vector3Stamped, WrenchStamped  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from sensor_msgs.msg import JointState, LaserScan  # noqa: E402

from mm_common import topics  # noqa: E402
from spin import spin_until  # noqa: E402

# ctx: the rclpy context fixture of tests/conftest.py

BASE_POSE = (0.0, -0.081, math.pi / 2)          # cart_straight's base behind the cart
ARM_Q = (0.0, math.pi / 4, -math.pi, 0.0, math.pi / 4, 0.0)   # the bridge's initial arm pose


def _stamp(header, t):
    header.stamp.sec = int(t)
    header.stamp.nanosec = int(round((t - int(t)) * 1e9))


def _setup(ctx):
    from mm_cart_pushing.cart_pusher_node import CartPusherNode
    node = CartPusherNode(context=ctx, parameter_overrides=[
        Parameter('use_lockstep_inputs', value=False)])
    probe = rclpy.create_node('probe', context=ctx)
    got = {'wrench': [], 'ref': [], 'base_tw': []}
    qos = topics.sensor_qos(100)
    probe.create_subscription(WrenchStamped, topics.WRENCH_TARGET, got['wrench'].append, qos)
    probe.create_subscription(Vector3Stamped, topics.MOTION_REFERENCE, got['ref'].append, qos)
    probe.create_subscription(TwistStamped, '/base_target/twist', got['base_tw'].append, qos)
    pubs = {'js': probe.create_publisher(JointState, topics.JOINT_STATES, qos),
            'ft': probe.create_publisher(WrenchStamped, topics.WRIST_FT, topics.sensor_qos(200)),
            'odom': probe.create_publisher(Odometry, topics.ODOM, qos),
            'scan': probe.create_publisher(LaserScan, topics.SCAN, qos)}
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    ex.add_node(probe)
    assert spin_until(ex, lambda: all(p.get_subscription_count() > 0 for p in pubs.values())
                       and probe.count_publishers(topics.WRENCH_TARGET) > 0), 'discovery'
    return node, probe, pubs, ex, got


def _inputs(pubs, t):
    """/odom, /scan (no returns: a fresh scan that selects no beams), /wrist_ft (no load) and
    /joint_states, all stamped t."""
    o = Odometry()
    _stamp(o.header, t)
    o.header.frame_id = topics.WORLD_FRAME
    o.pose.pose.position.x, o.pose.pose.position.y = BASE_POSE[:2]
    o.pose.pose.orientation.z = math.sin(0.5 * BASE_POSE[2])
    o.pose.pose.orientation.w = math.cos(0.5 * BASE_POSE[2])
    pubs['odom'].publish(o)
    sc = LaserScan()
    _stamp(sc.header, t)
    sc.angle_min, sc.angle_increment = -math.pi / 2, math.pi / 180
    sc.ranges = [math.inf] * 181
    pubs['scan'].publish(sc)
    ft = WrenchStamped()
    _stamp(ft.header, t)
    pubs['ft'].publish(ft)
    js = JointState()
    _stamp(js.header, t)
    js.name = list(topics.ARM_JOINT_NAMES)
    js.position = [float(v) for v in ARM_Q]
    js.velocity = [0.0] * 6
    js.effort = [0.0] * 6
    return js


def test_estop_zero_force_until_false_and_rearm(ctx):
    from std_msgs.msg import Bool
    from std_srvs.srv import Trigger
    node, probe, pubs, ex, got = _setup(ctx)
    estop = probe.create_publisher(Bool, topics.ESTOP, topics.latched_qos())
    rearm = probe.create_client(Trigger, '/cart_pusher/rearm')
    k = [0]

    def tick():
        """Two 5 ms ticks (the outputs go out on every second one); the last outputs."""
        for _ in range(2):
            k[0] += 1
            t = 0.005 * k[0]
            js = _inputs(pubs, t)
            spin_until(ex, lambda: False, timeout=0.02)   # /odom, /scan, /wrist_ft first
            n = node._ticks
            pubs['js'].publish(js)
            assert spin_until(ex, lambda: node._ticks > n), f'no tick at {t}'
        n = len(got['wrench'])
        spin_until(ex, lambda: len(got['wrench']) > n and len(got['ref']) > n - 1, timeout=2.0)
        w = got['wrench'][-1].wrench.force
        return math.hypot(w.x, w.y), got['ref'][-1].vector.y, got['base_tw'][-1].twist

    for _ in range(8):                    # 80 ms: ds/dt ramps up, the planned push starts
        f, s_dot, _ = tick()
    assert f > 5.0 and s_dot > 0.0
    estop.publish(Bool(data=True))
    assert spin_until(ex, lambda: node._estop.engaged)
    for _ in range(3):
        f, s_dot, tw = tick()
        assert f == 0.0 and s_dot == 0.0
        assert (tw.linear.x, tw.linear.y, tw.angular.z) == (0.0, 0.0, 0.0)
    assert node._status.name == 'ESTOP'
    assert rearm.wait_for_service(timeout_sec=5.0)

    def call():
        fut = rearm.call_async(Trigger.Request())
        spin_until(ex, fut.done)
        return fut.result()
    assert not call().success                             # /estop is still true
    assert tick()[0] == 0.0
    estop.publish(Bool(data=False))
    assert spin_until(ex, lambda: node._estop.release_seen)
    assert tick()[0] == 0.0                               # false alone does not restart
    assert call().success
    f, s_dot, _ = tick()
    assert f > 5.0 and 0.0 < s_dot <= 0.1 * 0.01 + 1e-9   # ramped from rest (0.1 m/s^2)
    assert node._status.name != 'ESTOP'
    node.destroy_node()
    probe.destroy_node()
    assert np.isfinite(f)
