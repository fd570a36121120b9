"""The player over DDS (rclpy, FastDDS, this run's ROS_DOMAIN_ID): a subscriber in the same test
receives the recorded messages in order with their types and QoS, remapped; /clock from the
recording; the pause/resume/toggle_paused/play_next services and the ``rate`` parameter."""
import os
import time

import pytest

rclpy = pytest.importorskip('rclpy')

from geometry_msgs.msg import PoseStamped  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Bool  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

from bag_samples import END, N, T0, write_ours  # noqa: E402
from mm_bag.player import PlayOptions  # noqa: E402
from mm_bag.player_node import BagPlayer  # noqa: E402

pytestmark = pytest.mark.node

# ctx: the rclpy context fixture of tests/conftest.py; shm_janitor: tests/mm_bag/conftest.py

GIZMO = ('/gizmo', 'acme_msgs/msg/Gizmo', b'\x00\x01\x00\x00\x05\x00\x00\x00', T0)


def _stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


class Probe:
    """A subscriber node with its own executor, destroyed on exit."""

    def __init__(self, ctx):
        self.node = rclpy.create_node('mm_bag_probe', context=ctx)
        self.ex = SingleThreadedExecutor(context=ctx)
        self.ex.add_node(self.node)
        self.got = {}

    def sub(self, cls, topic, qos=None):
        self.got[topic] = []
        self.node.create_subscription(cls, topic, self.got[topic].append,
                                      qos or QoSProfile(depth=1000))

    def spin_until(self, pred, timeout=10.0, what='condition'):
        t_end = time.monotonic() + timeout
        while time.monotonic() < t_end:
            if pred():
                return
            self.ex.spin_once(timeout_sec=0.02)
        raise AssertionError(f'timed out waiting for {what}')

    def call(self, srv_type, name, request=None):
        client = self.node.create_client(srv_type, name)
        try:
            self.spin_until(lambda: client.service_is_ready(), what=f'service {name}')
            fut = client.call_async(request or srv_type.Request())
            self.spin_until(fut.done, what=f'{name} response')
            return fut.result()
        finally:
            self.node.destroy_client(client)

    def close(self):
        self.ex.shutdown(timeout_sec=1.0)
        self.node.destroy_node()


@pytest.fixture
def probe(shm_janitor, ctx):
    p = Probe(ctx)
    try:
        yield p
    finally:
        shm_janitor.observe([os.getpid()])     # this process's FastDDS segments, for cleanup
        p.close()


@pytest.fixture
def bag_dir(tmp_path):
    write_ours(tmp_path / 'run', raw=[GIZMO])
    return tmp_path / 'run'


def _matched(player, probe, topics):
    return all(player.publishers[t].get_subscription_count() > 0 for t in topics)


def test_plays_in_order_with_types_qos_and_remap(bag_dir, ctx, probe):
    """Start paused, wait for discovery, resume at rate 4: every /joint_states message in order,
    poses on the remapped topic, the latched /estop to a transient-local subscriber; the
    unknown type is reported and skipped."""
    notes = []
    opts = PlayOptions(rate=4.0, start_paused=True,
                       remap={'/sim/ground_truth/base_pose': '/replayed/pose'})
    with BagPlayer(bag_dir, opts, context=ctx, log=notes.append) as player:
        assert '/gizmo' in player.skipped and any('/gizmo' in n for n in notes)
        assert player.qos['/estop'][0]['durability'] == 'transient_local'
        assert player.qos['/joint_states'][0]['durability'] == 'volatile'
        probe.sub(JointState, '/joint_states')
        probe.sub(PoseStamped, '/replayed/pose')
        probe.sub(Bool, '/estop', QoSProfile(depth=1,
                                             durability=DurabilityPolicy.TRANSIENT_LOCAL))
        player.start()
        probe.spin_until(lambda: _matched(player, probe, ['/joint_states', '/replayed/pose',
                                                         '/estop']), what='discovery')
        t0 = time.monotonic()
        player.core.resume()
        probe.spin_until(lambda: len(probe.got['/joint_states']) == N
                         and len(probe.got['/replayed/pose']) == N // 5
                         and probe.got['/estop'], what='all messages')
        assert player.wait(5.0)
        elapsed = time.monotonic() - t0
    js = probe.got['/joint_states']
    assert all(isinstance(m, JointState) for m in js)
    assert [_stamp_ns(m) for m in js] == [T0 + k * 10_000_000 for k in range(N)]
    assert js[7].position[0] == pytest.approx(0.07) and list(js[7].name) == ['joint1', 'joint2']
    assert [m.pose.position.x for m in probe.got['/replayed/pose']] == pytest.approx(
        [0.5 * k for k in range(N // 5)])
    assert probe.got['/estop'][0].data is True
    # 0.49 s of bag time at rate 4: about 0.12 s of wall time (generous upper bound: CI load)
    assert 0.1 <= elapsed < 3.0


def test_clock_publishes_the_recorded_time(bag_dir, ctx, probe):
    """--clock: /clock carries bag time (from the recording's first message on, never past its
    end), the recorded /clock topic is not played alongside it."""
    probe.sub(Clock, '/clock')
    opts = PlayOptions(rate=2.0, clock_hz=100.0, start_paused=True)
    with BagPlayer(bag_dir, opts, context=ctx, log=lambda _: None) as player:
        assert player.skipped['/clock'] == 'replaced by --clock'
        assert '/clock' not in player.publishers
        player.start()
        probe.spin_until(lambda: len(probe.got['/clock']) >= 3, what='/clock while paused')
        paused = {m.clock.sec * 10**9 + m.clock.nanosec for m in probe.got['/clock']}
        assert paused == {T0}
        player.core.resume()
        assert player.wait(10.0)
        probe.spin_until(lambda: probe.got['/clock'] and (
            probe.got['/clock'][-1].clock.sec * 10**9
            + probe.got['/clock'][-1].clock.nanosec) == END, what='the last /clock')
    times = [m.clock.sec * 10**9 + m.clock.nanosec for m in probe.got['/clock']]
    assert times == sorted(times) and times[0] == T0 and times[-1] == END
    assert len(set(times)) > 5                  # advanced at 100 Hz over ~0.25 s of wall time


def test_services_pause_resume_play_next_and_rate(bag_dir, ctx, probe):
    """~/play_next publishes exactly one message while paused; ~/is_paused, ~/resume,
    ~/pause, ~/toggle_paused change the state; the rate parameter accepts > 0 only."""
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter
    probe.sub(JointState, '/joint_states')
    opts = PlayOptions(topics=['/joint_states'], start_paused=True, rate=0.5)
    with BagPlayer(bag_dir, opts, context=ctx, log=lambda _: None) as player:
        player.start()
        probe.spin_until(lambda: _matched(player, probe, ['/joint_states']), what='discovery')
        name = '/mm_bag_player'
        r = probe.call(Trigger, f'{name}/is_paused')
        assert r.success and r.message == 'paused'
        for k in range(3):
            r = probe.call(Trigger, f'{name}/play_next')
            assert r.success and r.message.startswith('/joint_states at ')
        probe.spin_until(lambda: len(probe.got['/joint_states']) == 3, what='3 stepped')
        time.sleep(0.3)
        probe.ex.spin_once(timeout_sec=0.05)
        assert len(probe.got['/joint_states']) == 3          # nothing else while paused

        def set_rate(v):
            req = SetParameters.Request()
            req.parameters = [Parameter('rate', value=v).to_parameter_msg()]
            return probe.call(SetParameters, f'{name}/set_parameters', req).results[0]
        assert not set_rate(-1.0).successful and player.core.rate == 0.5
        assert set_rate(20.0).successful and player.core.rate == 20.0

        r = probe.call(Trigger, f'{name}/toggle_paused')
        assert r.success and r.message == 'running' and not player.core.paused
        r = probe.call(Trigger, f'{name}/play_next')
        assert not r.success and r.message == 'not paused'
        r = probe.call(Trigger, f'{name}/pause')
        assert r.success and player.core.paused
        r = probe.call(Trigger, f'{name}/resume')
        assert r.success and not player.core.paused
        assert player.wait(10.0)
        probe.spin_until(lambda: len(probe.got['/joint_states']) == N, what='the rest')
    js = probe.got['/joint_states']
    assert [_stamp_ns(m) for m in js] == [T0 + k * 10_000_000 for k in range(N)]


def test_command_line_play(shm_janitor, bag_dir, capsys):
    """``mm-bag play`` in-process (its own context): the QoS lines, every selected message
    published, exit 0; the unknown type is reported."""
    from mm_bag.cli import main
    assert main(['play', str(bag_dir), '-r', '20', '--topics', '/joint_states', '/gizmo',
                 '--disable-keyboard-controls']) == 0
    err = capsys.readouterr().err
    assert '/joint_states: reliable, volatile, keep_last 10 (recorded)' in err
    assert '/gizmo: type acme_msgs/msg/Gizmo is not installed' in err
    assert f'published {N} messages' in err


def test_command_line_play_of_a_rosbags_bag(shm_janitor, rosbags_bag, capsys):
    """A rosbag2 directory written by rosbags plays the same (its QoS from the channels)."""
    from mm_bag.cli import main
    assert main(['play', str(rosbags_bag), '-r', '20', '--disable-keyboard-controls']) == 0
    err = capsys.readouterr().err
    assert '/estop: reliable, transient_local, keep_last 10 (recorded)' in err
    assert f'published {2 * N + N // 5 + 1} messages' in err


def test_paused_with_clock_is_said_while_clock_stands_still(bag_dir, ctx, probe):
    """Paused with --clock: /clock keeps coming at the frozen bag time, and the player says so
    (a warning naming the pause and the bag time, repeated while paused; state() 'paused')."""
    probe.sub(Clock, '/clock')
    warned = []
    opts = PlayOptions(clock_hz=100.0, start_paused=True)
    with BagPlayer(bag_dir, opts, context=ctx, log=lambda _: None,
                   paused_notice_s=0.3) as player:
        player.node.get_logger().warn = warned.append
        player.start()
        probe.spin_until(lambda: len(probe.got['/clock']) >= 3 and len(warned) >= 2,
                         what='/clock and two pause warnings')
        assert player.state() == 'paused'
        assert {m.clock.sec * 10**9 + m.clock.nanosec for m in probe.got['/clock']} == {T0}
        assert 'playback paused at bag time' in warned[0] and 'stand still' in warned[0]
        assert f'0/{len(player.core.items)} messages played' in warned[0]
        player.core.resume()
        assert player.wait(10.0) and player.state() == 'finished'
        n = len(warned)
        time.sleep(0.6)
        assert len(warned) == n                 # no pause warning once playing


def test_follow_clock_plays_on_the_graphs_clock(bag_dir, ctx, probe):
    """--follow-clock 0.05: before a /clock arrives the first 50 ms play (from the start
    point); then each /joint_states (10 ms apart) once the newest /clock + 50 ms reaches its
    log time; the recorded /clock is not played."""
    probe.sub(JointState, '/joint_states')
    clock_pub = probe.node.create_publisher(Clock, '/clock', 10)
    opts = PlayOptions(topics=['/joint_states', '/clock'], follow_lead=0.05)
    with BagPlayer(bag_dir, opts, context=ctx, log=lambda _: None) as player:
        assert player.skipped['/clock'] == "following the graph's /clock"
        probe.spin_until(lambda: player.node.count_subscribers('/clock') > 0
                         and _matched(player, probe, ['/joint_states']), what='discovery')
        player.start()
        probe.spin_until(lambda: len(probe.got['/joint_states']) == 6, what='T0 .. T0 + 50 ms')
        assert player.state() == 'waiting'

        def tick(t_ns):
            m = Clock()
            m.clock.sec, m.clock.nanosec = divmod(t_ns, 10**9)
            clock_pub.publish(m)
        tick(T0)
        probe.spin_until(lambda: len(probe.got['/joint_states']) == 6, what='up to T0 + 50 ms')
        time.sleep(0.3)
        probe.ex.spin_once(timeout_sec=0.05)
        assert len(probe.got['/joint_states']) == 6
        tick(T0 + 100_000_000)
        probe.spin_until(lambda: len(probe.got['/joint_states']) == 16, what='up to +150 ms')
        tick(END)
        assert player.wait(10.0)
        probe.spin_until(lambda: len(probe.got['/joint_states']) == N, what='the rest')
    assert [_stamp_ns(m) for m in probe.got['/joint_states']] == \
        [T0 + k * 10_000_000 for k in range(N)]


def test_truncated_file_plays_its_readable_part(tmp_path, shm_janitor, capsys):
    """A recording cut inside a chunk (the writer died): ``mm-bag play`` warns with the file, what is
    wrong and where, plays every message that was read and exits 0."""
    from mm_bag.bag import Bag
    from mm_bag.cli import main
    f = write_ours(tmp_path / 'run')
    d = f.parent
    data = f.read_bytes()
    f.write_bytes(data[:int(len(data) * 0.4)])       # inside a chunk of the data section
    (d / 'metadata.yaml').unlink()
    bag = Bag(f)
    assert bag.problems and 0 < len(bag.messages)
    readable = sum(1 for m in bag.messages if m.topic == '/joint_states')
    assert 0 < readable < N
    assert main(['play', str(f), '-r', '20', '--topics', '/joint_states',
                 '--disable-keyboard-controls']) == 0
    err = capsys.readouterr().err
    assert f'warning: {f}: truncated' in err and 'at byte offset' in err
    assert f'published {readable} messages' in err
