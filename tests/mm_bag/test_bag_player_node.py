"""The bag_player node: its parameters and their checks, the refusals of the executable (exit 2
with the reason), and the node in-process (its own rclpy Context) playing after ~/resume in
lockstep with a replying subscriber, /clock from bag time, its rate parameter."""
import os
import subprocess
import time

import pytest

from mm_bag.params import BagPlayerParams
from mm_common.errors import InvalidParameter

from bag_samples import N, T0, write_ours


def test_defaults_and_parameter_checks():
    """Defaults: every topic, /clock at 100 Hz, paused, rate 1, no lockstep; a bad regex,
    non-name topics, a reply topic without the topics it answers or answering a topic that is
    not played are refused naming the parameters."""
    p = BagPlayerParams()
    assert (p.source, p.topics, p.clock_rate_hz, p.start_paused, p.rate, p.reply_topic) == \
        ('', (), 100.0, True, 1.0, '')
    with pytest.raises(InvalidParameter, match='exclude_regex'):
        BagPlayerParams(exclude_regex='((')
    with pytest.raises(InvalidParameter, match='topics must be topic names'):
        BagPlayerParams(topics=('/odom', ''))
    with pytest.raises(InvalidParameter, match='needs reply_after_topics'):
        BagPlayerParams(reply_topic='/cmd_vel')
    with pytest.raises(InvalidParameter, match=r"reply_after_topics \['/joy'\] are not among"):
        BagPlayerParams(topics=('/odom',), reply_topic='/cmd_vel', reply_after_topics=('/joy',))


def test_play_options_of_the_parameters():
    """The node's PlayOptions: topics (None for all), exclude, /clock rate (0: none), lockstep."""
    from mm_bag.bag_player_node import play_options
    o = play_options(BagPlayerParams(topics=('odom', '/scan'), exclude_regex='^/x',
                                     clock_rate_hz=0.0, reply_topic='/cmd_vel',
                                     reply_after_topics=('/odom',), rate=2.0))
    assert (o.topics, o.exclude, o.clock_hz, o.reply_after, o.rate, o.start_paused) == \
        (['/odom', '/scan'], '^/x', None, ['/odom'], 2.0, True)
    assert play_options(BagPlayerParams()).topics is None
    # reply_topic empty: lockstep off, whatever reply_after_topics says (--set can empty a
    # string, not a list)
    assert play_options(BagPlayerParams(reply_after_topics=('/odom',))).reply_after == []


def test_reply_period_and_follow_clock_parameters():
    """reply_period_s reaches the options only with lockstep on; follow_clock gives a follow
    lead and needs clock_rate_hz 0 and no reply_topic (refused naming the parameters)."""
    from mm_bag.bag_player_node import play_options
    o = play_options(BagPlayerParams(reply_topic='/ee_target', reply_after_topics=('/joint_states',),
                                     reply_period_s=0.005))
    assert (o.reply_period, o.follow_lead) == (0.005, None)
    assert play_options(BagPlayerParams(reply_period_s=0.005)).reply_period == 0.0
    o = play_options(BagPlayerParams(follow_clock=True, follow_clock_lead_s=0.1, clock_rate_hz=0.0))
    assert (o.follow_lead, o.clock_hz, o.reply_after) == (0.1, None, [])
    with pytest.raises(InvalidParameter, match='follow_clock needs clock_rate_hz 0'):
        BagPlayerParams(follow_clock=True)
    with pytest.raises(InvalidParameter, match='follow_clock and reply_topic'):
        BagPlayerParams(follow_clock=True, clock_rate_hz=0.0, reply_topic='/cmd_vel',
                        reply_after_topics=('/odom',))


def _refusal(args):
    from mm_bringup.graph import NODES, executable_path
    p = subprocess.run(executable_path(NODES['bag_player']) + ['--ros-args'] + args,
                       capture_output=True, text=True, timeout=60, env=dict(os.environ))
    lines = [ln for ln in p.stderr.splitlines() if ln.startswith('[refusing to start]')]
    return p.returncode, lines


@pytest.mark.node
def test_the_executable_refuses_a_missing_or_unreadable_source(tmp_path, our_bag):
    """No source, a path that does not exist, a file that is not MCAP, a topic the recording
    lacks: exit 2 and one line naming the parameter and the reason."""
    pytest.importorskip('rclpy')
    bad = tmp_path / 'bad.mcap'
    bad.write_text('not a bag')
    cases = [([], 'parameter source is required'),
             (['-p', f'source:={tmp_path / "nope"}'], 'no such file or directory'),
             (['-p', f'source:={bad}'], 'not an MCAP file'),
             (['-p', f'source:={our_bag}', '-p', 'topics:=[/odom]'],
              'parameter topics: /odom not in')]
    for args, reason in cases:
        rc, lines = _refusal(args)
        assert rc == 2 and len(lines) == 1 and reason in lines[0], (args, rc, lines)
        assert lines[0].startswith('[refusing to start] InvalidParameter: bag_player: ')


@pytest.mark.node
def test_node_plays_after_resume_in_lockstep(tmp_path, ctx, shm_janitor):
    """Paused until ~/resume; then each /joint_states waits for the subscriber's reply (here on
    /sim/ground_truth/base_pose): all N arrive in order, N - 1 replies end a wait (none after
    the last message), no timeout; /clock carries bag time; the rate parameter is honoured;
    destroying the node stops playback."""
    import rclpy
    from geometry_msgs.msg import PoseStamped
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from rclpy.qos import QoSProfile
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_srvs.srv import Trigger

    from mm_bag.bag_player_node import BagPlayerNode
    write_ours(tmp_path / 'run')
    node = BagPlayerNode(context=ctx, parameter_overrides=[
        Parameter('source', value=str(tmp_path / 'run')),
        Parameter('topics', value=['/joint_states']),
        Parameter('reply_topic', value='/sim/ground_truth/base_pose'),
        Parameter('reply_after_topics', value=['/joint_states']),
        Parameter('reply_timeout_s', value=5.0), Parameter('rate', value=4.0)])
    probe = rclpy.create_node('bag_player_probe', context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    ex.add_node(probe)
    got, clocks = [], []
    reply = probe.create_publisher(PoseStamped, '/sim/ground_truth/base_pose', 10)

    def on_js(msg):
        got.append(msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec)
        reply.publish(PoseStamped())
    probe.create_subscription(JointState, '/joint_states', on_js, QoSProfile(depth=1))
    probe.create_subscription(Clock, '/clock',
                              lambda m: clocks.append(m.clock.sec * 10**9 + m.clock.nanosec), 10)

    def spin_until(pred, timeout=15.0):
        t_end = time.monotonic() + timeout
        while not pred() and time.monotonic() < t_end:
            ex.spin_once(timeout_sec=0.02)
        return pred()
    try:
        core = node.player.core
        assert core.paused and core.rate == 4.0 and '/clock' not in node.player.publishers
        assert spin_until(lambda: len(clocks) >= 3) and set(clocks) == {T0}   # paused
        cli = probe.create_client(Trigger, '/bag_player/resume')
        assert spin_until(cli.service_is_ready)
        fut = cli.call_async(Trigger.Request())
        assert spin_until(lambda: fut.done() and len(got) == N and core.finished)
        assert got == [T0 + k * 10_000_000 for k in range(N)]
        assert (core.replies, core.reply_timeouts) == (N - 1, 0)
        assert spin_until(lambda: clocks[-1] == T0 + (N - 1) * 10_000_000)
        assert clocks == sorted(clocks)                 # bag time never goes back
    finally:
        shm_janitor.observe([os.getpid()])
        ex.remove_node(node)
        node.destroy_node()
        assert not node.player._play_thread.is_alive()
        ex.shutdown(timeout_sec=1.0)
        probe.destroy_node()


def test_docs_list_every_parameter_with_its_default():
    """docs/mm_bag.md's bag_player table has a row per BagPlayerParams field with its default
    (the README's generated tables do not cover mm_bag)."""
    import dataclasses
    from pathlib import Path
    doc = (Path(__file__).resolve().parents[2] / 'docs' / 'mm_bag.md').read_text()
    for f in dataclasses.fields(BagPlayerParams):
        d = f.default
        shown = ("''" if d == '' else f'{d:g}' if isinstance(d, float) else
                 str(list(d)) if isinstance(d, tuple) else str(d))
        assert f'| `{f.name}` | `{shown}` |' in doc, f.name


@pytest.mark.node
def test_the_executable_plays_and_exits_0_on_sigint(our_bag, shm_janitor):
    """Started unpaused on a bag, it plays (the log's last line counts what it played) and
    exits 0 within 15 s of SIGINT, like every node executable."""
    import signal
    pytest.importorskip('rclpy')
    from mm_bringup.graph import NODES, executable_path
    p = subprocess.Popen(executable_path(NODES['bag_player']) + [
        '--ros-args', '-p', f'source:={our_bag}', '-p', 'start_paused:=false'],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        time.sleep(4.0)
        assert p.poll() is None, p.stdout.read()
        shm_janitor.observe([p.pid])
        os.killpg(p.pid, signal.SIGINT)
        out, _ = p.communicate(timeout=15)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
    assert p.returncode == 0, out
    assert 'played ' in out and 'of ' in out, out
