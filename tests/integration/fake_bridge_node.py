"""A small stand-in for the sim bridge, for testing the runner and recorder without MuJoCo.

It follows the bridge's start protocol (``autostart: false`` waits for ``/sim_bridge/start``),
then advances a sim clock by 1 ms per step, ``steps_per_tick`` steps per wall tick, publishing
/clock every step, /joint_states (stamped, positions = sin of sim time) every 10 steps,
/diagnostics with a ``deadline_misses`` counter at 2 Hz sim, and a latched /estop once.
``crash_at_s`` > 0 makes the process die (exit status 3, no cleanup) at that sim time, which is
how the tests exercise the runner's failure path; ``stall_at_s`` > 0 stops the clock there
while the node stays alive. Run as a script: ``python fake_bridge_node.py
--ros-args --params-file f.yaml``.
"""
import math
import os
import sys

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_srvs.srv import Trigger


class FakeBridgeNode(Node):
    def __init__(self, **kwargs):
        super().__init__('fake_bridge', **kwargs)
        self.autostart = self.declare_parameter('autostart', True).value
        self.crash_at_s = self.declare_parameter('crash_at_s', -1.0).value
        self.stall_at_s = self.declare_parameter('stall_at_s', -1.0).value
        self.steps_per_tick = self.declare_parameter('steps_per_tick', 5).value
        self.seed = self.declare_parameter('seed', 0).value
        self.step = 0
        self.running = bool(self.autostart)
        self.joy_count = 0
        self.clock_pub = self.create_publisher(Clock, '/clock', 10)
        self.js_pub = self.create_publisher(JointState, '/joint_states', 10)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.estop_pub = self.create_publisher(Bool, '/estop', latched)
        self.estop_pub.publish(Bool(data=False))
        self.create_service(Trigger, '/sim_bridge/start', self.on_start)
        self.create_subscription(Bool, '/fake/event', self.on_event, 10)
        self.timer = self.create_timer(0.005, self.tick)

    def on_start(self, _req, res):
        self.running = True
        sys.stderr.write('fake_bridge: started\n')
        sys.stderr.flush()
        res.success = True
        res.message = 'started'
        return res

    def on_event(self, msg):
        self.joy_count += 1

    def tick(self):
        if not self.running:
            return
        for _ in range(self.steps_per_tick):
            if 0 < self.stall_at_s <= self.step * 1e-3:
                return                      # alive, serving, but the clock no longer advances
            self.step += 1
            t = self.step * 1e-3
            if 0 < self.crash_at_s <= t:
                sys.stderr.write(f'fake_bridge: crashing on purpose at sim {t:.3f} s\n')
                sys.stderr.flush()
                os._exit(3)
            sec = self.step // 1000
            stamp = Clock()
            stamp.clock.sec = sec
            stamp.clock.nanosec = (self.step % 1000) * 1_000_000
            self.clock_pub.publish(stamp)
            if self.step % 10 == 0:
                js = JointState()
                js.header.stamp = stamp.clock
                js.name = ['joint1', 'joint2']
                js.position = [math.sin(t), math.cos(t)]
                self.js_pub.publish(js)
            if self.step % 500 == 0:
                arr = DiagnosticArray()
                arr.header.stamp = stamp.clock
                st = DiagnosticStatus(name='/sim_bridge', hardware_id='mm_sim_bridge',
                                      message='fake')
                st.values = [KeyValue(key='deadline_misses', value=str(self.step // 1000)),
                             KeyValue(key='events_received', value=str(self.joy_count))]
                arr.status = [st]
                self.diag_pub.publish(arr)


def main():
    rclpy.init()
    node = FakeBridgeNode()
    try:
        while rclpy.ok():
            rclpy.spin_once(node, timeout_sec=0.1)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
