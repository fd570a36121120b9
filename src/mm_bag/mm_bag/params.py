"""BagPlayerParams: the ``bag_player`` node's parameters (one frozen dataclass, validated).

ROS-free. The node (:mod:`mm_bag.bag_player_node`) declares every field with
:func:`mm_common.ros.params.declare_parameters`; a bad value, or a ``source`` that cannot be read,
refuses the start (exit 2). Reference: docs/mm_bag.md, "The bag_player node".
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

from mm_common.errors import InvalidParameter
from mm_common.param_fields import field, float_field


@dataclass(frozen=True)
class BagPlayerParams:
    source: str = field('', 'the recording: an .mcap file, a run directory (run.mcap) or a rosbag2 '
                        'directory (metadata.yaml); required', read_only=True)
    topics: tuple = field((), 'recorded topics to play (empty: every topic)', read_only=True)
    exclude_regex: str = field('', 'topics matching this regular expression (re.search) are not '
                               'played (empty: none excluded)', read_only=True)
    clock_rate_hz: float = float_field(
        100.0, 'publish /clock (bag time) at this wall rate [Hz]; the recorded /clock is then '
        'not played. 0: no /clock of its own (a selected recorded /clock plays as a topic)',
        0.0, 10000.0, read_only=True)
    start_paused: bool = field(True, 'start paused: nothing plays until ~/resume (the scenario '
                               'runner calls /bag_player/resume once the graph is up)',
                               read_only=True)
    rate: float = float_field(1.0, 'playback rate: bag time per wall time; settable at runtime '
                              '(ros2 param set /bag_player rate 2.0)', 1e-3, 1e3)
    reply_topic: str = field('', 'lockstep playback: after each message of reply_after_topics, '
                             'bag time waits for one message on this topic (the answer of the '
                             'node under test, e.g. /cmd_vel; its type as recorded). Empty: '
                             'recorded timing only (reply_after_topics unused)', read_only=True)
    reply_after_topics: tuple = field((), 'lockstep playback: the played topics whose messages '
                                      'are answered on reply_topic (e.g. /odom)', read_only=True)
    reply_timeout_s: float = float_field(0.5, 'lockstep playback: longest wait for one reply '
                                         '[s, wall]; then playback goes on (counted)',
                                         1e-3, 60.0, read_only=True)
    reply_period_s: float = float_field(0.0, 'lockstep playback: > 0: only the '
                                        'reply_after_topics messages whose log time is a multiple '
                                        'of this [s] wait for a reply (a node ticking on every '
                                        'n-th sample, e.g. 0.005 on a 1 kHz /joint_states); 0: '
                                        'every one', 0.0, 60.0, read_only=True)
    follow_clock: bool = field(False, 'follow the graph\'s /clock (a simulation\'s) instead of '
                               'running bag time itself: a message plays once /clock + '
                               'follow_clock_lead_s reaches its log time; needs clock_rate_hz 0 '
                               'and no reply_topic', read_only=True)
    follow_clock_lead_s: float = float_field(0.0, 'follow_clock: how far ahead of /clock '
                                             'messages play [s of bag time]', 0.0, 60.0,
                                             read_only=True)

    def __post_init__(self):
        for name in ('topics', 'reply_after_topics'):
            v = getattr(self, name)
            if any(not isinstance(t, str) or not t.strip('/ ') for t in v):
                raise InvalidParameter(f'{name} must be topic names, got {list(v)!r}')
        if self.reply_topic and not self.reply_after_topics:
            raise InvalidParameter(f'reply_topic {self.reply_topic!r} needs reply_after_topics '
                                   '(the played topics it answers)')
        if self.topics and self.reply_topic:
            played = {'/' + t.lstrip('/') for t in self.topics}
            unplayed = [t for t in self.reply_after_topics if '/' + t.lstrip('/') not in played]
            if unplayed:
                raise InvalidParameter(f'reply_after_topics {unplayed} are not among topics '
                                       f'{list(self.topics)}')
        if self.follow_clock and self.clock_rate_hz > 0:
            raise InvalidParameter('follow_clock needs clock_rate_hz 0 (the graph\'s /clock is '
                                   f'followed, not published), got {self.clock_rate_hz:g}')
        if self.follow_clock and self.reply_topic:
            raise InvalidParameter('follow_clock and reply_topic (lockstep on bag time) exclude '
                                   'each other')
        if self.exclude_regex:
            try:
                re.compile(self.exclude_regex)
            except re.error as exc:
                raise InvalidParameter(f'exclude_regex {self.exclude_regex!r} is not a regular '
                                       f'expression: {exc}') from exc
        for name in ('clock_rate_hz', 'rate', 'reply_timeout_s', 'reply_period_s',
                     'follow_clock_lead_s'):
            v = getattr(self, name)
            if not math.isfinite(v):
                raise InvalidParameter(f'{name} must be finite, got {v}')
