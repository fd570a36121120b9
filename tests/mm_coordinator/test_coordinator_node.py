"""The coordinator node in-process (tier 2): its /joint_states and /joy input checks.

A malformed /joint_states of another publisher, stamped a few steps behind the bridge (as the
fault injector stamps them, with the sim time it has seen), is rejected and counted: it is not
a jump back of the sim clock (the path task is not restarted) and, sent right after the bridge's
due sample, it does not displace that sample (every due step gets its /ee_target). A malformed
/joy (NaN, Inf, huge, too few axes or buttons; an empty one is valid: no input yet) is
rejected, counted by reason in /diagnostics and not used.
"""
import time

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import PoseStamped  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from sensor_msgs.msg import JointState, Joy  # noqa: E402

from mm_common import topics  # noqa: E402
from mm_coordinator.coordinator_node import joint_state_needs_check  # noqa: E402
from node_messages import joint_state  # noqa: E402
from spin import spin_until  # noqa: E402

pytestmark = pytest.mark.node

# arm_wrist's start (config/scenarios/arm_wrist.yaml): the IK of its path start
Q0 = [0.0, 0.591297, -3.535496, 0.0, 0.643893, 0.0]
N = 5                                    # publish_every_n: a target every 5 steps of 1 ms


def _stamp(msg, t_ns):
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(t_ns), 1_000_000_000)


def _js(t_ns, q=Q0, names=topics.ARM_JOINT_NAMES):
    return joint_state(t_ns, q, names)


def _malformed(k, t_ns):
    """The fault injector's JointState defects (mm_bringup.faults), in turn."""
    from mm_bringup.faults import DEFECTS, TOPIC_TYPES, malformed_message
    from mm_common.ros.conversions import ns_to_stamp
    typ = TOPIC_TYPES[topics.JOINT_STATES]
    return malformed_message(typ, DEFECTS[typ][k % len(DEFECTS[typ])], ns_to_stamp(t_ns))


def _setup(ctx, **params):
    from mm_coordinator.coordinator_node import CoordinatorNode
    node = CoordinatorNode(context=ctx, parameter_overrides=[Parameter(k, value=v)
                                                             for k, v in params.items()])
    probe = rclpy.create_node('probe', context=ctx)
    got = {'pose': [], 'diag': []}
    probe.create_subscription(PoseStamped, topics.EE_TARGET, got['pose'].append,
                              topics.sensor_qos(1000))
    probe.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, got['diag'].append, 10)
    pubs = {'js': probe.create_publisher(JointState, topics.JOINT_STATES,
                                         topics.sensor_qos(100)),
            'joy': probe.create_publisher(Joy, topics.JOY, topics.sensor_qos(100))}
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    ex.add_node(probe)
    t0 = time.monotonic()
    want_joy = params.get('task') == 'teleop'
    while (pubs['js'].get_subscription_count() == 0
           or (want_joy and pubs['joy'].get_subscription_count() == 0)
           or probe.count_publishers(topics.EE_TARGET) == 0):
        ex.spin_once(timeout_sec=0.05)
        assert time.monotonic() - t0 < 10.0, 'discovery timed out'
    return node, pubs, ex, got


def _diag_values(got):
    for d in reversed(got['diag']):
        for s in d.status:
            if s.name.endswith('coordinator'):
                return {kv.key: kv.value for kv in s.values}
    return {}


def test_which_joint_states_are_checked():
    """Due (a new period) or stamped before the last valid sample: checked; else skipped."""
    assert joint_state_needs_check(10, -1, 0, -1)            # the first sample
    assert joint_state_needs_check(10_000_000, 5_000_000, 2, 1)     # due
    assert joint_state_needs_check(4_000_000, 5_000_000, 0, 1)      # behind: a jump back?
    assert not joint_state_needs_check(6_000_000, 5_000_000, 1, 1)  # same period, forward


def test_injected_joint_states_neither_reset_the_task_nor_displace_the_due_sample(ctx):
    """Lockstep path task (line, a target every N steps): after each of the bridge's samples,
    a malformed one stamped 1 ms before the last due step (behind the bridge, as the injector's
    sim time is; a valid sample stamped so would be a jump back), published before the node
    takes either. Every due step gets exactly one /ee_target at its stamp, sampled from the
    task started at the first state (no clock reset), and every injected sample is counted as
    rejected."""
    from mm_coordinator.coordinator_node import build_task
    from mm_coordinator.params import CoordinatorParams
    prm = dict(task='line', start_xyz_m=[0.55, -0.15005, -0.3], end_xyz_m=[0.55, -0.15005, 0.3],
               orientation_rpy_rad=[-3.141593, 0.841287, -3.141593], speed_mps=0.2,
               accel_mps2=2.0, start_delay_s=0.0, publish_every_n=N)
    node, pubs, ex, got = _setup(ctx, **prm)
    steps = 60
    for k in range(steps + 1):
        t_ns = k * 1_000_000
        pubs['js'].publish(_js(t_ns))
        if k >= N:
            pubs['js'].publish(_malformed(k, (k // N) * N * 1_000_000 - 1_000_000))
        if k % N == 0:        # the lockstep bridge waits for the due step's target
            assert spin_until(ex, lambda: len(got['pose']) == k // N + 1), k
    assert spin_until(ex, lambda: node._health.rejected_count('joint_states') == steps + 1 - N)
    assert node._epochs.resets == 0
    assert node._t0 == 0.0
    stamps = [p.header.stamp.sec * 10**9 + p.header.stamp.nanosec for p in got['pose']]
    assert stamps == [k * 1_000_000 for k in range(0, steps + 1, N)]
    # the targets of the task started at the first state, as in a run without the injection
    M = node._arm.frame_pose(np.array(Q0), 'tool')
    task = build_task(CoordinatorParams(**{k: (tuple(v) if isinstance(v, list) else v)
                                           for k, v in prm.items()}),
                      (M.translation.copy(), M.rotation.copy()))
    for p, t_ns in zip(got['pose'], stamps):
        np.testing.assert_allclose([p.pose.position.x, p.pose.position.y, p.pose.position.z],
                                   task.sample(t_ns / 1e9).p, atol=1e-12)
    h = node._health
    assert sum(h.rejected_count('joint_states', r) for r in
               ('wrong_names', 'wrong_size', 'non_finite', 'out_of_range')) == steps + 1 - N
    node.destroy_node()


def test_a_valid_jump_back_still_restarts_the_task(ctx):
    """The bridge's reset (a valid state stamped before the last one) starts a new epoch."""
    node, pubs, ex, got = _setup(ctx, task='line', publish_every_n=N)
    for k in range(0, 21):
        pubs['js'].publish(_js(k * 1_000_000))
        if k % N == 0:
            assert spin_until(ex, lambda: len(got['pose']) == k // N + 1)
    pubs['js'].publish(_js(0))
    assert spin_until(ex, lambda: len(got['pose']) == 6)
    assert node._epochs.resets == 1 and node._t0 == 0.0
    node.destroy_node()


def _joy(t_ns, axes, buttons):
    m = Joy()
    _stamp(m, t_ns)
    m.axes = [float(a) for a in axes]
    m.buttons = [int(b) for b in buttons]
    return m


def test_malformed_joy_is_rejected_counted_and_not_used(ctx):
    """teleop (axis_linear [1, 0, 4], dead-man button 0): NaN, Inf, huge, 4 axes, no buttons
    are rejected by reason, stored nowhere and start no epoch; an empty /joy and a valid one
    are stored; the counts are in the coordinator's /diagnostics."""
    node, pubs, ex, got = _setup(ctx, task='teleop')
    bad = [([float('nan'), 0, 0, 0, 0], [1], 'non_finite'),
           ([0, float('inf'), 0, 0, 0], [1], 'non_finite'),
           ([0, 1e9, 0, 0, 0], [1], 'out_of_range'),
           ([0, 0.5, 0, 0], [1], 'wrong_size'),
           ([0, 0.5, 0, 0, 0], [], 'wrong_size')]
    for i, (axes, buttons, _) in enumerate(bad):
        # stamped backwards: a valid sample would start a new epoch
        pubs['joy'].publish(_joy((10 - i) * 10_000_000, axes, buttons))
    h = node._health
    assert spin_until(ex, lambda: h.rejected_count('joy') == len(bad))
    for reason in ('non_finite', 'out_of_range', 'wrong_size'):
        assert h.rejected_count('joy', reason) == sum(1 for b in bad if b[2] == reason)
    assert node._joys == {} and node._epochs.resets == 0
    # an empty /joy is no input yet (the bridge's script before its first event): valid, v = 0
    pubs['joy'].publish(_joy(150_000_000, [], []))
    assert spin_until(ex, lambda: 150_000_000 in node._joys)
    pubs['joy'].publish(_joy(200_000_000, [0, 0.5, 0, 0, 0], [1]))
    assert spin_until(ex, lambda: 200_000_000 in node._joys)
    # a joint state makes a tick (no /odom: WAITING_FOR_ODOM), which publishes /diagnostics
    pubs['js'].publish(_js(210_000_000))
    assert spin_until(ex, lambda: 'rejected.joy.wrong_size' in _diag_values(got))
    d = _diag_values(got)
    assert (d['rejected.joy.non_finite'], d['rejected.joy.out_of_range'],
            d['rejected.joy.wrong_size']) == ('2', '1', '2')
    assert d['stale.odom'] == 'True' and d['stale.joy'] == 'False'
    node.destroy_node()


def _odom(t_ns):
    from nav_msgs.msg import Odometry
    m = Odometry()
    _stamp(m, t_ns)
    m.header.frame_id = 'odom'
    m.child_frame_id = 'base_link'
    m.pose.pose.orientation.w = 1.0
    return m


def test_lockstep_world_task_counts_one_reset_with_old_states_queued(ctx):
    """Lockstep goals task (a target per 10 ms /odom): the bridge resets while old-timeline
    joint states wait in the polled reader; the new timeline's /odom and joint state then
    start one new epoch, not two (the queued old states are dropped, not read after the
    /odom's reset), and the due step of the new timeline is answered."""
    from nav_msgs.msg import Odometry
    node, pubs, ex, got = _setup(ctx, task='goals', lockstep_odom_period_s=0.01,
                                 publish_every_n=10,
                                 goals_xyz_m=[3.0, -0.15, 0.75, 3.0, 2.2, 0.85])
    probe = rclpy.create_node('probe_odom', context=ctx)
    ex.add_node(probe)
    odom = probe.create_publisher(Odometry, topics.ODOM, topics.sensor_qos(100))
    t0 = time.monotonic()
    while odom.get_subscription_count() == 0:
        ex.spin_once(timeout_sec=0.05)
        assert time.monotonic() - t0 < 10.0
    q = [0.0001, 0.5678, -3.0851, 0.0, -0.6243, -3.1415]
    for k in range(0, 31):
        pubs['js'].publish(_js(k * 1_000_000, q))
        if k % 10 == 0:
            odom.publish(_odom(k * 1_000_000))
            assert spin_until(ex, lambda: len(got['pose']) == k // 10 + 1), k
    for k in range(31, 36):                      # the old timeline's last states, unread
        pubs['js'].publish(_js(k * 1_000_000, q))
    pubs['js'].publish(_js(0, q))                # the reset: the new timeline's first step
    odom.publish(_odom(0))
    assert spin_until(ex, lambda: len(got['pose']) == 5)
    assert node._epochs.resets == 1
    assert got['pose'][-1].header.stamp.sec == 0 and got['pose'][-1].header.stamp.nanosec == 0
    node.destroy_node()
