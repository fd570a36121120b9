"""/diagnostics publishing and named, stamped state vectors for plots.

State channels ("named vectors"): controllers publish their internal state (tracking errors,
regions, switching functions, ...) as ``sensor_msgs/JointState`` on ``<node>/state``, with
``name[i]`` the channel name and ``position[i]`` its value, stamped with sim time. Custom message
packages cannot be built from the PyPI wheels, and this is the standard type that carries a
stamped vector of named scalars (Foxglove: ``/arm_controller/state.position[3]``).
"""
from __future__ import annotations

import enum
import time
from collections.abc import Mapping, Sequence

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy
from sensor_msgs.msg import JointState

from .cdr import FixedLayout
from .conversions import stamp_to_ns

LEVELS = {'OK': DiagnosticStatus.OK, 'WARN': DiagnosticStatus.WARN,
          'ERROR': DiagnosticStatus.ERROR, 'STALE': DiagnosticStatus.STALE}


class Status(enum.Enum):
    """Base for a node's status enum: ``value`` is (level name, human message)."""

    @property
    def level(self) -> bytes:
        return LEVELS[self.value[0]]

    @property
    def message(self) -> str:
        return self.value[1]


class DiagnosticsPublisher:
    """Publishes one DiagnosticStatus for a node on /diagnostics at most at ``rate_hz`` (sim time)."""

    def __init__(self, node: Node, hardware_id: str = 'mm_control', rate_hz: float = 2.0):
        self._node = node
        self._pub = node.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self._hardware_id = hardware_id
        self._period_ns = int(1e9 / rate_hz)
        self._last_ns = -1

    def due(self, now_ns: int | None = None) -> bool:
        """True when the next publication is due (sim or wall time as the node's clock says;
        ``now_ns``: that clock's time when the caller has just read it [ns])."""
        now = self._node.get_clock().now().nanoseconds if now_ns is None else now_ns
        return self._last_ns < 0 or now - self._last_ns >= self._period_ns or now < self._last_ns

    def publish(self, status: Status, values: Mapping[str, object], force: bool = False,
                stamp=None) -> None:
        """Publish now (or when due); ``stamp`` (builtin_interfaces/Time) overrides the node's
        clock, e.g. the bridge, which is the sim clock's source and runs on wall time itself."""
        if not force and not self.due():
            return
        now = self._node.get_clock().now()
        self._last_ns = now.nanoseconds
        msg = DiagnosticArray()
        msg.header.stamp = stamp if stamp is not None else now.to_msg()
        st = DiagnosticStatus(level=status.level, name=self._node.get_fully_qualified_name(),
                              message=status.message, hardware_id=self._hardware_id)
        st.values = [KeyValue(key='status', value=status.name)] + [
            KeyValue(key=str(k), value=_fmt(v)) for k, v in values.items()]
        msg.status = [st]
        self._pub.publish(msg)


def _fmt(v: object) -> str:
    if isinstance(v, float):
        return f'{v:.6g}'
    return str(v)


class NamedStatePublisher:
    """Publishes a fixed list of named scalar channels as sensor_msgs/JointState on ``topic``."""

    def __init__(self, node: Node, topic: str, names: Sequence[str], depth: int | None = None):
        from ..topics import WRITER_DEPTH
        depth = WRITER_DEPTH if depth is None else depth
        self._node = node
        qos = QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                         history=HistoryPolicy.KEEP_LAST)
        self._pub = node.create_publisher(JointState, topic, qos)
        # Serialized once; each publish packs the stamp and the values (mm_common.ros.cdr).
        self._layout = FixedLayout(JointState(name=list(names)), {'position': len(names)})
        self.names = tuple(names)

    def publish(self, values: Sequence[float], stamp=None, stamp_ns: int | None = None) -> None:
        """Publish ``values`` (one per channel) stamped ``stamp`` (builtin_interfaces/Time) or
        ``stamp_ns`` [ns]; the node's clock when neither is given."""
        if stamp_ns is not None:
            ns = int(stamp_ns)
        elif stamp is not None:
            ns = stamp_to_ns(stamp)
        else:
            ns = self._node.get_clock().now().nanoseconds
        if isinstance(values, np.ndarray):
            values = values.astype(float, copy=False)
        else:
            values = [float(v) for v in values]
        self._pub.publish(self._layout.pack(ns, values))


class LoopTimer:
    """Tick compute-time statistics (wall clock, perf_counter) for /diagnostics."""

    def __init__(self, window: int = 1000):
        self._window = window
        self._samples: list[float] = []
        self.last_s = 0.0
        self.max_s = 0.0
        self._t0 = 0.0

    def start(self) -> None:
        self._t0 = time.perf_counter()

    def stop(self) -> float:
        dt = time.perf_counter() - self._t0
        self.last_s = dt
        self.max_s = max(self.max_s, dt)
        self._samples.append(dt)
        if len(self._samples) > self._window:
            del self._samples[: len(self._samples) - self._window]
        return dt

    def percentile_us(self, p: float) -> float:
        if not self._samples:
            return 0.0
        s = sorted(self._samples)
        return 1e6 * s[min(len(s) - 1, int(p / 100.0 * len(s)))]
