"""The player's core, ROS-free: which messages play, on which topic, when, with which QoS.

:class:`PlayerCore` maps a clock (wall time, or a fake clock in tests) to *bag time*: bag time
starts at the bag's first message plus ``start_offset`` and advances at ``rate`` times the clock once
``delay`` has passed; a message is due when bag time reaches its log time. Pausing freezes bag
time, resuming continues from where it stopped (no message is skipped), a rate change keeps the
current bag time, ``play_next`` (while paused) hands out the next message and moves bag time to it.
``playback_duration`` ends playback at ``begin + duration`` (bag time); ``loop`` starts over from
``begin`` after the last message. The ROS node (:mod:`.player_node`) only publishes what the core
hands out and publishes :meth:`PlayerCore.bag_now_ns` on /clock.

``reply_after`` (lockstep playback, as the lockstep bridge waits for /cmd_vel after /odom): after
handing out a message of one of these topics and every further message of the same log time (one
instant of the recording goes out whole, whatever order its topics were recorded in), bag time
stays where it is until :meth:`PlayerCore.reply` is called (the node calls it on a message of its
reply topic) or ``reply_timeout`` clock seconds passed (counted in
:attr:`PlayerCore.reply_timeouts`); then it runs on from there at ``rate``. With
``reply_period`` > 0 only the ``reply_after`` messages whose log time is a multiple of it start a
wait (a node that ticks on every n-th sample of a stream answers only those).

``follow_lead`` (not None: follow an external clock): bag time is the newest time handed to
:meth:`PlayerCore.follow` (e.g. the /clock of a simulation the recorded stream is played into),
until the first one the start point, plus ``follow_lead``: the messages of the first
``follow_lead`` seconds go out at once, so a simulation starting at the recording's start time
finds them there at its first step. Rate, delay and reply waits do not apply; pausing holds the
messages back (on resuming, those due go out at once).
"""
from __future__ import annotations

import math
import re
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

import yaml

from .bag import BagMessage


class OptionError(ValueError):
    """An invalid playback option (the command line exits 2)."""


@dataclass
class PlayOptions:
    """Playback options, named after ``ros2 bag play``'s (see docs/mm_bag.md)."""

    rate: float = 1.0
    loop: bool = False
    topics: list[str] | None = None          # exact names; None: every topic
    regex: str | None = None                 # topics matching it (with ``topics``: either)
    exclude: str | None = None               # topics matching it are not played
    remap: dict[str, str] = field(default_factory=dict)
    start_offset: float = 0.0                # [s] from the bag's first message
    playback_duration: float | None = None   # [s] of bag time; None: to the end
    delay: float = 0.0                       # [s, wall] before the first message
    clock_hz: float | None = None            # publish /clock at this rate [Hz, wall]
    start_paused: bool = False
    qos_overrides: dict[str, dict] = field(default_factory=dict)
    reply_after: list[str] = field(default_factory=list)   # recorded topics: wait for a reply
    reply_timeout: float = 0.5               # [s, wall] longest wait for one reply
    reply_period: float = 0.0                # [s] > 0: only reply_after log times on this grid
    follow_lead: float | None = None         # [s] follow an external clock, this far ahead

    def __post_init__(self):
        if not (isinstance(self.rate, (int, float)) and math.isfinite(self.rate)
                and self.rate > 0):
            raise OptionError(f'rate must be a positive number, got {self.rate}')
        if self.start_offset < 0:
            raise OptionError(f'start offset must be >= 0, got {self.start_offset}')
        if self.delay < 0:
            raise OptionError(f'delay must be >= 0, got {self.delay}')
        if self.playback_duration is not None and self.playback_duration < 0:
            self.playback_duration = None        # rosbag2: a negative duration plays to the end
        if self.clock_hz is not None and not self.clock_hz > 0:
            raise OptionError(f'clock rate must be > 0 Hz, got {self.clock_hz}')
        for name in ('regex', 'exclude'):
            pattern = getattr(self, name)
            if pattern is not None:
                try:
                    re.compile(pattern)
                except re.error as exc:
                    raise OptionError(f'{name} {pattern!r}: {exc}') from exc
        self.remap = {normalize_topic(k): normalize_topic(v) for k, v in self.remap.items()}
        if self.topics is not None:
            self.topics = [normalize_topic(t) for t in self.topics]
        self.reply_after = [normalize_topic(t) for t in self.reply_after]
        if not self.reply_timeout > 0:
            raise OptionError(f'reply timeout must be > 0 s, got {self.reply_timeout}')
        if not (math.isfinite(self.reply_period) and self.reply_period >= 0):
            raise OptionError(f'reply period must be >= 0 s, got {self.reply_period}')
        if self.follow_lead is not None:
            if not (math.isfinite(self.follow_lead) and self.follow_lead >= 0):
                raise OptionError(f'follow lead must be >= 0 s, got {self.follow_lead}')
            if self.reply_after:
                raise OptionError('following an external clock and waiting for replies '
                                  '(reply_after) exclude each other')
            if self.clock_hz is not None:
                raise OptionError('following an external clock, the player cannot publish '
                                  '/clock itself (clock rate must be unset)')
            if self.loop:
                raise OptionError('following an external clock excludes loop')


def normalize_topic(name: str) -> str:
    name = str(name).strip()
    if not name or name == '/':
        raise OptionError(f'invalid topic name {name!r}')
    return name if name.startswith('/') else '/' + name


def parse_remap(rules: Sequence[str]) -> dict[str, str]:
    """``['/a:=/b', 'c:=/d']`` -> ``{'/a': '/b', '/c': '/d'}``."""
    out = {}
    for rule in rules or ():
        if ':=' not in rule:
            raise OptionError(f'remap {rule!r}: expected FROM:=TO')
        src, dst = rule.split(':=', 1)
        out[normalize_topic(src)] = normalize_topic(dst)
    return out


def selected(topic: str, opts: PlayOptions) -> bool:
    """Whether ``topic`` (its recorded name) plays: ``--topics``/``--regex`` choose (all when
    neither is given), ``--exclude`` removes."""
    if opts.topics is not None or opts.regex is not None:
        chosen = (opts.topics is not None and topic in opts.topics) or (
            opts.regex is not None and re.search(opts.regex, topic) is not None)
        if not chosen:
            return False
    if opts.exclude is not None and re.search(opts.exclude, topic):
        return False
    return True


# --- QoS -------------------------------------------------------------------------------------
#: rosbag2's playback default (its Rosbag2QoS: rmw's default profile, keep last 10).
DEFAULT_QOS = {'history': 'keep_last', 'depth': 10, 'reliability': 'reliable',
               'durability': 'volatile'}
#: Topics played transient local when the bag stores no QoS for them.
LATCHED_TOPICS = frozenset({'/tf_static'})
_POLICY_VALUES = {
    'history': {'keep_last', 'keep_all', 'system_default'},
    'reliability': {'reliable', 'best_effort', 'system_default'},
    'durability': {'volatile', 'transient_local', 'system_default'},
    'liveliness': {'automatic', 'manual_by_topic', 'system_default'},
}
_DURATIONS = ('deadline', 'lifespan', 'liveliness_lease_duration')
_QOS_KEYS = set(_POLICY_VALUES) | set(_DURATIONS) | {'depth', 'avoid_ros_namespace_conventions'}


_RMW_ENUMS = {   # rmw's integer values of each policy
    'history': {0: 'system_default', 1: 'keep_last', 2: 'keep_all', 3: 'unknown'},
    'reliability': {0: 'system_default', 1: 'reliable', 2: 'best_effort', 3: 'unknown',
                    4: 'best_available'},
    'durability': {0: 'system_default', 1: 'transient_local', 2: 'volatile', 3: 'unknown',
                   4: 'best_available'},
    'liveliness': {0: 'system_default', 1: 'automatic', 3: 'manual_by_topic', 4: 'unknown',
                   5: 'best_available'},
}


def policy_name(value, kind: str) -> str:
    """A policy value as rosbag2 metadata holds it: a name (any case) or rmw's integer."""
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, int):
        return _RMW_ENUMS[kind].get(value, str(value))
    return str(value).strip().lower()


def playback_qos(topic: str, recorded: list[dict] | None,
                 override: dict | None = None) -> tuple[dict, str]:
    """The QoS (plain dict, :data:`DEFAULT_QOS` keys plus any override keys) a topic plays with,
    and where it comes from (for the log).

    As rosbag2 does: an override (``--qos-profile-overrides-path``) is used as given, policies it
    leaves out take the default; otherwise the recorded offers' reliability and durability when
    every offer agrees (history is a local setting: keep last 10); offers that disagree, or none
    stored, give the default, transient local for :data:`LATCHED_TOPICS`.
    """
    if override is not None:
        q = dict(DEFAULT_QOS)
        q.update(override)
        return q, 'override'
    q = dict(DEFAULT_QOS)
    offers = [p for p in recorded or () if isinstance(p, dict)]
    rel = {policy_name(p.get('reliability'), 'reliability') for p in offers}
    dur = {policy_name(p.get('durability'), 'durability') for p in offers}
    if offers and len(rel) == 1 and len(dur) == 1 and rel <= {'reliable', 'best_effort'} \
            and dur <= {'volatile', 'transient_local'}:
        q['reliability'], q['durability'] = rel.pop(), dur.pop()
        return q, 'recorded'
    if topic in LATCHED_TOPICS:
        q['durability'] = 'transient_local'
    if offers:
        return q, 'default (recorded offers disagree)'
    return q, 'default (none recorded)'


def load_qos_overrides(path) -> dict[str, dict]:
    """rosbag2's ``--qos-profile-overrides-path`` YAML: ``{topic: {policy: value, ...}}``;
    durations as ``{sec: int, nsec: int}``.

    Raises:
        OSError: the file cannot be read.
        OptionError: not in that form (names the topic and the key).
    """
    text = Path(path).read_text()
    try:
        doc = yaml.safe_load(text) or {}
    except yaml.YAMLError as exc:
        raise OptionError(f'{path}: not YAML ({exc})') from exc
    if not isinstance(doc, dict):
        raise OptionError(f'{path}: expected a mapping of topic names to QoS policies')
    out = {}
    for topic, policies in doc.items():
        if not isinstance(policies, dict):
            raise OptionError(f'{path}: {topic}: expected a mapping of QoS policies')
        q = {}
        for k, v in policies.items():
            if k not in _QOS_KEYS:
                raise OptionError(f'{path}: {topic}: unknown QoS policy {k!r} '
                                  f'(known: {", ".join(sorted(_QOS_KEYS))})')
            if k in _POLICY_VALUES:
                v = policy_name(v, k)
                if v not in _POLICY_VALUES[k]:
                    raise OptionError(f'{path}: {topic}: {k} {v!r} is not one of '
                                      f'{", ".join(sorted(_POLICY_VALUES[k]))}')
            elif k in _DURATIONS:
                if not (isinstance(v, dict) and set(v) <= {'sec', 'nsec'}
                        and all(isinstance(x, int) and x >= 0 for x in v.values())):
                    raise OptionError(f'{path}: {topic}: {k} must be {{sec: int, nsec: int}}')
                v = {'sec': int(v.get('sec', 0)), 'nsec': int(v.get('nsec', 0))}
            elif k == 'depth':
                if not isinstance(v, int) or v < 0:
                    raise OptionError(f'{path}: {topic}: depth must be an integer >= 0')
            elif k == 'avoid_ros_namespace_conventions':
                v = bool(v)
            q[k] = v
        out[normalize_topic(str(topic))] = q
    return out


# --- clocks ----------------------------------------------------------------------------------
class MonotonicClock:
    """Wall time for playback (``time.monotonic``)."""

    def now(self) -> float:
        return time.monotonic()

    def wait(self, cond: threading.Condition, timeout: float | None) -> None:
        cond.wait(timeout)


class FakeClock:
    """A clock tests move by hand; :meth:`wait` advances it by the timeout at once."""

    def __init__(self, t: float = 0.0):
        self.t = float(t)
        self.waits: list[float | None] = []

    def now(self) -> float:
        return self.t

    def advance(self, dt: float) -> None:
        self.t += dt

    def wait(self, cond, timeout: float | None) -> None:
        self.waits.append(timeout)
        if timeout is None:
            raise RuntimeError('FakeClock: waiting with no timeout would never return')
        self.t += max(0.0, timeout)


@dataclass(frozen=True, slots=True)
class PlayItem:
    """A message to publish: on ``topic`` (after remapping), from ``source`` (as recorded)."""

    topic: str
    source: str
    log_time: int
    data: bytes


class PlayerCore:
    """Scheduling, filtering, remapping, time scaling, pause and step (see the module docstring).

    Args:
        messages: the bag's messages in log-time order (e.g. :attr:`mm_bag.bag.Bag.messages`).
        options: what to play and how.
        clock: :class:`MonotonicClock` (default) or :class:`FakeClock`.
        bag_start_ns: the bag's first log time over every topic (default: the first of
            ``messages``); ``start_offset`` counts from it.
        skip_topics: recorded topics not played whatever the options (e.g. unknown types).
    """

    def __init__(self, messages: Sequence[BagMessage], options: PlayOptions | None = None,
                 clock=None, bag_start_ns: int | None = None, skip_topics=()):
        self.opts = options or PlayOptions()
        self.clock = clock or MonotonicClock()
        if bag_start_ns is None:
            bag_start_ns = messages[0].log_time if messages else 0
        self.start_ns = int(bag_start_ns)
        self.begin_ns = self.start_ns + int(round(self.opts.start_offset * 1e9))
        self.until_ns = (None if self.opts.playback_duration is None
                         else self.begin_ns + int(round(self.opts.playback_duration * 1e9)))
        skip = set(skip_topics)
        remap = self.opts.remap
        self.items = [PlayItem(remap.get(m.topic, m.topic), m.topic, m.log_time, m.data)
                      for m in messages
                      if m.topic not in skip and selected(m.topic, self.opts)
                      and m.log_time >= self.begin_ns
                      and (self.until_ns is None or m.log_time <= self.until_ns)]
        self.end_ns = self.until_ns if self.until_ns is not None else (
            self.items[-1].log_time if self.items else self.begin_ns)
        self.cond = threading.Condition()
        self.paused = bool(self.opts.start_paused)
        self.rate = float(self.opts.rate)
        self.cursor = 0
        self.loops = 0
        self.published = 0
        self.finished = not self.items
        self.stopped = False
        self._anchor_wall: float | None = None
        self._anchor_bag = self.begin_ns
        self._reply_after = frozenset(self.opts.reply_after)
        self.awaiting: float | None = None   # clock time the wait for a reply began
        self.replies = 0                     # waits a reply ended
        self.reply_timeouts = 0              # waits the timeout ended
        self._period_ns = int(round(self.opts.reply_period * 1e9))
        self.following = self.opts.follow_lead is not None
        self._lead_ns = int(round((self.opts.follow_lead or 0.0) * 1e9))
        self.external_ns: int | None = None  # newest external time (follow mode)

    # --- time ------------------------------------------------------------------------------
    def start(self) -> None:
        """Start the clock: bag time runs from ``begin`` once ``delay`` has passed."""
        with self.cond:
            if self._anchor_wall is None:
                self._anchor_wall = self.clock.now() + self.opts.delay
                self._anchor_bag = self.begin_ns

    def _bag_now(self) -> int:
        if self.following:
            base = self.begin_ns if self.external_ns is None else self.external_ns
            return min(base + self._lead_ns, self.end_ns)
        if self._anchor_wall is None or self.paused or self.finished or \
                self.awaiting is not None:
            return self._anchor_bag
        dt = max(0.0, self.clock.now() - self._anchor_wall)
        now = self._anchor_bag + int(round(dt * self.rate * 1e9))
        # without loop, bag time never passes the end (so /clock never steps back there)
        return now if self.opts.loop else min(now, self.end_ns)

    def follow(self, external_ns: int) -> bool:
        """Follow mode: the external clock reads ``external_ns`` (never moves back: an older
        time is ignored, False); messages up to it plus the lead become due."""
        with self.cond:
            if not self.following or (self.external_ns is not None
                                      and external_ns <= self.external_ns):
                return False
            self.external_ns = int(external_ns)
            self.cond.notify_all()
            return True

    def bag_now_ns(self) -> int:
        """The current bag time [ns] (what /clock publishes)."""
        with self.cond:
            return self._bag_now()

    def _reanchor(self) -> None:
        self._anchor_bag = self._bag_now()
        if self._anchor_wall is not None:
            self._anchor_wall = max(self.clock.now(), self._anchor_wall)

    # --- controls (any thread) -------------------------------------------------------------
    def pause(self) -> bool:
        with self.cond:
            if not self.paused:
                self._reanchor()
                self.paused = True
                self.cond.notify_all()
            return True

    def resume(self) -> bool:
        with self.cond:
            if self.paused:
                self._reanchor()
                self.paused = False
                self.cond.notify_all()
            return True

    def toggle_paused(self) -> bool:
        """Pause or resume; returns the new paused state."""
        with self.cond:
            if self.paused:
                self.resume()
            else:
                self.pause()
            return self.paused

    def set_rate(self, rate: float) -> bool:
        """A new rate from the current bag time on; False (unchanged) unless rate > 0."""
        if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate > 0):
            return False
        with self.cond:
            self._reanchor()
            self.rate = float(rate)
            self.cond.notify_all()
            return True

    def play_next(self) -> PlayItem | None:
        """While paused: the next message (bag time moves to it); None when playing or done.
        The caller publishes it."""
        with self.cond:
            if not self.paused or self.finished or self.stopped:
                return None
            item = self.items[self.cursor]
            self.cursor += 1
            self.published += 1
            self._anchor_bag = item.log_time
            self._at_end()
            self.cond.notify_all()
            return item

    def stop(self) -> None:
        with self.cond:
            self.stopped = True
            self.cond.notify_all()

    def reply(self) -> bool:
        """The reply to the last ``reply_after`` message arrived: bag time runs on from it.
        False (nothing changes) when no reply is awaited."""
        with self.cond:
            if self.awaiting is None:
                return False
            self._end_wait()
            self.replies += 1
            self.cond.notify_all()
            return True

    def _end_wait(self) -> None:
        self.awaiting = None
        self._anchor_wall = max(self.clock.now(), self._anchor_wall or 0.0)

    def _check_wait(self) -> bool:
        """True while a reply is awaited (ends a wait that timed out)."""
        if self.awaiting is None:
            return False
        if self.clock.now() - self.awaiting < self.opts.reply_timeout:
            return True
        self._end_wait()
        self.reply_timeouts += 1
        return False

    # --- scheduling ------------------------------------------------------------------------
    def _at_end(self) -> None:
        if self.cursor < len(self.items):
            return
        if self.opts.loop and self.items:
            self.cursor = 0
            self.loops += 1
            self._anchor_bag = self.begin_ns
            if self._anchor_wall is not None:
                self._anchor_wall = max(self.clock.now(), self._anchor_wall)
        else:
            self._anchor_bag = min(self._bag_now(), self.end_ns)   # bag time stops at the end
            self.finished = True

    def poll(self) -> list[PlayItem]:
        """The messages due now (in order); moves past them."""
        with self.cond:
            if self.paused or self.finished or self.stopped or self._anchor_wall is None \
                    or self._check_wait() or self.clock.now() < self._anchor_wall:
                return []
            now = self._bag_now()
            out = []
            hold = None                # log time of a message that waits for a reply
            while self.cursor < len(self.items) and self.items[self.cursor].log_time <= now:
                item = self.items[self.cursor]
                if hold is not None and item.log_time != hold:
                    break              # the instant is out: wait
                out.append(item)
                self.cursor += 1
                if item.source in self._reply_after and (
                        not self._period_ns or item.log_time % self._period_ns == 0):
                    hold = item.log_time
                if self.cursor == len(self.items):
                    hold = None
                    self._at_end()
                    break              # done, or looped: the start is due on the next poll
            if hold is not None:
                self._anchor_bag = now          # bag time (never back) waits for the reply
                self.awaiting = self.clock.now()
            self.published += len(out)
            return out

    def time_to_next(self) -> float | None:
        """Clock seconds until the next message is due (0 when due); None while paused, done
        or not started."""
        with self.cond:
            return self._time_to_next()

    def _time_to_next(self) -> float | None:
        if self.paused or self.finished or self.stopped or self._anchor_wall is None:
            return None
        now = self.clock.now()
        if self.following:                   # due now, or when follow() notifies
            due = now >= self._anchor_wall and self.items[self.cursor].log_time <= self._bag_now()
            return 0.0 if due else None
        if self.awaiting is not None:        # until the reply (notified) or the timeout
            return max(0.0, self.awaiting + self.opts.reply_timeout - now)
        nxt = self.items[self.cursor].log_time
        pending = max(0.0, self._anchor_wall - now)
        return pending + max(0.0, (nxt - self._bag_now()) / (self.rate * 1e9))

    def run(self, publish: Callable[[PlayItem], None], max_wait: float = 0.1) -> None:
        """Play until done or :meth:`stop`: hands each due message to ``publish`` (this
        thread), sleeps on the clock in between (at most ``max_wait`` per wait, so controls from
        other threads and a stop are seen promptly even if a notification is missed)."""
        self.start()
        while True:
            for item in self.poll():
                publish(item)
            with self.cond:
                if self.stopped or self.finished:
                    return
                wait = self._time_to_next()
                if wait is None:
                    wait = max_wait
                if wait > 0:
                    self.clock.wait(self.cond, min(wait, max_wait))

    def status(self) -> dict:
        """State for a status line."""
        with self.cond:
            now = self._bag_now()
            return {'paused': self.paused, 'finished': self.finished, 'rate': self.rate,
                    'bag_time_ns': now, 'elapsed_s': (now - self.begin_ns) / 1e9,
                    'duration_s': (self.end_ns - self.begin_ns) / 1e9,
                    'published': self.published, 'total': len(self.items), 'loops': self.loops,
                    'replies': self.replies, 'reply_timeouts': self.reply_timeouts,
                    'following': self.following, 'external_ns': self.external_ns}


def status_line(st: dict) -> str:
    """``[RUNNING]  Bag Time 12.345000000  Duration 2.345/10.000  Rate 1.00  12/340``."""
    state = 'FINISHED' if st['finished'] else 'PAUSED' if st['paused'] else 'RUNNING'
    ns = st['bag_time_ns']
    return (f"[{state}]  Bag Time {ns // 1_000_000_000}.{ns % 1_000_000_000:09d}  "
            f"Duration {st['elapsed_s']:.3f}/{st['duration_s']:.3f}  Rate {st['rate']:.2f}  "
            f"Messages {st['published']}/{st['total']}"
            + (f"  Loop {st['loops']}" if st['loops'] else ''))
