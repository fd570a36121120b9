"""The player core with a fake clock: timing, rate, pause/resume/step, loop, start offset,
playback duration, delay, topic filters, remapping, QoS choice and the overrides file."""
import pytest

from mm_bag.bag import BagMessage
from mm_bag.player import (DEFAULT_QOS, FakeClock, OptionError, PlayerCore, PlayOptions,
                           load_qos_overrides, parse_remap, playback_qos, selected, status_line)

S = 1_000_000_000


def _bag():
    """/a every 100 ms from 10 s to 10.9 s, /b at 10.25 s and 10.75 s, /c/x at 10.5 s."""
    msgs = [BagMessage(10 * S + k * S // 10, '/a', b'a%d' % k) for k in range(10)]
    msgs += [BagMessage(10 * S + 250_000_000, '/b', b'b0'),
             BagMessage(10 * S + 750_000_000, '/b', b'b1'),
             BagMessage(10 * S + 500_000_000, '/c/x', b'c0')]
    return sorted(msgs, key=lambda m: m.log_time)


def _run(core, clock):
    """Play to the end on the fake clock; [(clock time, topic, data)]."""
    out = []
    core.run(lambda item: out.append((round(clock.now(), 6), item.topic, item.data)))
    return out


def test_messages_are_published_at_their_recorded_offsets():
    clock = FakeClock(100.0)
    core = PlayerCore(_bag(), PlayOptions(), clock)
    out = _run(core, clock)
    assert [d for _, _, d in out] == [m.data for m in _bag()]
    assert [t - 100.0 for t, _, _ in out] == pytest.approx(
        [(m.log_time - 10 * S) / S for m in _bag()], abs=1e-6)
    assert core.finished and core.published == 13
    clock.advance(10.0)
    assert core.bag_now_ns() == 10 * S + 900_000_000       # bag time stops at the last message


@pytest.mark.parametrize('rate', [0.5, 2.0, 10.0])
def test_rate_scales_the_timing(rate):
    clock = FakeClock()
    out = _run(PlayerCore(_bag(), PlayOptions(rate=rate), clock), clock)
    assert out[-1][0] == pytest.approx(0.9 / rate, abs=1e-6)
    assert len(out) == 13


def test_delay_start_offset_and_duration():
    """--delay waits (wall), --start-offset skips the first 0.3 s of the bag, then
    --playback-duration plays 0.4 s of bag time: /a at 10.3..10.7 s and /c/x at 10.5 s (/b at
    10.25 s is before the offset, at 10.75 s after the end)."""
    clock = FakeClock()
    opts = PlayOptions(delay=2.0, start_offset=0.3, playback_duration=0.4)
    out = _run(PlayerCore(_bag(), opts, clock), clock)
    assert [d for _, _, d in out] == [b'a3', b'a4', b'a5', b'c0', b'a6', b'a7']
    assert out[0][0] == pytest.approx(2.0, abs=1e-6)          # the delay, then at once
    assert out[-1][0] == pytest.approx(2.4, abs=1e-6)


def test_start_offset_counts_from_the_bag_start_over_every_topic():
    """bag_start_ns (the first message of any topic) anchors the offset, not the first played
    message."""
    clock = FakeClock()
    core = PlayerCore(_bag(), PlayOptions(topics=['/b'], start_offset=0.5), clock,
                      bag_start_ns=10 * S)
    out = _run(core, clock)
    assert [d for _, _, d in out] == [b'b1'] and out[0][0] == pytest.approx(0.25, abs=1e-6)


def test_loop_starts_over():
    clock = FakeClock()
    core = PlayerCore(_bag(), PlayOptions(loop=True, topics=['/b']), clock)
    got = []

    def publish(item):
        got.append((round(clock.now(), 6), item.data))
        if len(got) == 6:
            core.stop()
    core.run(publish)
    assert [d for _, d in got] == [b'b0', b'b1'] * 3
    # bag time starts at the bag's first message (10 s, on /a): /b at 0.25 and 0.75 s; each
    # loop starts over from 10 s right after the last message
    assert [t for t, _ in got] == pytest.approx([0.25, 0.75, 1.0, 1.5, 1.75, 2.25], abs=1e-6)
    assert core.loops == 3 and not core.finished


def test_pause_resume_and_step():
    """Paused: bag time stops and nothing is due; play_next hands out the next message and moves
    bag time to it; resume continues from there without skipping."""
    clock = FakeClock()
    core = PlayerCore(_bag(), PlayOptions(topics=['/a']), clock)
    core.start()
    assert [i.data for i in core.poll()] == [b'a0']
    clock.advance(0.15)
    assert [i.data for i in core.poll()] == [b'a1']
    core.pause()
    t_paused = core.bag_now_ns()
    clock.advance(5.0)
    assert core.poll() == [] and core.bag_now_ns() == t_paused
    assert core.time_to_next() is None
    assert core.play_next().data == b'a2'
    assert core.bag_now_ns() == 10 * S + 200_000_000
    assert core.play_next().data == b'a3'
    core.resume()
    assert core.play_next() is None                   # only while paused
    assert core.time_to_next() == pytest.approx(0.1)
    clock.advance(0.1)
    assert [i.data for i in core.poll()] == [b'a4']
    assert core.toggle_paused() is True and core.toggle_paused() is False
    st = core.status()
    assert st['published'] == 5 and not st['paused']
    assert status_line(st).startswith('[RUNNING]  Bag Time 10.400000000')


def test_set_rate_keeps_bag_time():
    clock = FakeClock()
    core = PlayerCore(_bag(), PlayOptions(topics=['/a']), clock)
    core.start()
    clock.advance(0.5)
    before = core.bag_now_ns()
    assert core.set_rate(4.0)
    assert core.bag_now_ns() == before
    clock.advance(0.1)
    assert core.bag_now_ns() == before + 400_000_000
    for bad in (0, -1.0, float('nan'), float('inf')):
        assert not core.set_rate(bad)
    assert core.rate == 4.0


def test_step_through_to_the_end_while_paused():
    clock = FakeClock()
    core = PlayerCore(_bag(), PlayOptions(topics=['/b'], start_paused=True), clock)
    core.start()
    clock.advance(10)
    assert core.poll() == []
    assert [core.play_next().data, core.play_next().data] == [b'b0', b'b1']
    assert core.finished and core.play_next() is None


def test_filters_and_remap():
    opts = PlayOptions(topics=['/a'], regex='^/c/', exclude='x$',
                       remap=parse_remap(['/a:=/renamed', 'b:=/bb']))
    assert selected('/a', opts) and not selected('/b', opts) and not selected('/c/x', opts)
    assert selected('/c/y', opts)
    clock = FakeClock()
    out = _run(PlayerCore(_bag(), opts, clock), clock)
    assert {t for _, t, _ in out} == {'/renamed'} and len(out) == 10
    everything_but_a = PlayOptions(exclude='^/a$', remap={'/b': '/bb'})
    out = _run(PlayerCore(_bag(), everything_but_a, clock), clock)
    assert [t for _, t, _ in out] == ['/bb', '/c/x', '/bb']


def test_skip_topics_and_empty_selection():
    clock = FakeClock()
    core = PlayerCore(_bag(), PlayOptions(), clock, skip_topics={'/a', '/b'})
    assert [i.topic for i in core.items] == ['/c/x']
    empty = PlayerCore(_bag(), PlayOptions(topics=['/none']), clock)
    assert empty.finished and _run(empty, clock) == []


@pytest.mark.parametrize('kwargs', [{'rate': 0}, {'rate': -2}, {'start_offset': -1},
                                    {'delay': -0.5}, {'clock_hz': 0}, {'exclude': '('},
                                    {'topics': ['']}])
def test_bad_options(kwargs):
    with pytest.raises(OptionError):
        PlayOptions(**kwargs)
    with pytest.raises(OptionError):
        parse_remap(['a=b'])


def test_negative_duration_plays_to_the_end():
    assert PlayOptions(playback_duration=-1).playback_duration is None


def test_qos_choice():
    """Recorded offers that agree are kept (history is local: keep last 10); disagreeing or
    missing offers give rosbag2's default, transient local for /tf_static; an override wins."""
    latched = {'reliability': 'reliable', 'durability': 'transient_local', 'history': 'keep_last',
               'depth': 1}
    q, why = playback_qos('/estop', [latched, dict(latched)])
    assert (q['reliability'], q['durability'], q['depth'], why) == (
        'reliable', 'transient_local', 10, 'recorded')
    q, _ = playback_qos('/x', [{'reliability': 2, 'durability': 2}])     # rmw enum integers
    assert (q['reliability'], q['durability']) == ('best_effort', 'volatile')
    q, why = playback_qos('/x', [latched, dict(latched, reliability='best_effort')])
    assert q == DEFAULT_QOS and 'disagree' in why
    assert playback_qos('/x', None) == (DEFAULT_QOS, 'default (none recorded)')
    assert playback_qos('/tf_static', None)[0]['durability'] == 'transient_local'
    q, why = playback_qos('/estop', [latched], {'reliability': 'best_effort', 'depth': 3})
    assert (q['reliability'], q['durability'], q['depth'], why) == (
        'best_effort', 'volatile', 3, 'override')


def test_qos_overrides_file(tmp_path):
    f = tmp_path / 'qos.yaml'
    f.write_text('/joint_states:\n  reliability: best_effort\n  history: keep_last\n  depth: 5\n'
                 'tf_static:\n  durability: TRANSIENT_LOCAL\n  deadline:\n    sec: 1\n'
                 '    nsec: 500\n')
    o = load_qos_overrides(f)
    assert o == {'/joint_states': {'reliability': 'best_effort', 'history': 'keep_last',
                                   'depth': 5},
                 '/tf_static': {'durability': 'transient_local',
                                'deadline': {'sec': 1, 'nsec': 500}}}
    for bad, what in (('/a: {speed: 3}\n', 'unknown QoS policy'),
                      ('/a: {depth: -1}\n', 'depth'),
                      ('/a: {lifespan: 5}\n', 'lifespan'),
                      ('- a\n', 'mapping'), ('/a: [1]\n', 'mapping')):
        f.write_text(bad)
        with pytest.raises(OptionError, match=what):
            load_qos_overrides(f)


def test_reply_after_holds_bag_time_until_the_reply_or_the_timeout():
    """Lockstep playback: after a /odom message bag time stays put until reply() (a second
    reply changes nothing) or reply_timeout clock seconds (counted); then it runs on from
    where it stopped, never backwards."""
    msgs = [BagMessage(0, '/odom', b'o0'), BagMessage(10_000_000, '/scan', b's0'),
            BagMessage(10_000_000, '/odom', b'o1'), BagMessage(20_000_000, '/odom', b'o2')]
    clock = FakeClock()
    core = PlayerCore(msgs, PlayOptions(reply_after=['odom'], reply_timeout=0.5), clock)
    core.start()
    assert [i.data for i in core.poll()] == [b'o0']
    clock.advance(0.1)
    assert core.poll() == [] and core.bag_now_ns() == 0         # waiting for the reply
    assert core.reply() and not core.reply()
    assert core.replies == 1 and core.awaiting is None
    clock.advance(0.01)
    assert [i.data for i in core.poll()] == [b's0', b'o1']       # stops after the /odom
    t_wait = core.bag_now_ns()
    clock.advance(0.4)
    assert core.poll() == [] and core.bag_now_ns() == t_wait
    clock.advance(0.2)                                            # 0.6 s > reply_timeout
    assert core.poll() == [] and core.reply_timeouts == 1
    assert core.bag_now_ns() == t_wait
    clock.advance(0.01)
    assert [i.data for i in core.poll()] == [b'o2'] and core.finished
    assert core.status()['reply_timeouts'] == 1


def test_reply_after_runs_at_the_reply_pace():
    """A reply given at once (in publish) plays everything at the recorded timing (the last
    message ends playback, nothing waits after it); the timeout must be positive."""
    msgs = [BagMessage(k * 10_000_000, '/odom', b'%d' % k) for k in range(5)]
    clock = FakeClock()
    core = PlayerCore(msgs, PlayOptions(reply_after=['/odom']), clock)
    out = []
    core.run(lambda item: (out.append(round(clock.now(), 6)), core.reply()))
    assert out == pytest.approx([0.0, 0.01, 0.02, 0.03, 0.04])
    assert core.replies == 4 and core.reply_timeouts == 0
    with pytest.raises(OptionError, match='reply timeout'):
        PlayOptions(reply_timeout=0.0)


def test_reply_wait_starts_after_the_whole_instant():
    """The wait begins once every message of the reply_after message's log time is out,
    whichever order the instant's topics were recorded in."""
    msgs = [BagMessage(0, '/odom', b'o0'), BagMessage(0, '/scan', b's0'),
            BagMessage(0, '/ft', b'f0'), BagMessage(10_000_000, '/odom', b'o1')]
    clock = FakeClock()
    core = PlayerCore(msgs, PlayOptions(reply_after=['/odom']), clock)
    core.start()
    clock.advance(0.02)
    assert [i.data for i in core.poll()] == [b'o0', b's0', b'f0']
    assert core.awaiting is not None and core.poll() == []
    assert core.reply()
    assert [i.data for i in core.poll()] == [b'o1'] and core.finished


def test_reply_period_waits_only_on_its_grid():
    """reply_period 5 ms on a 1 kHz stream: a wait after the samples stamped 0, 5, 10 ms only
    (four of every five samples play at the recorded timing without a reply)."""
    msgs = [BagMessage(k * 1_000_000, '/joint_states', b'%d' % k) for k in range(11)]
    clock = FakeClock()
    core = PlayerCore(msgs, PlayOptions(reply_after=['/joint_states'], reply_period=0.005,
                                        reply_timeout=1.0), clock)
    waits = []

    def publish(item):
        if core.awaiting is not None:
            waits.append(int(item.data))
            core.reply()
    core.run(publish)
    assert waits == [0, 5] and core.replies == 2 and core.reply_timeouts == 0
    assert core.published == 11 and core.finished       # the last (10 ms) ends playback
    for bad in (-0.001, float('nan')):
        with pytest.raises(OptionError, match='reply period'):
            PlayOptions(reply_period=bad)


def test_follow_plays_up_to_the_external_clock_plus_the_lead():
    """Follow mode: before the first external time the first lead seconds play (the start
    point + lead); then every message up to external + lead, in order; an older external time
    changes nothing; bag time never passes the end; pausing holds messages back and resuming
    releases those due."""
    msgs = [BagMessage(k * 20_000_000, '/joy', b'%d' % k) for k in range(6)]   # 0..100 ms
    clock = FakeClock()
    core = PlayerCore(msgs, PlayOptions(follow_lead=0.03), clock)
    core.start()
    clock.advance(5.0)
    assert [i.data for i in core.poll()] == [b'0', b'1']                # up to 0 + 30 ms
    assert core.poll() == [] and core.time_to_next() is None
    assert core.follow(0) and core.poll() == []
    assert core.follow(10_000_000) and [i.data for i in core.poll()] == [b'2']
    assert not core.follow(5_000_000) and core.bag_now_ns() == 40_000_000
    core.pause()
    assert core.follow(60_000_000) and core.poll() == []
    core.resume()
    assert core.time_to_next() == 0.0
    assert [i.data for i in core.poll()] == [b'3', b'4']
    assert core.follow(500_000_000) and [i.data for i in core.poll()] == [b'5']
    assert core.finished and core.bag_now_ns() == 100_000_000
    for bad, what in ((dict(follow_lead=-1.0), 'follow lead'),
                      (dict(follow_lead=0.0, reply_after=['/joy']), 'exclude each other'),
                      (dict(follow_lead=0.0, clock_hz=100.0), 'cannot publish'),
                      (dict(follow_lead=0.0, loop=True), 'loop')):
        with pytest.raises(OptionError, match=what):
            PlayOptions(**bad)
    assert not PlayerCore(msgs, PlayOptions(), clock).follow(0)        # not following
