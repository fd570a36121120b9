"""Playing a bag into the ROS graph: a thin node around :class:`mm_bag.player.PlayerCore`.

:class:`BagPlayer` is the library entry point (the CLI's ``mm-bag play`` and a scenario runner use
it)::

    with BagPlayer('runs/smoke', PlayOptions(rate=2.0, clock_hz=100.0)) as p:
        p.start()
        p.wait()

The node (default name ``mm_bag_player``) has one publisher per played topic, created with the
recorded type (resolved from the stored schema name, e.g. ``sensor_msgs/msg/JointState``) and the
QoS of :func:`mm_bag.player.playback_qos`; it publishes the recorded CDR bytes as they are
(``Publisher.publish(bytes)``, no deserialization). With ``clock_hz`` it publishes /clock
(rosgraph_msgs/Clock, bag time) from a wall timer, and the recorded /clock topic is not played.

With ``follow_lead`` (``mm-bag play --follow-clock [LEAD]``) it publishes no /clock: it subscribes
to the graph's /clock (a simulation's) and plays each message once that time plus the lead reaches
its log time (:meth:`mm_bag.player.PlayerCore.follow`; before the first /clock the start point
counts as the time, so the first LEAD seconds go out at once); the recorded /clock is not played.
Its publishers are matched (``match_wait_s``) as soon as it starts, before those go out.

While paused with ``clock_hz``, /clock keeps being published at the frozen bag time, so nodes on
sim time see time stand still, not a stalled player: the player logs a warning when it pauses
and every ``paused_notice_s`` while paused (bag time, messages left, how to resume), and
:meth:`BagPlayer.state` says ``paused`` (the ``bag_player`` node publishes it on /diagnostics).

Controls: services ``~/pause``, ``~/resume``, ``~/toggle_paused``, ``~/play_next``,
``~/is_paused`` (std_srvs/srv/Trigger) and the parameter ``rate`` (double, > 0; ``ros2 param set
/mm_bag_player rate 2.0``).

With ``node=`` the player puts its publishers, services, timer and ``rate`` parameter on a node
the caller owns (the ``bag_player`` executable, :mod:`mm_bag.bag_player_node`) and spins nothing
itself: ``start(spin=False)``, the caller's executor spins the node and destroys it.
"""
from __future__ import annotations

import threading
import time
from typing import Callable

from .bag import Bag
from .export import message_class
from .player import OptionError, PlayerCore, PlayItem, PlayOptions, playback_qos

NODE_NAME = 'mm_bag_player'


def qos_profile(q: dict):
    """A :func:`mm_bag.player.playback_qos` dict -> rclpy QoSProfile."""
    from rclpy.duration import Duration
    from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                           ReliabilityPolicy)
    enums = {'history': HistoryPolicy, 'reliability': ReliabilityPolicy,
             'durability': DurabilityPolicy, 'liveliness': LivelinessPolicy}
    kwargs = {}
    for k, v in q.items():
        if k in enums:
            kwargs[k] = enums[k][v.upper()]
        elif k in ('deadline', 'lifespan', 'liveliness_lease_duration'):
            if v['sec'] or v['nsec']:
                kwargs[k] = Duration(seconds=v['sec'], nanoseconds=v['nsec'])
        elif k == 'depth':
            kwargs[k] = int(v)
        elif k == 'avoid_ros_namespace_conventions':
            kwargs[k] = bool(v)
    kwargs.setdefault('depth', 10)
    return QoSProfile(**kwargs)


class BagPlayer:
    """Plays a bag into the graph from its own threads (executor and playback).

    Args:
        bag: a :class:`mm_bag.bag.Bag` or a path (file, run directory, rosbag2 directory).
        options: :class:`mm_bag.player.PlayOptions`.
        context: the rclpy Context (default: the global one; must be initialized).
        node_name: the node's name.
        log: where notes go (unknown types, QoS choices); default: the node's logger.
        clock: the core's clock (tests).
        node: an existing node to play from (``context`` and ``node_name`` are then not
            used); the caller spins and destroys it. A ``rate`` parameter it already declares
            is used as the rate (``options.rate`` otherwise).
        match_wait_s: before the first message of a topic, wait up to this long [s, wall]
            until its publisher has matched every subscription the graph shows for the topic
            (a subscriber discovered but not yet matched would miss the message); 0: no wait.
        paused_notice_s: while paused with ``clock_hz``, repeat the "paused" warning this
            often [s, wall] (it is also logged at each pause).

    Topics whose type is not installed are reported and skipped (:attr:`skipped`).
    """

    def __init__(self, bag, options: PlayOptions | None = None, context=None,
                 node_name: str = NODE_NAME, log: Callable[[str], None] | None = None,
                 clock=None, node=None, match_wait_s: float = 0.0,
                 paused_notice_s: float = 10.0):
        from rclpy.node import Node
        from rclpy.parameter import Parameter
        from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
        from std_srvs.srv import Trigger

        self.bag = bag if isinstance(bag, Bag) else Bag(bag)
        self.options = options or PlayOptions()
        self._own_node = node is None
        self.node = Node(node_name, context=context) if node is None else node
        self._log = log or (lambda text: self.node.get_logger().info(text))
        self.skipped: dict[str, str] = {}
        self.qos: dict[str, tuple[dict, str]] = {}
        self.publishers = {}
        self._types = {}
        opts = self.options
        for t in self.bag.topics.values():
            if opts.clock_hz is not None and t.topic == '/clock':
                self.skipped[t.topic] = 'replaced by --clock'
                continue
            if opts.follow_lead is not None and t.topic == '/clock':
                self.skipped[t.topic] = 'following the graph\'s /clock'
                continue
            try:
                self._types[t.topic] = message_class(t.type)
            except (ImportError, AttributeError, ValueError) as exc:
                self.skipped[t.topic] = f'type {t.type or "(none)"} is not installed ({exc})'
                self._log(f'{t.topic}: {self.skipped[t.topic]}; not played')
        self.core = PlayerCore(self.bag.messages, opts, clock=clock,
                               bag_start_ns=self.bag.start_ns, skip_topics=self.skipped)
        for topic in sorted({i.source for i in self.core.items}):
            out = opts.remap.get(topic, topic)
            q, why = playback_qos(out, self.bag.topics[topic].qos,
                                  opts.qos_overrides.get(out, opts.qos_overrides.get(topic)))
            self.qos[out] = (q, why)
            self.publishers[out] = self.node.create_publisher(self._types[topic], out,
                                                              qos_profile(q))
        self._clock_pub = None
        self._clock_timer = None
        if opts.clock_hz is not None:
            from rosgraph_msgs.msg import Clock
            from rclpy.qos import QoSProfile
            self._clock_msg = Clock()
            self._clock_pub = self.node.create_publisher(Clock, '/clock', QoSProfile(depth=1))
            self._clock_timer = self.node.create_timer(1.0 / opts.clock_hz, self.publish_clock)
            self._paused_notice_s = float(paused_notice_s)
            self._paused_since: float | None = None
            self._paused_told = 0.0
            from rclpy.clock import Clock as RclClock, ClockType
            self._pause_timer = self.node.create_timer(
                0.25, self._pause_notice, clock=RclClock(clock_type=ClockType.STEADY_TIME))
        if opts.follow_lead is not None:
            from rosgraph_msgs.msg import Clock
            from rclpy.qos import QoSProfile
            self._follow_sub = self.node.create_subscription(
                Clock, '/clock', lambda m: self.core.follow(
                    m.clock.sec * 1_000_000_000 + m.clock.nanosec), QoSProfile(depth=10))

        if self.node.has_parameter('rate'):
            rate = self.node.get_parameter('rate').value
            if not self.core.set_rate(rate):
                raise OptionError(f'rate must be a positive number, got {rate!r}')
        else:
            self.node.declare_parameter('rate', float(opts.rate), ParameterDescriptor(
                description='playback rate (bag time per wall time), > 0'))

        def on_params(params):
            for p in params:
                if p.name == 'rate':
                    v = p.value
                    if p.type_ not in (Parameter.Type.DOUBLE, Parameter.Type.INTEGER) or \
                            not self.core.set_rate(float(v)):
                        return SetParametersResult(successful=False,
                                                   reason='rate must be a number > 0')
            return SetParametersResult(successful=True)
        self.node.add_on_set_parameters_callback(on_params)

        def trigger(fn):
            def cb(_req, resp):
                resp.success, resp.message = fn()
                return resp
            return cb
        srv = self.node.create_service
        self._services = [
            srv(Trigger, '~/pause', trigger(lambda: (self.core.pause(), 'paused'))),
            srv(Trigger, '~/resume', trigger(lambda: (self.core.resume(), 'running'))),
            srv(Trigger, '~/toggle_paused', trigger(
                lambda: (True, 'paused' if self.core.toggle_paused() else 'running'))),
            srv(Trigger, '~/is_paused', trigger(
                lambda: (self.core.paused, 'paused' if self.core.paused else 'running'))),
            srv(Trigger, '~/play_next', trigger(self._play_next_srv)),
        ]
        self._executor = None
        self._spin_thread = None
        self._play_thread = None
        self.error: BaseException | None = None
        self.done = threading.Event()
        self._closing = threading.Event()
        self._match_wait_s = float(match_wait_s)
        self._matched: set[str] = set()

    # --- publishing ------------------------------------------------------------------------
    def publish(self, item: PlayItem) -> None:
        pub = self.publishers[item.topic]
        if item.topic not in self._matched:
            self._wait_matched(item.topic, pub)
        pub.publish(item.data)

    def _wait_matched(self, topic: str, pub) -> None:
        t_end = time.monotonic() + self._match_wait_s
        while self._match_wait_s > 0 and time.monotonic() < t_end \
                and pub.get_subscription_count() < self.node.count_subscribers(topic) \
                and not self._closing.is_set():
            time.sleep(0.005)
        self._matched.add(topic)

    def publish_clock(self) -> None:
        if self._clock_pub is None:
            return
        ns = self.core.bag_now_ns()
        self._clock_msg.clock.sec, self._clock_msg.clock.nanosec = divmod(ns, 1_000_000_000)
        self._clock_pub.publish(self._clock_msg)

    def state(self) -> str:
        """``waiting`` (not started, or following and no /clock yet), ``paused``,
        ``awaiting_reply``, ``finished`` or ``playing``."""
        c = self.core
        if c.finished:
            return 'finished'
        if c.paused:
            return 'paused'
        if c._anchor_wall is None or (c.following and c.external_ns is None):
            return 'waiting'
        return 'awaiting_reply' if c.awaiting is not None else 'playing'

    def paused_text(self) -> str:
        st = self.core.status()
        return (f'playback paused at bag time {st["bag_time_ns"] / 1e9:.3f} s '
                f'({st["published"]}/{st["total"]} messages played): /clock stays at that time, '
                'so nodes on sim time see time stand still; ~/resume (or space) continues, '
                '~/play_next (or s) steps')

    def _pause_notice(self) -> None:
        """While paused with /clock published: warn at the pause and every paused_notice_s."""
        now = time.monotonic()
        if not (self.core.paused and not self.core.finished and self.core._anchor_wall is not None):
            self._paused_since = None
            return
        if self._paused_since is None:
            self._paused_since = now
        elif now - self._paused_told < self._paused_notice_s:
            return
        self._paused_told = now
        self.node.get_logger().warn(self.paused_text())

    def play_next(self) -> PlayItem | None:
        """While paused: publish the next message; returns it (None when playing or done)."""
        item = self.core.play_next()
        if item is not None:
            self.publish(item)
            self.publish_clock()
        return item

    def _play_next_srv(self):
        item = self.play_next()
        if item is None:
            return False, 'not paused' if not self.core.paused else 'no message left'
        return True, f'{item.topic} at {item.log_time}'

    def set_rate(self, rate: float) -> bool:
        """Change the rate (also the ``rate`` parameter); False unless rate > 0."""
        from rclpy.parameter import Parameter
        ok = self.core.set_rate(rate)
        if ok:
            self.node.set_parameters([Parameter('rate', Parameter.Type.DOUBLE, float(rate))])
        return ok

    # --- threads ---------------------------------------------------------------------------
    def start(self, spin: bool = True) -> None:
        """Start playing in a thread (and spin the node in another unless ``spin`` is False,
        for a caller whose executor spins :attr:`node`)."""
        from rclpy.executors import SingleThreadedExecutor
        if spin and self._executor is None:
            self._executor = SingleThreadedExecutor(context=self.node.context)
            self._executor.add_node(self.node)
            self._spin_thread = threading.Thread(target=self._spin, name='mm-bag-spin',
                                                 daemon=True)
            self._spin_thread.start()
        self.publish_clock()
        self._play_thread = threading.Thread(target=self._play, name='mm-bag-play', daemon=True)
        self._play_thread.start()

    def _spin(self) -> None:
        from rclpy.executors import ExternalShutdownException
        try:
            while self.node.context.ok() and not self._closing.is_set():
                self._executor.spin_once(timeout_sec=0.05)
        except (ExternalShutdownException, RuntimeError):
            pass
        except BaseException as exc:  # noqa: BLE001 - reported by wait()
            self.error = exc

    def _play(self) -> None:
        try:
            if self.core.following:
                # before the followed clock runs: a late match would hold the first messages
                # back while the simulation waits for them
                for topic, pub in self.publishers.items():
                    self._wait_matched(topic, pub)
            self.core.run(self.publish)
        except BaseException as exc:  # noqa: BLE001 - reported by wait()
            self.error = exc
        finally:
            self.publish_clock()
            self.done.set()

    def wait(self, timeout: float | None = None) -> bool:
        """Wait for the end of playback (never with ``loop``); True when it ended."""
        ended = self.done.wait(timeout)
        if self.error is not None:
            raise RuntimeError(f'playback failed: {self.error}') from self.error
        return ended

    def stop(self) -> None:
        self.core.stop()
        if self._play_thread is not None:
            self._play_thread.join()
        else:
            self.done.set()

    def close(self) -> None:
        """Stop, and destroy the node unless it was given (the caller shuts its context
        down)."""
        self.stop()
        self._closing.set()
        if self._spin_thread is not None:
            self._spin_thread.join()
        if self._executor is not None:
            self._executor.shutdown(timeout_sec=1.0)
            self._executor = None
        if self._own_node:
            self.node.destroy_node()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def play(bag, options: PlayOptions | None = None, context=None, **kwargs) -> BagPlayer:
    """Play ``bag`` to the end (blocking; never returns with ``loop``); returns the closed
    player (its core holds what was published)."""
    with BagPlayer(bag, options, context=context, **kwargs) as p:
        p.start()
        p.wait()
    return p
