"""A trivial lockstep partner: replies to every /joint_states with an effort command and to every
/odom with a /cmd_vel, so the bridge's lockstep loop can be exercised and benchmarked without the
real controllers.

The arm reply is a joint PD around the first measured configuration plus Pinocchio's gravity
torques of the controller-side PUMA model (so the arm stays up); the base reply is a constant
twist (``--vx``, default 0). Run: ``python -m mm_sim_bridge.command_echo [--vx 0.1]``.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--vx', type=float, default=0.0, help='base forward speed to command [m/s]')
    ap.add_argument('--kp', type=float, default=400.0, help='joint PD stiffness [N m/rad]')
    ap.add_argument('--kd', type=float, default=40.0, help='joint PD damping [N m s/rad]')
    ap.add_argument('--no-gravity', action='store_true', help='zero-torque replies')
    args, ros_args = ap.parse_known_args(argv)

    from mm_common.ros_env import apply_ros_env_defaults
    apply_ros_env_defaults()
    import rclpy
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry
    from rclpy.experimental import EventsExecutor
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    from mm_common import topics as T
    from mm_common.puma560 import Puma560
    from mm_common.ros.node_main import spin_until_shutdown

    rclpy.init(args=ros_args)
    node = rclpy.create_node('command_echo')
    robot = Puma560.create()
    pub_arm = node.create_publisher(Float64MultiArray, T.ARM_EFFORT_CMD, T.sensor_qos(10))
    pub_cmd = node.create_publisher(Twist, T.CMD_VEL, T.sensor_qos(10))
    arm_msg = Float64MultiArray()
    twist = Twist()
    twist.linear.x = args.vx
    state = {'q0': None}

    def on_js(msg: JointState) -> None:
        q = np.asarray(msg.position)
        dq = np.asarray(msg.velocity)
        if state['q0'] is None:
            state['q0'] = q.copy()
        if args.no_gravity:
            tau = np.zeros(6)
        else:
            tau = robot.gravity(q) + args.kp * (state['q0'] - q) - args.kd * dq
        arm_msg.data = tau.tolist()
        pub_arm.publish(arm_msg)

    def on_odom(msg: Odometry) -> None:
        pub_cmd.publish(twist)

    node.create_subscription(JointState, T.JOINT_STATES, on_js, T.sensor_qos(10))
    node.create_subscription(Odometry, T.ODOM, on_odom, T.sensor_qos(10))
    ex = EventsExecutor()
    ex.add_node(node)
    try:
        spin_until_shutdown(ex)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
