"""The sim_bridge node in-process, in lockstep with a tiny in-test echo controller."""
import math
import time

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, Twist, WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.experimental import EventsExecutor
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState, LaserScan
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from mm_common import topics as T
from mm_common.puma560 import Puma560
from mm_common.ros.conversions import stamp_to_s
from mm_sim_bridge.sim_bridge_node import SimBridgeNode


class Harness:
    """A bridge, an echo (arm: gravity + PD, base: constant twist) and recorders in one context."""

    def __init__(self, overrides: dict, echo_arm=True, echo_base=True, vx=0.1, bad=None,
                 ee_target_every=0):
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx)
        params = [Parameter(k, value=v) for k, v in overrides.items()]
        self.bridge = SimBridgeNode(context=self.ctx, parameter_overrides=params)
        self.node = rclpy.create_node('echo', context=self.ctx)
        self.robot = Puma560.create()
        self.msgs = {}
        qos = T.sensor_qos(1000)
        for topic, typ in ((T.CLOCK, Clock), (T.JOINT_STATES, JointState), (T.ODOM, Odometry),
                           (T.SCAN, LaserScan), (T.WRIST_FT, WrenchStamped),
                           (T.GT_BASE_POSE, PoseStamped), (T.GT_EE_POSE, PoseStamped),
                           (T.GT_CART_POSE, PoseStamped), ('/sim_bridge/state', JointState),
                           (T.DIAGNOSTICS, DiagnosticArray)):
            self.msgs[topic] = []
            self.node.create_subscription(typ, topic, self._store(topic), qos)
        self.pub_arm = self.node.create_publisher(Float64MultiArray, T.ARM_EFFORT_CMD, T.sensor_qos(10))
        self.pub_cmd = self.node.create_publisher(Twist, T.CMD_VEL, T.sensor_qos(10))
        self.vx = vx
        self.bad = bad
        self.q0 = None
        self.ee_target_every = ee_target_every
        self.ee_stamps = []
        self.pub_ee = self.node.create_publisher(PoseStamped, T.EE_TARGET, T.sensor_qos(10))
        if echo_arm:
            self.node.create_subscription(JointState, T.JOINT_STATES, self._on_js, T.sensor_qos(10))
        if echo_base:
            self.node.create_subscription(Odometry, T.ODOM, self._on_odom, T.sensor_qos(10))
        self.ex = EventsExecutor(context=self.ctx)
        self.ex.add_node(self.bridge)
        self.ex.add_node(self.node)

    def _store(self, topic):
        def cb(msg):
            self.msgs[topic].append(msg)
        return cb

    def _on_js(self, msg):
        q, dq = np.asarray(msg.position), np.asarray(msg.velocity)
        if self.q0 is None:
            self.q0 = q.copy()
        tau = self.robot.gravity(q) + 300.0 * (self.q0 - q) - 30.0 * dq
        if self.ee_target_every:               # a stand-in coordinator: a target on every n-th step
            step = round(stamp_to_s(msg.header.stamp) * 1000)
            if step % self.ee_target_every == 0:
                tg = PoseStamped()
                tg.header.stamp = msg.header.stamp
                self.ee_stamps.append(step)
                self.pub_ee.publish(tg)
        out = Float64MultiArray()
        k = len(self.msgs[T.JOINT_STATES])
        if self.bad is not None and k % 50 == 7:
            out.data = self.bad
        else:
            out.data = tau.tolist()
        self.pub_arm.publish(out)

    def _on_odom(self, msg):
        t = Twist()
        t.linear.x = self.vx
        self.pub_cmd.publish(t)

    def spin_until(self, pred, wall_s=60.0):
        t0 = time.time()
        while not pred() and time.time() - t0 < wall_s:
            self.ex.spin_once(timeout_sec=0.01)
        # drain what is in flight
        t1 = time.time()
        while time.time() - t1 < 0.3:
            self.ex.spin_once(timeout_sec=0.01)
        return pred()

    def close(self):
        if getattr(self, '_closed', False):
            return
        self._closed = True
        self.bridge.destroy_node()
        self.node.destroy_node()
        self.ex.shutdown()
        rclpy.shutdown(context=self.ctx)


@pytest.fixture
def harness():
    made = []

    def make(overrides, **kw):
        h = Harness(overrides, **kw)
        made.append(h)
        return h
    yield make
    for h in made:
        h.close()


def test_lockstep_publishes_every_topic_at_its_rate_without_misses(harness):
    """0.5 s in lockstep with arm and base in the loop: rates, formats, frames, no deadline misses."""
    h = harness({'lockstep_inputs': ['arm_effort', 'cmd_vel'], 'autostart': False,
                 'max_sim_time_s': 0.5, 'lockstep_timeout_s': 5.0, 'cart_enabled': True,
                 'initial_cart_pose': [3.0, 1.0, 0.0]})
    h.spin_until(lambda: h.bridge.count_subscribers(T.JOINT_STATES) >= 2, 10.0)
    time.sleep(0.3)
    cli = h.node.create_client(Trigger, '/sim_bridge/start')
    assert cli.wait_for_service(timeout_sec=5.0)
    fut = cli.call_async(Trigger.Request())
    assert h.spin_until(lambda: h.bridge._finished, 120.0)
    assert fut.done() and fut.result().success
    m = h.msgs
    assert len(m[T.CLOCK]) == 51          # clock_rate_hz 100: steps 0, 10, ..., 500
    assert len(m[T.JOINT_STATES]) == 501
    assert len(m[T.WRIST_FT]) == 501
    assert len(m[T.ODOM]) == 51
    assert len(m[T.SCAN]) == 11
    assert len(m[T.GT_BASE_POSE]) == len(m[T.GT_EE_POSE]) == len(m[T.GT_CART_POSE]) == 51
    assert h.bridge.misses == {'arm_effort': 0, 'cmd_vel': 0, 'ee_target': 0}
    assert h.bridge.sim.counters.arm_received == 501 and h.bridge.sim.counters.base_received == 51
    js = m[T.JOINT_STATES]
    assert list(js[0].name) == list(T.ARM_JOINT_NAMES)
    assert [round(stamp_to_s(x.header.stamp), 6) for x in js[:3]] == [0.0, 0.001, 0.002]
    assert m[T.CLOCK][-1].clock.sec == 0 and m[T.CLOCK][-1].clock.nanosec == 500_000_000
    assert len(js[-1].position) == len(js[-1].velocity) == len(js[-1].effort) == 6
    assert m[T.WRIST_FT][0].header.frame_id == T.FT_FRAME
    od = m[T.ODOM][-1]
    assert (od.header.frame_id, od.child_frame_id) == (T.WORLD_FRAME, T.BASE_FRAME)
    assert od.twist.twist.linear.x == pytest.approx(0.1, abs=0.02)   # the echo's twist, tracked
    sc = m[T.SCAN][0]
    assert sc.header.frame_id == T.LASER_FRAME and len(sc.ranges) == 360
    assert sc.angle_min == pytest.approx(-math.pi / 2, abs=1e-6)
    assert sc.angle_min + 359 * sc.angle_increment == pytest.approx(math.pi / 2, abs=1e-5)
    assert m[T.GT_EE_POSE][0].header.frame_id == T.WORLD_FRAME
    cart = m[T.GT_CART_POSE][-1].pose.position
    assert (cart.x, cart.y) == pytest.approx((3.0, 1.0), abs=1e-3)
    # Arm held by the echo's gravity compensation: the shoulder stays put.
    assert abs(js[-1].position[1] - js[0].position[1]) < 0.02
    st = m['/sim_bridge/state'][-1]
    assert 'deadline_misses' in st.name


def test_two_lockstep_runs_with_one_seed_are_identical(harness):
    """Determinism through the node: the same seed gives identical /joint_states and /wrist_ft."""
    runs = []
    for _ in range(2):
        h = harness({'lockstep_inputs': ['arm_effort', 'cmd_vel'], 'autostart': False,
                     'max_sim_time_s': 0.2, 'lockstep_timeout_s': 5.0, 'seed': 3})
        h.spin_until(lambda: h.bridge.count_subscribers(T.JOINT_STATES) >= 2, 10.0)
        time.sleep(0.3)
        h.bridge._started.set()
        assert h.spin_until(lambda: h.bridge._finished, 120.0)
        js = np.array([list(x.position) + list(x.velocity) for x in h.msgs[T.JOINT_STATES]])
        ft = np.array([[x.wrench.force.x, x.wrench.force.y, x.wrench.force.z] for x in h.msgs[T.WRIST_FT]])
        runs.append((js, ft))
        h.close()
    assert runs[0][0].shape == (201, 12)
    assert np.array_equal(runs[0][0], runs[1][0]) and np.array_equal(runs[0][1], runs[1][1])


def test_bad_commands_are_counted_and_the_bridge_keeps_running(harness):
    """Wrong-length and NaN commands are refused and reported; stepping continues."""
    h = harness({'lockstep_inputs': ['arm_effort'], 'autostart': False, 'max_sim_time_s': 0.3,
                 'lockstep_timeout_s': 5.0, 'base_fixed': True}, echo_base=False,
                bad=[float('nan'), 1.0])
    h.spin_until(lambda: h.bridge.count_subscribers(T.JOINT_STATES) >= 2, 10.0)
    time.sleep(0.3)
    h.bridge._started.set()
    assert h.spin_until(lambda: h.bridge._finished, 120.0)
    c = h.bridge.sim.counters
    assert c.arm_refused == 6                 # js messages 7, 57, ..., 257
    assert h.bridge._fault is None
    h.spin_until(lambda: any(kv.key == 'arm_refused' and kv.value == '6'
                             for d in h.msgs[T.DIAGNOSTICS] for kv in d.status[0].values), 3.0)
    diag = h.msgs[T.DIAGNOSTICS][-1].status[0]
    vals = {kv.key: kv.value for kv in diag.values}
    assert vals['arm_refused'] == '6'
    assert vals['rejected.arm_effort.wrong_size'] == '6'     # [nan, 1.0]: two values
    assert vals['stale.arm_effort'] == 'False' and vals['drive_guarded'] == '0'
    assert vals['status'] == 'BAD_COMMANDS'


def test_missing_controller_is_a_deadline_miss_and_the_last_command_is_held(harness):
    """No arm controller in lockstep: each step times out, is counted, and the arm is held;
    /diagnostics names the stale input."""
    h = harness({'lockstep_inputs': ['arm_effort'], 'max_sim_time_s': 0.02,
                 'lockstep_timeout_s': 0.005, 'base_fixed': True}, echo_arm=False, echo_base=False)
    assert h.spin_until(lambda: h.bridge._finished, 30.0)
    assert h.bridge.misses['arm_effort'] == 21
    assert h.bridge.sim.arm_holding and h.bridge.sim.arm_command_stale
    h.bridge._finished = False        # judge the inputs (a finished bridge does not)
    h.bridge._on_diagnostics()
    assert h.spin_until(lambda: any(kv.key == 'stale.arm_effort' and kv.value == 'True'
                                    for d in h.msgs[T.DIAGNOSTICS] for kv in d.status[0].values),
                        5.0)
    assert h.bridge._health.stale_inputs() == ('arm_effort',)   # base_fixed: no /cmd_vel input


def test_ee_target_is_a_lockstep_input_at_its_period(harness):
    """lockstep_inputs ee_target: the bridge waits for a target on every 5th step (no misses when
    the coordinator replies, one miss per due step when it does not)."""
    h = harness({'lockstep_inputs': ['arm_effort', 'ee_target'], 'ee_target_period_steps': 5,
                 'max_sim_time_s': 0.05, 'lockstep_timeout_s': 5.0, 'base_fixed': True,
                 'autostart': False}, echo_base=False, ee_target_every=5)
    h.spin_until(lambda: h.bridge.count_subscribers(T.JOINT_STATES) >= 2
                 and h.bridge.count_publishers(T.EE_TARGET) >= 1, 10.0)
    time.sleep(0.3)
    cli = h.node.create_client(Trigger, '/sim_bridge/start')
    assert cli.wait_for_service(timeout_sec=5.0)
    cli.call_async(Trigger.Request())
    assert h.spin_until(lambda: h.bridge._finished, 60.0)
    assert h.ee_stamps == list(range(0, 51, 5))
    assert h.bridge.misses == {'arm_effort': 0, 'cmd_vel': 0, 'ee_target': 0}
    assert h.bridge._ee_count == 11


def test_missing_ee_target_is_a_deadline_miss_per_due_step(harness):
    h = harness({'lockstep_inputs': ['arm_effort', 'ee_target'], 'ee_target_period_steps': 5,
                 'max_sim_time_s': 0.02, 'lockstep_timeout_s': 0.005, 'base_fixed': True},
                echo_arm=False, echo_base=False)
    assert h.spin_until(lambda: h.bridge._finished, 30.0)
    assert h.bridge.misses['ee_target'] == 5          # steps 0, 5, 10, 15, 20


def test_ee_target_period_must_be_a_multiple_of_the_joint_state_period():
    from mm_common.errors import InvalidParameter
    from mm_sim_bridge.params import SimBridgeParams
    SimBridgeParams(lockstep_inputs=('ee_target',), ee_target_period_steps=4,
                    joint_states_rate_hz=500.0)
    with pytest.raises(InvalidParameter):
        SimBridgeParams(lockstep_inputs=('ee_target',), ee_target_period_steps=5,
                        joint_states_rate_hz=500.0)


def test_invalid_parameters_refuse_to_start(ctx):
    """An invalid event list makes the node raise InvalidParameter (main exits 2)."""
    from mm_common.errors import InvalidParameter
    with pytest.raises(InvalidParameter):
        SimBridgeNode(context=ctx, parameter_overrides=[Parameter('events', value='[{t: 1, action: fly}]')])


def test_realtime_mode_steps_with_zero_order_hold(harness):
    """realtime: physics runs on its own pace; the latest command is held between arrivals."""
    h = harness({'mode': 'realtime', 'realtime_factor': 5.0, 'max_sim_time_s': 0.3, 'autostart': False,
                 'base_fixed': True, 'arm_hold_without_command': False}, echo_base=False)
    h.spin_until(lambda: h.bridge.count_subscribers(T.JOINT_STATES) >= 2, 10.0)
    time.sleep(0.3)
    h.bridge._started.set()
    assert h.spin_until(lambda: h.bridge._finished, 60.0)
    assert h.bridge.sim.step_count == 300
    assert h.bridge.sim.counters.arm_received > 0          # the echo's commands were applied
    assert not h.bridge.sim.arm_holding
    js = h.msgs[T.JOINT_STATES]
    assert len(js) >= 250                                   # published while pacing (some may be in flight)
    assert abs(js[-1].position[1] - js[0].position[1]) < 0.05


def test_dynamic_parameters_reach_the_simulation_and_bad_values_are_rejected(harness):
    """set_parameters: a valid change is applied to the running simulation; an invalid one refused."""
    h = harness({'autostart': False, 'base_fixed': True}, echo_arm=False, echo_base=False)
    ok = h.bridge.set_parameters([Parameter('scan_noise_std_m', value=0.03)])
    assert ok[0].successful and h.bridge.sim.params.scan_noise_std_m == 0.03
    bad = h.bridge.set_parameters([Parameter('scan_range_max_m', value=0.01)])
    assert not bad[0].successful and 'scan_range_max_m' in bad[0].reason
    assert h.bridge.sim.params.scan_range_max_m == 8.0


def test_estop_topic_engages_and_releases_only_after_false_and_rearm(harness):
    """A latched /estop true reaches the simulation (status ESTOP); a rearm before the false is
    refused; false alone keeps it engaged; false then /sim_bridge/rearm releases it."""
    from std_msgs.msg import Bool
    from std_srvs.srv import Trigger
    h = harness({'max_sim_time_s': 0.0}, echo_arm=False, echo_base=False)
    pub = h.node.create_publisher(Bool, T.ESTOP, T.latched_qos())
    cli = h.node.create_client(Trigger, '/sim_bridge/rearm')
    pub.publish(Bool(data=True))
    assert h.spin_until(lambda: h.bridge.sim.estop, 10.0)
    assert h.spin_until(lambda: any(kv.key == 'status' and kv.value == 'ESTOP'
                                    for d in h.msgs[T.DIAGNOSTICS] for kv in d.status[0].values), 5.0)
    assert cli.wait_for_service(timeout_sec=5.0)

    def rearm():
        fut = cli.call_async(Trigger.Request())
        assert h.spin_until(fut.done, 5.0)
        return fut.result().success
    assert not rearm()
    pub.publish(Bool(data=False))
    assert h.spin_until(lambda: h.bridge._estop.release_seen, 10.0)
    h.spin_until(lambda: False, 0.3)
    assert h.bridge.sim.estop                      # false alone: still engaged
    assert rearm()
    assert h.spin_until(lambda: not h.bridge.sim.estop, 10.0)
