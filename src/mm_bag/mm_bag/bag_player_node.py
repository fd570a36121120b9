"""The ``bag_player`` node: plays a recording into the graph, as a scenario's clock source.

A thin node around :class:`mm_bag.player_node.BagPlayer` on this node (its publishers of the
played topics with their recorded types and QoS, /clock from bag time at ``clock_rate_hz``, the
``~/pause``, ``~/resume``, ``~/toggle_paused``, ``~/is_paused``, ``~/play_next`` services and the
``rate`` parameter), spun by :func:`mm_common.ros.node_main.main_for`'s executor. Parameters:
:class:`mm_bag.params.BagPlayerParams`. It starts paused by default; the scenario runner calls
``/bag_player/resume`` once every node is up (docs/mm_bag.md, "The bag_player node"). With
``follow_clock`` it plays on the graph's /clock (a simulation's) instead of its own bag time.

/diagnostics (1 Hz, wall): level WARN with message ``paused`` while paused (the /clock it
publishes then stands still), ``waiting`` before it starts or the followed /clock arrives, OK
``playing`` / ``awaiting_reply`` / ``finished``; values bag time, messages played and left,
rate, replies and reply timeouts.

A missing or unreadable ``source``, or ``topics`` the recording does not have, refuse the start
(exit 2, one line naming the file and what is wrong).
"""
from __future__ import annotations

from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from mm_common.errors import InvalidParameter
from mm_common.ros.diagnostics import DiagnosticsPublisher, Status
from mm_common.ros.node_main import main_for
from mm_common.ros.params import declare_parameters

from .bag import Bag, BagError
from .params import BagPlayerParams
from .player import OptionError, PlayOptions
from .player_node import BagPlayer

NAME = 'bag_player'
#: Before a topic's first message: the longest wait [s, wall] for its publisher to match every
#: subscription the graph shows (:class:`~mm_bag.player_node.BagPlayer` ``match_wait_s``).
MATCH_WAIT_S = 2.0


def play_options(p: BagPlayerParams) -> PlayOptions:
    """The :class:`~mm_bag.player.PlayOptions` of a parameter set."""
    return PlayOptions(rate=p.rate, topics=list(p.topics) or None,
                       exclude=p.exclude_regex or None,
                       clock_hz=p.clock_rate_hz if p.clock_rate_hz > 0 else None,
                       start_paused=p.start_paused,
                       reply_after=list(p.reply_after_topics) if p.reply_topic else [],
                       reply_timeout=p.reply_timeout_s,
                       reply_period=p.reply_period_s if p.reply_topic else 0.0,
                       follow_lead=p.follow_clock_lead_s if p.follow_clock else None)


def open_source(p: BagPlayerParams, who: str = NAME) -> Bag:
    """The recording of ``p.source``, checked against ``p.topics``.

    Raises:
        InvalidParameter: no source given, the source cannot be read (the reason names the
            file), it holds no message, or it lacks one of ``topics`` (lists the ones it has).
    """
    if not p.source:
        raise InvalidParameter(f'{who}: parameter source is required (an .mcap file, a run '
                               'directory or a rosbag2 directory)')
    try:
        bag = Bag(p.source)
    except BagError as exc:
        raise InvalidParameter(f'{who}: parameter source = {p.source!r}: {exc}') from exc
    if not bag.messages:
        raise InvalidParameter(f'{who}: parameter source = {p.source!r}: the recording holds '
                               'no message')
    lockstep = (('reply_after_topics', p.reply_after_topics), ('reply_topic', (p.reply_topic,))
                ) if p.reply_topic else ()
    for name, wanted in (('topics', p.topics), *lockstep):
        missing = [t for t in wanted if ('/' + t.lstrip('/')) not in bag.topics]
        if missing:
            raise InvalidParameter(f'{who}: parameter {name}: {", ".join(missing)} not in '
                                   f'{p.source}; it has {", ".join(sorted(bag.topics))}')
    return bag


class PlayerStatus(Status):
    WAITING = ('WARN', 'waiting')
    PAUSED = ('WARN', 'paused')
    PLAYING = ('OK', 'playing')
    AWAITING_REPLY = ('OK', 'awaiting_reply')
    FINISHED = ('OK', 'finished')


class BagPlayerNode(Node):
    """Plays ``source`` from a playback thread; the executor serves the controls."""

    def __init__(self, **kwargs):
        super().__init__(NAME, **kwargs)
        self.params = declare_parameters(self, BagPlayerParams)
        bag = open_source(self.params, self.get_name())
        try:
            opts = play_options(self.params)
        except OptionError as exc:
            raise InvalidParameter(f'{self.get_name()}: {exc}') from exc
        self.player = BagPlayer(bag, opts, node=self, match_wait_s=MATCH_WAIT_S)
        if self.params.reply_topic:
            self._subscribe_reply(bag, '/' + self.params.reply_topic.lstrip('/'))
        for text in bag.problems:
            self.get_logger().warn(f'{text}')
        n = len(self.player.core.items)
        st = self.player.core.status()
        self.get_logger().info(
            f'{self.params.source}: {n} messages on {len(self.player.publishers)} topics, '
            f'{st["duration_s"]:.3f} s of bag time, rate {self.player.core.rate:g}'
            + (', paused (call ~/resume)' if self.player.core.paused else ''))
        self._diag = DiagnosticsPublisher(self, 'mm_bag', rate_hz=1.0)
        self.create_timer(1.0, self._publish_diagnostics,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.player.start(spin=False)

    def _publish_diagnostics(self) -> None:
        st = self.player.core.status()
        state = self.player.state()
        self._diag.publish(PlayerStatus[state.upper()], {
            'bag_time_s': st['bag_time_ns'] / 1e9, 'played': st['published'],
            'left': st['total'] - st['published'], 'rate': st['rate'],
            'replies': st['replies'], 'reply_timeouts': st['reply_timeouts'],
            'following_clock': st['following']}, force=True)

    def _subscribe_reply(self, bag: Bag, topic: str) -> None:
        """Lockstep playback: each message on ``topic`` (its recorded type and QoS) lets
        bag time run on (:meth:`mm_bag.player.PlayerCore.reply`)."""
        from .export import message_class
        from .player import playback_qos
        from .player_node import qos_profile
        info = bag.topics[topic]
        try:
            cls = message_class(info.type)
        except (ImportError, AttributeError, ValueError) as exc:
            raise InvalidParameter(f'{self.get_name()}: parameter reply_topic = {topic!r}: type '
                                   f'{info.type} is not installed ({exc})') from exc
        q, _ = playback_qos(topic, info.qos)
        core = self.player.core
        self.create_subscription(cls, topic, lambda _data: core.reply(), qos_profile(q),
                                 raw=True)
        self.get_logger().info(f'lockstep: after each message of '
                               f'{", ".join(core.opts.reply_after)} wait for {topic} (at most '
                               f'{core.opts.reply_timeout:g} s)')

    def destroy_node(self):
        player = getattr(self, 'player', None)
        if player is not None:
            player.close()          # stops the playback thread; the node is ours to destroy
            st = player.core.status()
            self.get_logger().info(
                f'played {st["published"]} of {st["total"]} messages to bag time '
                f'{st["elapsed_s"]:.3f} s' + (f'; replies {st["replies"]}, reply timeouts '
                                              f'{st["reply_timeouts"]}'
                                              if self.params.reply_topic else ''))
        return super().destroy_node()


main = main_for(BagPlayerNode)
