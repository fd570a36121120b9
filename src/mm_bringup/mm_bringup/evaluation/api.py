"""What an evaluation function receives and returns.

An evaluation function ``evaluate(run: RunData) -> Evaluation`` reads the recorded run (the MCAP
the recorder wrote, read once by :class:`Recording`), computes its checks and metrics and draws
plots into ``run.plots_dir`` unless ``run.draw_plots`` is False. It never reads a hard-coded
result: every number comes from the recording.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mm_common.ros.conversions import stamp_to_s


@dataclass
class Check:
    """One pass/fail check: ``value`` compared against ``limit`` (the comparison is ``op``)."""

    value: float
    limit: float
    op: str = '<='     # '<=', '<', '>=', '>', '=='
    note: str = ''

    @property
    def ok(self) -> bool:
        v, l = self.value, self.limit
        if v is None or (isinstance(v, float) and math.isnan(v)):
            return False
        return {'<=': v <= l, '<': v < l, '>=': v >= l, '>': v > l, '==': v == l}[self.op]

    def to_json(self) -> dict:
        d = {'value': _jsonable(self.value), 'limit': _jsonable(self.limit), 'op': self.op,
             'ok': bool(self.ok)}
        if self.note:
            d['note'] = self.note
        return d


@dataclass
class Evaluation:
    """Checks (all must pass), comparisons reported but not judged (``reported``: in
    metrics.json and printed with their values, never failing the run), and extra metrics."""

    checks: dict[str, Check] = field(default_factory=dict)
    metrics: dict[str, Any] = field(default_factory=dict)
    reported: dict[str, Check] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return all(c.ok for c in self.checks.values())

    def failed(self) -> list[str]:
        return [n for n, c in self.checks.items() if not c.ok]


@dataclass(frozen=True)
class Baseline:
    """The finished run of another variant that an evaluation compares against.

    The runner hands it over (``mm-scenario run --variant all`` runs the scenario's
    ``baseline_variant`` first, checked to be the same scenario with the same settings as the
    others, :func:`mm_bringup.scenario.differences`); an evaluation never looks for one on disk.

    Attributes:
        variant: the baseline's variant, e.g. ``dls``.
        metrics: its ``metrics.json`` mapping (checks, metrics, ...).
    """

    variant: str
    metrics: dict


def _jsonable(v):
    if isinstance(v, (np.floating, np.integer)):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return str(v)
    return v


def _stamp(msg) -> float | None:
    h = getattr(msg, 'header', None)
    if h is None:
        return None
    return stamp_to_s(h.stamp)


class Recording:
    """One MCAP read in a single pass: the raw CDR of every message by topic, decoded per topic
    on first use with rclpy's deserializer (``mcap_ros2``'s decoder for a type that is not
    installed).

    Every consumer of a run (the evaluation, the clock plot, the deadline-miss counter) shares
    one :class:`Recording`, so the file is parsed once however many topics they read.

    Attributes:
        path: the file.
        types: ``{topic: 'pkg/msg/Type'}`` of the topics with at least one message.
    """

    def __init__(self, path: Path):
        from mcap.reader import make_reader
        self.path = Path(path)
        self.types: dict[str, str] = {}
        self._raw: dict[str, list[tuple[int, int, bytes]]] = {}
        self._schemas: dict[str, Any] = {}
        self._decoded: dict[str, list[tuple[float, Any]]] = {}
        with open(self.path, 'rb') as f:
            for schema, channel, message in make_reader(f).iter_messages():
                topic = channel.topic
                if topic not in self._raw:
                    self._raw[topic] = []
                    self.types[topic] = schema.name if schema is not None else ''
                    self._schemas[topic] = schema
                self._raw[topic].append((message.log_time, message.publish_time, message.data))

    @property
    def topics(self) -> list[str]:
        return sorted(self._raw)

    def count(self, topic: str) -> int:
        """Messages recorded on ``topic`` (0 when none), without decoding them."""
        return len(self._raw.get(topic, ()))

    def raw(self, topic: str) -> list[tuple[int, int, bytes]]:
        """(log time [ns], publish time [ns], CDR bytes) of every message on ``topic``."""
        return self._raw.get(topic, [])

    def decoded(self, topic: str) -> list[tuple[float, Any]]:
        """(log time [s], message) of every message on ``topic``, in recording order."""
        if topic not in self._raw:
            return []
        if topic not in self._decoded:
            decode = self._decoder(topic)
            self._decoded[topic] = [(log_ns * 1e-9, decode(data))
                                    for log_ns, _pub, data in self._raw.get(topic, ())]
        return self._decoded[topic]

    def _decoder(self, topic: str):
        from rclpy.serialization import deserialize_message

        from ..recorder_node import message_class
        try:
            cls = message_class(self.types.get(topic, ''))
        except (ValueError, ImportError, AttributeError):
            from mcap_ros2.decoder import DecoderFactory
            return DecoderFactory().decoder_for('cdr', self._schemas[topic])
        return lambda data: deserialize_message(data, cls)


class RunData:
    """A recorded run: decoded messages by topic, plus the run's settings and parameters.

    Args:
        mcap_path: the run's ``run.mcap``.
        settings: the scenario's resolved settings.
        params: resolved parameters per node name.
        variant: the variant that ran.
        plots_dir: where plots go (created).
        topics: only these topics are listed and read (all when None).
        lazy: kept for callers; the file is always read once and a topic decoded when first
            asked for.
        baseline: the run of the scenario's baseline variant in the same invocation, when
            there is one (:class:`Baseline`).
        recording: the :class:`Recording` of ``mcap_path`` when the caller already has it.
        draw_plots: False when the run asked for no plots (``mm-scenario run --no-plots``): an
            evaluation then computes its checks and metrics and skips its drawing.
    """

    def __init__(self, mcap_path: Path, settings: dict, params: dict, variant: str,
                 plots_dir: Path, scenario: dict | None = None, topics=None, lazy: bool = False,
                 baseline: Baseline | None = None, recording: Recording | None = None,
                 draw_plots: bool = True):
        del lazy
        self.draw_plots = bool(draw_plots)
        self.mcap_path = Path(mcap_path)
        self.baseline = baseline
        self.settings = settings
        self.params = params
        self.variant = variant
        self.scenario = scenario or {}
        self.plots_dir = Path(plots_dir)
        self.plots_dir.mkdir(parents=True, exist_ok=True)
        self.recording = recording if recording is not None else Recording(self.mcap_path)
        self._only = None if topics is None else set(topics)
        self._messages: dict[str, list[tuple[float, Any]]] = {}

    @property
    def topics(self) -> list[str]:
        return [t for t in self.recording.topics if self._only is None or t in self._only]

    def count(self, topic: str) -> int:
        """Messages recorded on ``topic`` (0 when none or not read), without decoding them."""
        return self.recording.count(topic) if self._only is None or topic in self._only else 0

    def messages(self, topic: str) -> list[tuple[float, Any]]:
        """(time [s], message) pairs in recording order; time is the header stamp when the
        message has one, else the recorder's log time (sim time)."""
        if self._only is not None and topic not in self._only:
            return []
        if topic not in self._messages:
            out = []
            for t_log, msg in self.recording.decoded(topic):
                t = _stamp(msg)
                out.append((t_log if t is None else t, msg))
            self._messages[topic] = out
        return list(self._messages[topic])

    def node_params(self, node: str, cls):
        """``cls`` (the node's frozen params dataclass) from the run's resolved parameters of
        ``node``: keys the dataclass does not have are dropped, a YAML integer given for a float
        (also inside a float tuple) becomes a float, lists become tuples."""
        import dataclasses
        fields = {f.name: f for f in dataclasses.fields(cls)}
        kw = {}
        for k, v in dict(self.params.get(node, {})).items():
            if k not in fields:
                continue
            d = fields[k].default
            if isinstance(d, tuple):
                v = tuple(float(x) if d and isinstance(d[0], float) else x for x in v)
            elif isinstance(d, float) and isinstance(v, (int, float)) and not isinstance(v, bool):
                v = float(v)
            kw[k] = v
        return cls(**kw)

    def named(self, topic: str) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """A named-vector topic (sensor_msgs/JointState used as channels) as (t, {name: values})."""
        msgs = self.messages(topic)
        if not msgs:
            return np.zeros(0), {}
        names = list(msgs[0][1].name)
        t = np.array([m[0] for m in msgs])
        vals = np.array([list(m[1].position) for m in msgs if len(m[1].position) == len(names)])
        return t[: len(vals)], {n: vals[:, i] for i, n in enumerate(names)}

    def joint_states(self, topic: str = '/joint_states') -> tuple[np.ndarray, np.ndarray,
                                                                  np.ndarray, np.ndarray]:
        """(t, q, dq, effort) arrays, shapes (N,), (N, 6), (N, 6), (N, 6)."""
        msgs = self.messages(topic)
        t = np.array([m[0] for m in msgs])
        q = np.array([list(m[1].position) for m in msgs])
        dq = np.array([list(m[1].velocity) for m in msgs])
        e = np.array([list(m[1].effort) for m in msgs])
        return t, q, dq, e

    def poses(self, topic: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """PoseStamped or Odometry topic as (t, xyz (N, 3), quat xyzw (N, 4))."""
        msgs = self.messages(topic)
        t, p, q = [], [], []
        for ts, m in msgs:
            pose = m.pose.pose if hasattr(m.pose, 'pose') else m.pose
            t.append(ts)
            p.append([pose.position.x, pose.position.y, pose.position.z])
            q.append([pose.orientation.x, pose.orientation.y, pose.orientation.z,
                      pose.orientation.w])
        return np.array(t), np.array(p).reshape(-1, 3), np.array(q).reshape(-1, 4)

    def float_arrays(self, topic: str) -> tuple[np.ndarray, np.ndarray]:
        """std_msgs/Float64MultiArray topic as (log time, data (N, k))."""
        msgs = self.messages(topic)
        return np.array([m[0] for m in msgs]), np.array([list(m[1].data) for m in msgs])

    def last_diagnostics(self, node: str) -> dict[str, float]:
        """The key values of ``node``'s last /diagnostics status (its name ``/node``), numbers
        only ({} when it published none)."""
        out: dict[str, float] = {}
        for _t, msg in self.messages('/diagnostics'):
            for st in msg.status:
                if st.name.rsplit('/', 1)[-1] != node:
                    continue
                vals = {}
                for kv in st.values:
                    try:
                        vals[kv.key] = float(kv.value)
                    except ValueError:
                        continue
                out = vals
        return out

    def twists(self, topic: str) -> tuple[np.ndarray, np.ndarray]:
        """Twist / TwistStamped topic as (t, (N, 6) linear xyz + angular xyz)."""
        out_t, out = [], []
        for ts, m in self.messages(topic):
            tw = m.twist if hasattr(m, 'twist') else m
            out_t.append(ts)
            out.append([tw.linear.x, tw.linear.y, tw.linear.z,
                        tw.angular.x, tw.angular.y, tw.angular.z])
        return np.array(out_t), np.array(out).reshape(-1, 6)
