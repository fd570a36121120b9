"""The arm_controller node in-process (tier 2): one command per /joint_states, the state vector,
a target in the wrong frame or with NaNs is rejected and counted (the last valid one is used),
a malformed joint state is counted and not answered, /estop holds until false and ~/rearm,
stale inputs are named in /diagnostics, bad parameters refuse."""
import time

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import PoseStamped, TwistStamped  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from mm_common import topics  # noqa: E402
from mm_common.errors import InvalidParameter  # noqa: E402
from mm_common.frames import quat_xyzw_from_matrix  # noqa: E402
from node_messages import joint_state  # noqa: E402
from spin import spin_until  # noqa: E402

pytestmark = pytest.mark.node

Q0 = np.array([0.0, 0.6, -2.9, 0.0, 0.6, 0.0])

# ctx: the rclpy context fixture of tests/conftest.py


def _stamp(msg, t):
    msg.header.stamp.sec = int(t)
    msg.header.stamp.nanosec = int(round((t - int(t)) * 1e9))


def _js(t, q, names=topics.ARM_JOINT_NAMES):
    return joint_state(round(t * 1e9), q, names)


def _command(raw):
    """The torques of a command as the node publishes it (serialized Float64MultiArray)."""
    from rclpy.serialization import deserialize_message
    return list(deserialize_message(raw, Float64MultiArray).data)


def _pose(t, p, R, frame='arm_base'):
    m = PoseStamped()
    _stamp(m, t)
    m.header.frame_id = frame
    m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(v) for v in p)
    x, y, z, w = quat_xyzw_from_matrix(R)
    m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w = \
        float(x), float(y), float(z), float(w)
    return m


def _setup(ctx, **params):
    from mm_arm_ctrl.arm_controller_node import ArmControllerNode
    node = ArmControllerNode(context=ctx,
                             parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])
    probe = rclpy.create_node('probe', context=ctx)
    got = {'cmd': [], 'state': [], 'diag': []}
    probe.create_subscription(Float64MultiArray, topics.ARM_EFFORT_CMD, got['cmd'].append,
                              topics.sensor_qos(100))
    probe.create_subscription(JointState, '/arm_controller/state', got['state'].append,
                              topics.sensor_qos(100))
    probe.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, got['diag'].append, 10)
    pubs = {'js': probe.create_publisher(JointState, topics.JOINT_STATES, topics.sensor_qos(100)),
            'pose': probe.create_publisher(PoseStamped, topics.EE_TARGET, topics.sensor_qos(100)),
            'twist': probe.create_publisher(TwistStamped, topics.EE_TARGET_TWIST,
                                            topics.sensor_qos(100))}
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    ex.add_node(probe)
    t0 = time.monotonic()
    while (pubs['js'].get_subscription_count() == 0 or pubs['pose'].get_subscription_count() == 0
           or node.count_publishers(topics.ARM_EFFORT_CMD) == 0
           or probe.count_subscribers(topics.ARM_EFFORT_CMD) == 0):
        ex.spin_once(timeout_sec=0.05)
        assert time.monotonic() - t0 < 10.0, 'discovery timed out'
    return node, pubs, ex, got


def test_one_command_per_joint_state_and_state_channels(ctx):
    """Each /joint_states gets exactly one finite 6-torque command; state has the documented
    channels; without a target the command is the gravity hold."""
    from mm_arm_ctrl.arm_state import ArmKinematics
    from mm_arm_ctrl.controller import STATE_CHANNELS
    node, pubs, ex, got = _setup(ctx)
    for k in range(5):
        pubs['js'].publish(_js(0.001 * k, Q0))
        assert spin_until(ex, lambda: len(got['cmd']) == k + 1)
    assert len(got['cmd']) == 5
    g = ArmKinematics(payload_mass_kg=0.3, payload_com_m=0.082).gravity(Q0)
    np.testing.assert_allclose(got['cmd'][-1].data, g, atol=1e-6)
    assert spin_until(ex, lambda: len(got['state']) >= 5)
    assert tuple(got['state'][-1].name) == STATE_CHANNELS
    node.destroy_node()


def test_tracks_a_target_and_rejects_wrong_frame(ctx):
    """A target in arm_base is tracked (status OK); one in another frame is refused (hold + ERROR
    diagnostics 'BAD_TARGET'); commands stay finite and within limits."""
    from mm_arm_ctrl.arm_state import ArmKinematics
    from mm_common import puma560_params as P
    node, pubs, ex, got = _setup(ctx)
    kin = ArmKinematics(payload_mass_kg=0.3, payload_com_m=0.082)
    p, R = kin.tool_pose(Q0)
    pubs['pose'].publish(_pose(0.0, p + np.array([0.001, 0, 0]), R))
    time.sleep(0.05)
    ex.spin_once(timeout_sec=0.05)
    pubs['js'].publish(_js(0.001, Q0))
    assert spin_until(ex, lambda: len(got['cmd']) == 1)
    assert spin_until(ex, lambda: len(got['state']) >= 1)
    st = dict(zip(got['state'][-1].name, got['state'][-1].position))
    assert st['task_pos_err_m'] == pytest.approx(0.001, abs=1e-6)
    tau_track = np.array(got['cmd'][-1].data)
    assert not np.allclose(tau_track, kin.gravity(Q0), atol=1e-3)
    pubs['pose'].publish(_pose(0.002, p, R, frame='odom'))
    time.sleep(0.05)
    ex.spin_once(timeout_sec=0.05)
    pubs['js'].publish(_js(0.003, Q0))
    assert spin_until(ex, lambda: len(got['cmd']) == 2)
    tau = np.array(got['cmd'][-1].data)
    assert np.all(np.isfinite(tau)) and np.all(np.abs(tau) <= P.TORQUE_LIMITS_NM)
    # rejected: the target of 0.0 is still tracked (same torque as for it at the same state)
    np.testing.assert_allclose(tau, tau_track, atol=1e-6)
    assert node._status.name == 'TARGET_REJECTED'
    assert node._health.rejected_count('ee_target', 'wrong_frame') == 1
    node._publish_diagnostics(force=True)
    assert spin_until(ex, lambda: any(
        kv.key == 'rejected.ee_target.wrong_frame' and kv.value == '1'
        for d in got['diag'] for s in d.status for kv in s.values))
    node.destroy_node()


def _diag_values(got):
    """The arm controller's newest /diagnostics values as a dict."""
    for d in reversed(got['diag']):
        for s in d.status:
            if s.name.endswith('arm_controller'):
                return {kv.key: kv.value for kv in s.values}
    return {}


def test_malformed_joint_states_are_counted_and_not_answered(ctx):
    """Missing joints, wrong sizes, NaN and huge values: no command, counted by reason; the next
    valid state is answered as usual."""
    node, pubs, ex, got = _setup(ctx)
    pubs['js'].publish(_js(0.0, Q0))
    assert spin_until(ex, lambda: len(got['cmd']) == 1)
    bad = [_js(0.001, Q0[:5], names=topics.ARM_JOINT_NAMES[:5]), _js(0.002, [np.nan] * 6),
           _js(0.003, [1e9] * 6), _js(0.004, Q0, names=['a', 'b', 'c', 'd', 'e', 'f'])]
    m = _js(0.005, Q0)
    m.velocity = [0.0] * 3
    bad.append(m)
    for i, b in enumerate(bad):         # one by one: the node's reader keeps the newest only
        pubs['js'].publish(b)
        assert spin_until(ex, lambda: node._health.rejected_count('joint_states') == i + 1)
    ex.spin_once(timeout_sec=0.1)
    assert len(got['cmd']) == 1
    h = node._health
    assert [h.rejected_count('joint_states', r) for r in
            ('wrong_names', 'non_finite', 'out_of_range', 'wrong_size')] == [2, 1, 1, 1]
    pubs['js'].publish(_js(0.006, Q0))
    assert spin_until(ex, lambda: len(got['cmd']) == 2)
    assert all(np.all(np.isfinite(c.data)) for c in got['cmd'])
    node.destroy_node()


def test_estop_holds_until_false_and_rearm(ctx):
    """/estop true: the next command is the hold (the same as without a target) although a
    target is tracked; a rearm before the false is refused; false + rearm: tracking again."""
    from std_msgs.msg import Bool
    from std_srvs.srv import Trigger
    from mm_arm_ctrl.arm_state import ArmKinematics
    node, pubs, ex, got = _setup(ctx)
    probe = next(n for n in ex.get_nodes() if n.get_name() == 'probe')
    estop = probe.create_publisher(Bool, topics.ESTOP, topics.latched_qos())
    rearm = probe.create_client(Trigger, '/arm_controller/rearm')
    kin = ArmKinematics(payload_mass_kg=0.3, payload_com_m=0.082)
    p, R = kin.tool_pose(Q0)
    pubs['pose'].publish(_pose(0.0, p + np.array([0.01, 0, 0]), R))
    spin_until(ex, lambda: node._targets.newest_complete is not None or False, 0.5)
    k = 0

    def tick():
        nonlocal k
        k += 1
        n = len(got['cmd'])
        pubs['js'].publish(_js(0.001 * k, Q0))
        assert spin_until(ex, lambda: len(got['cmd']) == n + 1)
        return np.array(got['cmd'][-1].data)

    tracking = tick()
    g = kin.gravity(Q0)
    assert not np.allclose(tracking, g, atol=1e-3)
    estop.publish(Bool(data=True))
    assert spin_until(ex, lambda: node._estop.engaged)
    np.testing.assert_allclose(tick(), g, atol=1e-6)    # hold at the pose (at rest: gravity)
    assert node._status.name == 'ESTOP'

    def call():
        fut = rearm.call_async(Trigger.Request())
        assert spin_until(ex, fut.done)
        return fut.result()
    assert rearm.wait_for_service(timeout_sec=5.0)
    r = call()
    assert not r.success and 'still true' in r.message
    np.testing.assert_allclose(tick(), g, atol=1e-6)
    estop.publish(Bool(data=False))
    assert spin_until(ex, lambda: node._estop.release_seen)
    np.testing.assert_allclose(tick(), g, atol=1e-6)    # a false alone does not release
    assert call().success
    assert not np.allclose(tick(), g, atol=1e-3)        # tracking again
    node._publish_diagnostics(force=True)
    assert spin_until(ex, lambda: _diag_values(got).get('estop_rearms') == '1')
    assert _diag_values(got)['estop_refused_rearms'] == '1'
    node.destroy_node()


def test_stale_target_is_named_in_diagnostics_and_recovers(ctx):
    """A target older than target_timeout_s: stale.ee_target True and the hold; a new target:
    False again, tracking."""
    from mm_arm_ctrl.arm_state import ArmKinematics
    node, pubs, ex, got = _setup(ctx, target_timeout_s=0.05)
    kin = ArmKinematics(payload_mass_kg=0.3, payload_com_m=0.082)
    p, R = kin.tool_pose(Q0)
    pubs['pose'].publish(_pose(0.0, p + np.array([0.01, 0, 0]), R))
    time.sleep(0.05)
    ex.spin_once(timeout_sec=0.05)
    for i, t in enumerate((0.01, 0.2)):
        pubs['js'].publish(_js(t, Q0))
        assert spin_until(ex, lambda: len(got['cmd']) == i + 1)
    assert node._status.name == 'STALE_TARGET'
    node._publish_diagnostics(force=True)
    assert spin_until(ex, lambda: _diag_values(got).get('stale.ee_target') == 'True')
    assert 'ee_target' in _diag_values(got)['stale_inputs'].split(',')
    pubs['pose'].publish(_pose(0.2, p + np.array([0.01, 0, 0]), R))
    time.sleep(0.05)
    ex.spin_once(timeout_sec=0.05)
    pubs['js'].publish(_js(0.201, Q0))
    assert spin_until(ex, lambda: len(got['cmd']) == 3)
    assert not node._health.is_stale('ee_target')
    assert node._status.name in ('OK', 'SATURATED')     # tracking (the 1 cm step saturates)
    node.destroy_node()


def test_invalid_parameters_refuse_to_start(ctx):
    """alpha >= beta is refused with InvalidParameter (main_for turns it into exit status 2)."""
    from mm_arm_ctrl.arm_controller_node import ArmControllerNode
    with pytest.raises(InvalidParameter, match='alpha_i_m'):
        ArmControllerNode(context=ctx, parameter_overrides=[Parameter('alpha_i_m', value=0.2)])


def test_lockstep_target_selection_does_not_depend_on_arrival_order(ctx):
    """lockstep_target_period_s 5 ms: each tick uses the newest complete target (pose, twist,
    accel of one stamp) stamped strictly before its joint state, waits for it when it has not
    arrived (no command until then), and gives up after lockstep_target_wait_s (counted).
    The callbacks are called directly: the arrival order is the test's."""
    from geometry_msgs.msg import AccelStamped
    from mm_arm_ctrl.arm_controller_node import ArmControllerNode
    from mm_common.puma560 import Puma560
    node = ArmControllerNode(context=ctx, parameter_overrides=[
        Parameter('lockstep_target_period_s', value=0.005)])
    sent = []
    node._cmd_pub.publish = lambda raw: sent.append(_command(raw))
    M = Puma560.create().frame_pose(Q0, 'tool')

    def target(t):
        tw, ac = TwistStamped(), AccelStamped()
        _stamp(tw, t)
        _stamp(ac, t)
        tw.header.frame_id = ac.header.frame_id = 'arm_base'
        tw.twist.linear.x = 0.1
        return _pose(t, M.translation, M.rotation), tw, ac

    try:
        node._on_joint_states(_js(0.0, Q0))        # before the first target is due: hold at once
        assert len(sent) == 1 and node._target is None
        node._on_joint_states(_js(0.001, Q0))      # needs the target stamped 0: waits
        assert len(sent) == 1
        p, tw, ac = target(0.0)
        node._on_accel(ac)
        node._on_pose(p)
        assert len(sent) == 1                       # twist still missing
        node._on_twist(tw)
        assert len(sent) == 2 and node._target.stamp_s == 0.0
        for t in (0.002, 0.003, 0.004):
            node._on_joint_states(_js(t, Q0))
        assert len(sent) == 5
        p, tw, ac = target(0.005)                   # the reply to js(0.005) arrives before it
        node._on_pose(p)
        node._on_twist(tw)
        node._on_accel(ac)
        node._on_joint_states(_js(0.005, Q0))       # not its own stamp: strictly older only
        assert len(sent) == 6 and node._target.stamp_s == 0.0
        node._on_joint_states(_js(0.006, Q0))
        assert len(sent) == 7 and node._target.stamp_s == 0.005
        for t in (0.007, 0.008, 0.009, 0.010):
            node._on_joint_states(_js(t, Q0))
        node._on_joint_states(_js(0.011, Q0))       # target 0.010 never comes
        assert len(sent) == 11
        node._check_pending()                       # not yet expired
        assert len(sent) == 11
        node._pending_wall -= 1.0
        node._check_pending()
        assert len(sent) == 12 and node._target.stamp_s == 0.005
        assert node._target_waits_expired == 1
        assert all(np.all(np.isfinite(c)) and len(c) == 6 for c in sent)
    finally:
        node.destroy_node()


def test_lockstep_target_wait_expires_on_wall_time_with_sim_time_stopped(ctx):
    """use_sim_time with no /clock (the lockstep bridge waiting for this node): a tick whose
    target never comes is still answered after lockstep_target_wait_s of wall time."""
    from mm_arm_ctrl.arm_controller_node import ArmControllerNode
    from rclpy.executors import SingleThreadedExecutor as Ex
    node = ArmControllerNode(context=ctx, parameter_overrides=[
        Parameter('use_sim_time', value=True), Parameter('lockstep_target_period_s', value=0.005),
        Parameter('lockstep_target_wait_s', value=0.05)])
    sent = []
    node._cmd_pub.publish = lambda raw: sent.append(_command(raw))
    ex = Ex(context=ctx)
    ex.add_node(node)
    try:
        node._on_joint_states(_js(0.001, Q0))       # needs the target stamped 0: never sent
        assert sent == []
        t0 = time.monotonic()
        while not sent and time.monotonic() - t0 < 3.0:
            ex.spin_once(timeout_sec=0.01)
        assert len(sent) == 1 and node._target_waits_expired == 1
        assert np.all(np.isfinite(sent[0]))
    finally:
        ex.remove_node(node)
        node.destroy_node()


def test_clock_jump_back_resets_the_state_and_goes_on(ctx):
    """A simulation reset: /joint_states stamps go back to 0. The node counts the jump, drops
    the old timeline's targets and answers the new states (the gravity hold until a target of
    the new timeline arrives), and an out-of-order malformed sample starts nothing."""
    node, pubs, ex, got = _setup(ctx)
    R = np.diag([1.0, -1.0, -1.0])
    pubs['pose'].publish(_pose(0.0, [0.5, -0.15, 0.0], R))
    assert spin_until(ex, lambda: node._targets.newest_before('pose', 1 << 62) is not None)
    for k in range(1, 4):
        pubs['js'].publish(_js(1.0 + 0.001 * k, Q0))
        assert spin_until(ex, lambda: len(got['cmd']) == k)
    pubs['js'].publish(_js(0.5, [np.nan] * 6))      # rejected: not a jump
    assert spin_until(ex, lambda: node._health.rejected_count('joint_states') == 1)
    assert node._epochs.resets == 0
    pubs['js'].publish(_js(0.0, Q0))
    assert spin_until(ex, lambda: len(got['cmd']) == 4)
    assert node._epochs.resets == 1
    assert abs(node._epochs.last_jump_ns - 1_003_000_000) < 1000
    assert node._targets.newest_before('pose', 1 << 62) is None     # the old target is gone
    from mm_arm_ctrl.arm_state import ArmKinematics
    g = ArmKinematics(payload_mass_kg=0.3, payload_com_m=0.082).gravity(Q0)
    np.testing.assert_allclose(got['cmd'][-1].data, g, atol=1e-6)
    pubs['js'].publish(_js(0.001, Q0))
    assert spin_until(ex, lambda: len(got['cmd']) == 5)
    assert node._epochs.resets == 1
    node.destroy_node()
