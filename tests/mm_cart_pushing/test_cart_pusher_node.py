"""The cart_pusher node in-process (tier 2): /estop true -> /wrench_target zero and ds/dt = 0 from
the next tick, the base target at rest; ~/rearm refused before /estop false; after false and the
re-arm the push resumes (F^d nonzero again, ds/dt ramped up from rest). Malformed /wrist_ft,
/scan, /odom and /joint_states (NaN, Inf, wrong frame or names, huge, ranges that do not match the
angles) are rejected by reason, counted in /diagnostics and never stored: the valid sample of the
same stamp is the one used. A clock that jumps back (a bridge reset) resets the node's state."""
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


def _setup(ctx, *overrides):
    from mm_cart_pushing.cart_pusher_node import CartPusherNode
    node = CartPusherNode(context=ctx, parameter_overrides=[
        Parameter('use_lockstep_inputs', value=False), *overrides])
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


def _scan(t, ranges=None):
    """A /scan stamped t, 181 beams over [-pi/2, pi/2] (default: no returns, +inf)."""
    sc = LaserScan()
    _stamp(sc.header, t)
    sc.header.frame_id = topics.LASER_FRAME
    sc.angle_min, sc.angle_max, sc.angle_increment = -math.pi / 2, math.pi / 2, math.pi / 180
    sc.range_min, sc.range_max = 0.05, 8.0
    sc.ranges = [math.inf] * 181 if ranges is None else list(ranges)
    return sc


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
    pubs['scan'].publish(_scan(t))
    ft = WrenchStamped()
    _stamp(ft.header, t)
    ft.header.frame_id = topics.FT_FRAME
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


def test_parse_wrench_stamped_reads_stamp_frame_and_wrench():
    from rclpy.serialization import serialize_message
    from mm_cart_pushing.cart_pusher_node import parse_wrench_stamped
    from mm_common.ros.cdr import CdrError
    for frame in ('ft_sensor', '', 'a_longer_frame_name'):
        m = WrenchStamped()
        _stamp(m.header, 1.25)
        m.header.frame_id = frame
        m.wrench.force.x, m.wrench.torque.z = 3.5, -0.25
        stamp, got_frame, w = parse_wrench_stamped(serialize_message(m))
        assert stamp == 1_250_000_000 and got_frame == frame
        assert w.tolist() == [3.5, 0.0, 0.0, 0.0, 0.0, -0.25]
    data = serialize_message(m)
    with pytest.raises(CdrError):
        parse_wrench_stamped(data[:20])


def test_malformed_inputs_are_rejected_counted_and_never_stored(ctx):
    """Malformed /wrist_ft, /scan, /odom and due /joint_states stamped like the valid ones of
    a tick (as the fault injector's can be): each rejected by reason, counted in /diagnostics,
    not stored, no tick on a rejected joint state; the tick uses the valid samples, and its
    desired force stays finite."""
    from mm_cart_pushing.cart_pusher_node import scan_input, wrist_ft_problem
    node, probe, pubs, ex, got = _setup(ctx)
    bad_ft = []
    for frame, fx in ((topics.FT_FRAME, math.nan), (topics.FT_FRAME, math.inf), ('map', 1.0),
                      (topics.FT_FRAME, 1e9)):
        m = WrenchStamped()
        m.header.frame_id = frame
        m.wrench.force.x = fx
        bad_ft.append(m)
    bad_scans = [_scan(0, [math.nan] * 181), _scan(0, [2.0] * 90), _scan(0, [1e9] * 181),
                 _scan(0)]
    bad_scans[3].header.frame_id = 'map'
    bad_scans.append(_scan(0))
    bad_scans[4].angle_increment = math.inf
    bad_odom = Odometry()
    bad_odom.header.frame_id = topics.WORLD_FRAME
    bad_odom.pose.pose.position.x = math.nan
    bad_js = JointState()
    bad_js.name = [f'fake{i}' for i in range(6)]
    bad_js.position, bad_js.velocity = [0.0] * 6, [0.0] * 6
    h = node._health
    # The node's realtime readers (/joint_states, /odom, /scan) are keep-last 1, so each bad
    # sample is let in before the next sample on its topic can displace it.
    for k in range(1, 5):
        t = 0.005 * k
        for m in bad_ft + [bad_odom]:
            _stamp(m.header, t)
            (pubs['odom'] if m is bad_odom else pubs['ft']).publish(m)
        assert spin_until(ex, lambda: h.rejected_count('odom', 'non_finite') == k)
        js = _inputs(pubs, t)
        assert spin_until(ex, lambda: len(node._scans) >= k and len(node._odom) >= k)
        for i, m in enumerate(bad_scans):
            _stamp(m.header, t)
            pubs['scan'].publish(m)
            n_scan = (k - 1) * len(bad_scans) + i + 1
            assert spin_until(ex, lambda: h.rejected_count('scan') == n_scan)
        for m in bad_ft:                       # after the valid sample too
            pubs['ft'].publish(m)
        n = node._ticks
        _stamp(bad_js.header, t)
        pubs['js'].publish(bad_js)             # due, wrong names: no tick
        # the node's realtime readers are keep-last 1: let it take the bad one first
        assert spin_until(ex, lambda: h.rejected_count('joint_states', 'wrong_names') == k)
        assert node._ticks == n
        pubs['js'].publish(js)
        assert spin_until(ex, lambda: node._ticks > n), f'no tick at {t}'
    h = node._health
    assert spin_until(ex, lambda: h.rejected_count('joint_states', 'wrong_names') == 4)
    assert node._ticks == 4 and h.rejected_count('odom', 'non_finite') == 4
    assert all(np.all(np.isfinite(v)) for v in node._odom.values())
    assert spin_until(ex, lambda: h.rejected_count('scan') == 4 * len(bad_scans))
    # /wrist_ft is polled at the ticks: the last ones published are taken here
    assert spin_until(ex, lambda: (node._poll_ft(), h.rejected_count('wrist_ft'))[1]
                      == 4 * 2 * len(bad_ft))
    assert h.rejected_count('wrist_ft', 'non_finite') == 16
    assert h.rejected_count('wrist_ft', 'wrong_frame') == 8
    assert h.rejected_count('wrist_ft', 'out_of_range') == 8
    assert (h.rejected_count('scan', 'non_finite'), h.rejected_count('scan', 'wrong_size'),
            h.rejected_count('scan', 'out_of_range'), h.rejected_count('scan', 'wrong_frame')
            ) == (8, 4, 4, 4)
    # stored: only the valid samples (zero wrench, scans of 181 beams with no return)
    assert node._ft and all(np.all(w == 0.0) for w in node._ft.values())
    assert node._scans and all(r.size == 181 and np.all(np.isinf(r)) and np.all(np.isfinite(a))
                               for r, a in node._scans.values())
    d = node._health_values()
    assert d['rejected.wrist_ft.wrong_frame'] == 8 and d['rejected.scan.wrong_size'] == 4
    assert d['rejected.joint_states.wrong_names'] == 4 and 'stale.joint_states' not in d
    assert d['rejected_total'] == 4 * (2 * len(bad_ft) + len(bad_scans) + 2)
    assert not d['stale.wrist_ft'] and not d['stale.odom']
    spin_until(ex, lambda: len(got['wrench']) > 0, timeout=2.0)
    assert got['wrench'] and all(math.isfinite(m.wrench.force.x) and
                                 math.isfinite(m.wrench.force.y) for m in got['wrench'])
    # the pure checks the node calls
    assert wrist_ft_problem('ft_sensor', np.zeros(6)) is None
    assert wrist_ft_problem('', np.array([1e9, 0, 0, 0, 0, 0])) == 'out_of_range'
    assert scan_input(_scan(0))[0] is None and scan_input(bad_scans[1]) == ('wrong_size', None)
    node.destroy_node()
    probe.destroy_node()


def test_a_clock_jump_back_resets_the_estimate_and_the_push(ctx):
    """Inputs stamped 5-60 ms, then again from 5 ms (the bridge reset): one clock reset, the
    old timeline's stamped inputs and tick gone, a new core (s back at 0), ticking on the new
    timeline; the e-stop state is kept."""
    node, probe, pubs, ex, got = _setup(ctx)

    def tick(t):
        js = _inputs(pubs, t)
        spin_until(ex, lambda: False, timeout=0.02)     # /odom, /scan, /wrist_ft first
        n = node._ticks
        pubs['js'].publish(js)
        assert spin_until(ex, lambda: node._ticks > n), f'no tick at {t}'

    for k in range(1, 13):
        tick(0.005 * k)
    old_core = node._core
    assert node._epochs.resets == 0 and node._last_tick_ns == 60_000_000
    tick(0.005)
    assert node._epochs.resets == 1
    assert abs(node._epochs.last_jump_ns - 55_000_000) <= 1_000_000
    assert node._core is not old_core and node._last_tick_ns == 5_000_000
    assert max(node._odom) <= 5_000_000 and max(node._scans) <= 5_000_000
    tick(0.010)                                          # the new timeline goes on
    assert node._epochs.resets == 1 and node._last_tick_ns == 10_000_000
    assert node._epochs.diagnostics()['clock_resets'] == 1
    assert not node._estop.engaged
    node.destroy_node()
    probe.destroy_node()


def _publish_and_spin(pubs, ex, node, t, expect_tick):
    js = _inputs(pubs, t)
    spin_until(ex, lambda: False, timeout=0.02)         # /odom, /scan, /wrist_ft first
    n = node._ticks
    pubs['js'].publish(js)
    ticked = spin_until(ex, lambda: node._ticks > n, timeout=0.3 if expect_tick else 0.1)
    assert ticked == expect_tick, f'{t}: tick {ticked}, expected {expect_tick}'


def test_realtime_ticks_on_the_first_state_of_each_tick_period(ctx):
    """Without lockstep inputs a tick period (5 steps) is ticked on by its first valid
    /joint_states, due step or not (a busy pusher that missed the due sample does not skip the
    period), and only once; a skipped output tick is made up by the next tick."""
    node, probe, pubs, ex, got = _setup(ctx)
    _publish_and_spin(pubs, ex, node, 0.005, True)       # period 1
    _publish_and_spin(pubs, ex, node, 0.007, False)      # period 1 again
    _publish_and_spin(pubs, ex, node, 0.012, True)       # period 2, not a due step
    _publish_and_spin(pubs, ex, node, 0.014, False)
    assert node._last_tick_ns == 12_000_000
    # outputs on periods 1, 3, 5, ... (the tick before each /odom stamp), as in lockstep
    assert spin_until(ex, lambda: len(got['wrench']) >= 1)
    assert [m.header.stamp.nanosec for m in got['wrench']] == [5_000_000]
    # period 3 is skipped: period 4, the next tick of the pair (3, 4), gives the outputs
    _publish_and_spin(pubs, ex, node, 0.021, True)       # period 4
    assert spin_until(ex, lambda: len(got['wrench']) >= 2)
    assert got['wrench'][-1].header.stamp.nanosec == 21_000_000
    node.destroy_node()
    probe.destroy_node()


def test_polled_joint_states_tick_at_the_poll_period(ctx):
    """joint_states_poll_period_s > 0 (what mm-scenario sets in realtime): /joint_states is read
    by polling, the newest sample of a new tick period ticks; a lockstep pusher refuses it."""
    from mm_common.errors import InvalidParameter
    node, probe, pubs, ex, _got = _setup(ctx, Parameter('joint_states_poll_period_s', value=0.005))
    assert node._js_reader is not None
    for k, t in enumerate((0.005, 0.010, 0.015)):
        js = _inputs(pubs, t)
        spin_until(ex, lambda: False, timeout=0.02)
        pubs['js'].publish(js)
        assert spin_until(ex, lambda: node._ticks == k + 1, timeout=1.0), t
    assert node._last_tick_ns == 15_000_000
    node.destroy_node()
    probe.destroy_node()
    with pytest.raises(InvalidParameter, match='use_lockstep_inputs false'):
        from mm_cart_pushing.params import CartPusherParams
        CartPusherParams(joint_states_poll_period_s=0.005)
