"""The ``recorder`` node: every topic of the graph to an MCAP file (see :mod:`.mcap_recorder`).

It polls the ROS graph (wall-clock timer, ``discovery_period_s``) and opens one raw reader per
new topic, with a QoS that matches the publishers: reliable unless a publisher is best effort,
transient local when every publisher is (latched topics such as /estop), keep-last
``depth``. The readers are polled (:class:`mm_common.ros.polled.PolledSubscription`): every
``poll_period_s`` (wall) the node takes what all of them hold and handles it in the order it
was received (DDS's receive timestamp), so the process wakes ~100 times a second instead of once
per message of the 1 kHz streams; the readers' histories (``depth``) hold what arrives between
two polls. It only hands the CDR bytes to the recorder's queue; a writer thread compresses and
writes, so recording never blocks a control loop. Samples DDS reports lost are read from each
reader's ``message_lost`` status at every poll. The log time of a stamped message is its
header stamp; of a message without a header, the newest sim time the recorder has seen, on /clock
or in a header stamp (/clock runs slower than the 1 kHz streams; a stamp more than
:data:`MAX_STAMP_LEAD_NS` ahead, e.g. a wall-clock stamp, does not move it). The publish time is
the wall receive time.

The recorder is an observer: it lowers its own CPU priority by ``niceness`` (``os.nice``) so that on
a loaded machine the control loop goes first; its readers' deep queues (``depth``) absorb the lag.
mm-scenario sets ``niceness`` 0 in lockstep, where the loop has no deadline and a recorder that
yields only falls behind (docs/mm_bringup.md "Recording").

Parameters: ``output`` (the .mcap path), ``run_info`` (a JSON file whose mapping of strings is
stored as the MCAP metadata record ``mm_run``), ``exclude_regex`` (topics not recorded),
``depth``, ``discovery_period_s``, ``poll_period_s``. On SIGINT or SIGTERM it keeps taking the messages its
readers still hold until none arrived for 0.3 s (at most 10 s), then finishes the file and
writes ``metadata.yaml``.
"""
from __future__ import annotations

import dataclasses
import importlib
import json
import os
import re
import sys
import time

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from mm_common.errors import InvalidParameter
from mm_common.ros.params import declare_parameters, field, float_field
from mm_common.ros.cdr import leading_stamp_ns
from mm_common.ros.polled import PolledSubscription

from .mcap_recorder import McapRecorder, qos_profile_dict


@dataclasses.dataclass(frozen=True)
class RecorderParams:
    output: str = field('run.mcap', 'path of the MCAP file to write', read_only=True)
    run_info: str = field('', 'JSON file with the run record stored as MCAP metadata "mm_run"',
                          read_only=True)
    exclude_regex: str = field('^/_', 'topics matching this regex are not recorded',
                               read_only=True)
    depth: int = field(1000, 'subscription history depth (keep last) [messages]', read_only=True)
    discovery_period_s: float = float_field(0.1, 'graph polling period [s, wall]', 0.01, 10.0)
    poll_period_s: float = float_field(0.01, 'period of taking what the readers hold [s, wall]',
                                       0.001, 1.0)
    niceness: int = field(10, 'added to the process nice value at start (0-19; an observer yields '
                          'to the control loop)', read_only=True)

    def __post_init__(self):
        if self.depth < 1:
            raise InvalidParameter(f'depth must be >= 1, got {self.depth}')
        if not 0 <= self.niceness <= 19:
            raise InvalidParameter(f'niceness must be in [0, 19], got {self.niceness}')
        try:
            re.compile(self.exclude_regex)
        except re.error as exc:
            raise InvalidParameter(f'exclude_regex {self.exclude_regex!r}: {exc}') from exc


def message_class(type_name: str):
    """``pkg/msg/Type`` -> the Python message class."""
    pkg, kind, name = type_name.split('/')
    return getattr(importlib.import_module(f'{pkg}.{kind}'), name)


def clock_ns_from_cdr(data: bytes) -> int | None:
    """Sim time [ns] from a serialized rosgraph_msgs/Clock (None when too short):
    :func:`mm_common.ros.cdr.leading_stamp_ns`."""
    return leading_stamp_ns(data)


def has_header(cls) -> bool:
    """True when the message type's first field is a std_msgs/Header."""
    fields = iter(cls.get_fields_and_field_types().items())
    return next(fields, None) == ('header', 'std_msgs/Header')


def stamp_ns_from_cdr(data: bytes) -> int:
    """Header stamp [ns] of a serialized message whose first field is std_msgs/Header (0 when
    unset): the CDR body starts with the stamp (int32 sec, uint32 nanosec)."""
    return clock_ns_from_cdr(data) or 0


#: A header stamp further ahead of the recorder's sim time than this does not advance it [ns].
MAX_STAMP_LEAD_NS = 1_000_000_000


def _policy_name(p) -> str:
    return p.name.lower()


class RecorderNode(Node):
    """Records every discovered topic; see the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('recorder', **kwargs)
        self.params = declare_parameters(self, RecorderParams)
        if self.params.niceness:
            os.nice(self.params.niceness)
        self._exclude = re.compile(self.params.exclude_regex)
        self.recorder = McapRecorder(self.params.output)
        self._subs = {}
        self._failed: set[str] = set()
        self._clock_ns = 0
        self.received = 0
        self._handlers = {}
        self._discover()
        self._timer = self.create_timer(self.params.discovery_period_s, self._discover)
        self._poll_timer = self.create_timer(self.params.poll_period_s, self.poll)
        self.get_logger().info(f'recording to {self.params.output}')

    def _discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if topic in self._subs or topic in self._failed or self._exclude.search(topic):
                continue
            if len(types) != 1:
                self.get_logger().warn(f'{topic}: several types {types}; not recorded')
                self._failed.add(topic)
                continue
            pubs = self.get_publishers_info_by_topic(topic)
            if not pubs:
                continue   # only subscribers so far: wait for a publisher to learn its QoS
            self._subscribe(topic, types[0], pubs)

    def _subscribe(self, topic: str, type_name: str, pubs) -> None:
        try:
            cls = message_class(type_name)
        except (ImportError, AttributeError, ValueError) as exc:
            self.get_logger().warn(f'{topic}: type {type_name} not importable ({exc}); '
                                   'not recorded')
            self._failed.add(topic)
            return
        profiles = [p.qos_profile for p in pubs]
        reliable = all(p.reliability == ReliabilityPolicy.RELIABLE for p in profiles)
        latched = all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in profiles)
        qos = QoSProfile(depth=self.params.depth, history=HistoryPolicy.KEEP_LAST,
                         reliability=(ReliabilityPolicy.RELIABLE if reliable
                                      else ReliabilityPolicy.BEST_EFFORT),
                         durability=(DurabilityPolicy.TRANSIENT_LOCAL if latched
                                     else DurabilityPolicy.VOLATILE))
        offered = [qos_profile_dict(_policy_name(p.reliability), _policy_name(p.durability),
                                    _policy_name(p.history), p.depth) for p in profiles]
        self.recorder.add_topic(topic, type_name, offered)
        self._handlers[topic] = self._handler(topic, cls)
        self._subs[topic] = PolledSubscription(self, cls, topic, qos, raw=True, lost_events=True)
        self.get_logger().debug(f'recording {topic} [{type_name}]')

    def _handler(self, topic: str, cls):
        """``handle(data, received_ns)`` for one topic: its log time rule, then the queue."""
        rec = self.recorder
        if topic == '/clock':
            def handle(data, received_ns, _rec=rec, _topic=topic):
                t = clock_ns_from_cdr(data)
                if t is not None and t > self._clock_ns:
                    self._clock_ns = t
                _rec.write(_topic, data, self._clock_ns, received_ns)
        elif has_header(cls):
            def handle(data, received_ns, _rec=rec, _topic=topic):
                t = stamp_ns_from_cdr(data)
                if self._clock_ns < t <= self._clock_ns + MAX_STAMP_LEAD_NS:
                    self._clock_ns = t
                _rec.write(_topic, data, t if t else self._clock_ns, received_ns)
        else:
            def handle(data, received_ns, _rec=rec, _topic=topic):
                _rec.write(_topic, data, self._clock_ns, received_ns)
        return handle

    def poll(self) -> int:
        """Take what every reader holds, handle it in receive order; return how many."""
        batch = []
        lost = self.recorder.stats.lost
        for topic, sub in self._subs.items():
            handle = self._handlers[topic]
            for data, info in sub.take_all_with_info():
                batch.append((info.get('received_timestamp') or time.time_ns(), handle, data))
            n_lost = sub.lost_count_change()
            if n_lost:
                # DDS reported samples the recorder never received (e.g. the publisher's
                # history overwrote them before the recorder took them): in metadata.yaml.
                lost[topic] = lost.get(topic, 0) + n_lost
        batch.sort(key=lambda b: b[0])
        for received_ns, handle, data in batch:
            handle(data, received_ns)
        self.received += len(batch)
        return len(batch)

    @property
    def topics(self) -> list[str]:
        return sorted(self._subs)

    def close(self) -> None:
        """Finish the file: metadata records, summary, metadata.yaml; the readers deleted."""
        for sub in self._subs.values():
            sub.destroy()
        meta = {}
        if self.params.run_info:
            try:
                with open(self.params.run_info) as f:
                    info = json.load(f)
                meta['mm_run'] = {k: v if isinstance(v, str) else json.dumps(v)
                                  for k, v in info.items()}
            except (OSError, ValueError) as exc:
                print(f'[recorder] run_info {self.params.run_info}: {exc}', file=sys.stderr)
        stats = self.recorder.close(meta)
        print(f'[recorder] wrote {stats.message_count} messages on {len(stats.topics)} topics to '
              f'{self.params.output} (dropped {stats.dropped}, lost in DDS '
              f'{sum(stats.lost.values())})', flush=True)


def drain(executor, node: 'RecorderNode', quiet_s: float = 0.3, max_s: float = 10.0) -> int:
    """Keep taking messages until none arrived for ``quiet_s`` (at most ``max_s``): samples
    still queued in the readers when the stop signal came are recorded too. Returns how many."""
    n0 = last = node.received
    t_quiet = time.monotonic()
    t_end = t_quiet + max_s
    while time.monotonic() < t_end:
        executor.spin_once(timeout_sec=0.01)
        node.poll()
        if node.received != last:
            last, t_quiet = node.received, time.monotonic()
        elif time.monotonic() - t_quiet >= quiet_s:
            break
    return node.received - n0


def main(args=None):
    """Console script: record until SIGINT/SIGTERM, drain what is still queued, finish the
    file; exit 0."""
    import signal
    import threading

    from mm_common.ros.node_main import apply_process_scheduling, refuse
    from mm_common.ros_env import apply_ros_env_defaults
    apply_ros_env_defaults()
    refused = apply_process_scheduling()    # MM_CPU_AFFINITY, MM_THREAD_PRIORITY, before rclpy.init
    if refused is not None:
        sys.exit(refused)
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.experimental import EventsExecutor
    from rclpy.signals import SignalHandlerOptions

    from mm_common.errors import MMError

    # Our own handlers: rclpy's would shut the context down at once and discard what the
    # readers still hold.
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    node = None
    executor = None
    status = 0
    try:
        node = RecorderNode()
        executor = EventsExecutor()
        executor.add_node(node)
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
        n = drain(executor, node)
        print(f'[recorder] stop requested; {n} queued messages taken after it', flush=True)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except MMError as exc:
        status = refuse(exc)
    finally:
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)     # finish the file even on a second Ctrl-C
        if node is not None:
            try:
                node.close()
            except Exception as exc:  # noqa: BLE001 - report, still exit
                print(f'[recorder] closing failed: {exc}', file=sys.stderr, flush=True)
                status = 1
            node.destroy_node()
        rclpy.try_shutdown()
    sys.exit(status)
