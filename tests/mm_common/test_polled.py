"""PolledSubscription: a real reader of its node that the executor never wakes for."""
import time

import pytest

pytestmark = pytest.mark.node


def _wait(cond, timeout=5.0):
    t_end = time.monotonic() + timeout
    while not cond() and time.monotonic() < t_end:
        time.sleep(0.02)
    return cond()


def _stamps(samples):
    from mm_common.ros.cdr import header_stamp_ns
    return [header_stamp_ns(s) // 1_000_000_000 for s in samples]


def test_takes_in_order_is_in_the_graph_and_never_wakes_an_executor(ctx):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile
    from sensor_msgs.msg import JointState

    from mm_common.ros.polled import PolledSubscription
    pub_node = rclpy.create_node('polled_test_pub', context=ctx)
    node = rclpy.create_node('polled_test_reader', context=ctx)
    pub = pub_node.create_publisher(JointState, '/polled_test', QoSProfile(depth=100))
    sub = PolledSubscription(node, JointState, '/polled_test', QoSProfile(depth=100),
                             raw=True, lost_events=True)
    try:
        assert _wait(lambda: pub.get_subscription_count() == 1)
        infos = pub_node.get_subscriptions_info_by_topic('/polled_test')
        assert [i.node_name for i in infos] == ['polled_test_reader']
        time.sleep(0.3)          # let the match complete both ways
        for i in range(30):
            m = JointState()
            m.header.stamp.sec = i
            pub.publish(m)
        # spinning the reader's node runs nothing: the reader is not in its wait set
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        ex.spin_once(timeout_sec=0.05)
        ex.remove_node(node)
        time.sleep(0.2)
        with_info = sub.take_all_with_info()
        assert _stamps([d for d, _ in with_info]) == list(range(30))
        assert all(isinstance(d, bytes) for d, _ in with_info)
        assert all(info['received_timestamp'] > 0 for _, info in with_info)
        assert sub.take() is None and sub.take_all() == [] and sub.take_newest() is None
        assert sub.lost_count_change() == 0
        for i in range(5):
            m = JointState()
            m.header.stamp.sec = 100 + i
            pub.publish(m)
        time.sleep(0.2)
        assert _stamps([sub.take_newest()]) == [104]
    finally:
        sub.destroy()
        sub.destroy()            # idempotent
        node.destroy_node()
        pub_node.destroy_node()


def test_depth_bounds_what_waits_between_polls(ctx):
    import rclpy
    from rclpy.qos import QoSProfile
    from sensor_msgs.msg import JointState

    from mm_common.ros.polled import PolledSubscription
    node = rclpy.create_node('polled_test_depth', context=ctx)
    pub = node.create_publisher(JointState, '/polled_depth', QoSProfile(depth=100))
    sub = PolledSubscription(node, JointState, '/polled_depth', QoSProfile(depth=3), raw=False)
    try:
        assert _wait(lambda: pub.get_subscription_count() == 1)
        time.sleep(0.3)
        for i in range(10):
            m = JointState()
            m.header.stamp.sec = i
            pub.publish(m)
        time.sleep(0.2)
        msgs = sub.take_all()
        assert [m.header.stamp.sec for m in msgs] == [7, 8, 9]   # keep-last 3
        assert isinstance(msgs[0], JointState)
    finally:
        sub.destroy()
        node.destroy_node()
