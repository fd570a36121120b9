"""platform_controller against mm_sim_bridge in lockstep on a short curve (tier 3: the graph in lockstep).

Both executables run as their own processes (as ``ros2 run`` would) in this test run's domain; an
in-process observer records /odom, /cmd_vel, the ground truth and the controller's state until
the sim clock passes the end. Checks: one /cmd_vel per /odom (the lockstep reply), the base follows
y = sin x (geometric error against the ground truth), and stops once the path is complete.
"""
import time

import numpy as np
import pytest

from bringup_helpers import executable

SIM_END_S = 14.0


def _observe(sim_end_s, wall_timeout_s=150.0):
    import rclpy
    from geometry_msgs.msg import PoseStamped, Twist
    from nav_msgs.msg import Odometry
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState
    from std_srvs.srv import Trigger

    from mm_common import topics
    from mm_common.ros.conversions import stamp_to_s

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node('platform_lockstep_observer', context=ctx)
    rec = {'odom': [], 'cmd': 0, 'gt': [], 'state': []}
    qos = topics.sensor_qos(100)
    node.create_subscription(Odometry, topics.ODOM, lambda m: rec['odom'].append(
        stamp_to_s(m.header.stamp)), qos)
    node.create_subscription(Twist, topics.CMD_VEL, lambda m: rec.__setitem__('cmd', rec['cmd'] + 1),
                             qos)
    node.create_subscription(PoseStamped, topics.GT_BASE_POSE, lambda m: rec['gt'].append(
        (stamp_to_s(m.header.stamp), m.pose.position.x, m.pose.position.y)),
        qos)
    node.create_subscription(JointState, '/platform_controller/state',
                             lambda m: rec['state'].append(dict(zip(m.name, m.position))), qos)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    t0 = time.monotonic()
    try:
        # Start the bridge (autostart off) only once this observer sees both publishers and has
        # given the matching time, as mm-scenario does: a late match would miss the first /odom.
        while time.monotonic() - t0 < 60.0 and not (node.count_publishers(topics.ODOM) and
                                                    node.count_publishers(topics.CMD_VEL)):
            ex.spin_once(timeout_sec=0.05)
        t_settle = time.monotonic() + 1.0
        while time.monotonic() < t_settle:
            ex.spin_once(timeout_sec=0.05)
        start = node.create_client(Trigger, '/sim_bridge/start')
        assert start.wait_for_service(timeout_sec=30.0), 'no /sim_bridge/start'
        future = start.call_async(Trigger.Request())
        ex.spin_until_future_complete(future, timeout_sec=30.0)
        assert future.done() and future.result().success, 'the bridge did not start'
        while time.monotonic() - t0 < wall_timeout_s:
            ex.spin_once(timeout_sec=0.1)
            if rec['odom'] and rec['odom'][-1] >= sim_end_s:
                break
    finally:
        node.destroy_node()
        rclpy.shutdown(context=ctx)
    return rec


def test_node_tracks_curve_against_bridge_in_lockstep(ros_processes):
    """One /cmd_vel per /odom, < 5 mm cross-track on y = sin x after 1 m, stop at the path end."""
    ros_processes.start('sim_bridge', executable('sim_bridge') + [
        '--ros-args', '-p', 'mode:=lockstep', '-p', 'lockstep_inputs:=[cmd_vel]',
        '-p', 'initial_base_pose:=[0.0, 0.0, 0.7853981634]', '-p', 'autostart:=false'])
    ros_processes.start('platform_controller', executable('platform_controller') + [
        '--ros-args', '-p', 'path_type:=sine', '-p', 'path_x_end_m:=2.0',
        '-p', 'use_laser_speed_law:=false'])
    rec = _observe(SIM_END_S)
    assert rec['odom'], 'no /odom from the bridge'
    assert rec['odom'][-1] >= SIM_END_S, f'sim stalled at {rec["odom"][-1]:.2f} s'
    # lockstep: the bridge only advances on our reply, so the counts match (+- the in-flight one)
    assert abs(rec['cmd'] - len(rec['odom'])) <= 2, (rec['cmd'], len(rec['odom']))
    gt = np.array(rec['gt'])
    x, y = gt[:, 1], gt[:, 2]
    from mm_platform_ctrl.paths import SinePath
    ct = SinePath(1.0, 1.0, 0.0, 0.0, 2.0).distance(np.stack([x, y], 1))
    m = (x > 1.0) & (x < 2.0)
    assert np.sum(m) > 100 and float(np.max(ct[m])) < 0.005
    assert x[-1] == pytest.approx(2.0, abs=0.05)
    last = rec['state'][-1]
    assert last['path_complete'] == 1.0 and last['v_cmd_mps'] == 0.0
