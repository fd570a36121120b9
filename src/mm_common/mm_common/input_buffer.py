"""Input buffers between a node's callbacks and its control tick (ROS-free, integer ns stamps).

Two policies, one per simulation mode (docs/architecture.md "Input policy"):

* :class:`LatestInput` (realtime, a robot): the newest sample only, with its stamp and the wall
  time it arrived, so the tick always acts on the newest state and can tell how old it is
  (ros2_controllers' ``RealtimeBuffer``). The DDS reader in front of it is keep-last 1
  (:func:`mm_common.topics.control_qos`): a node that fell behind skips to the newest sample
  instead of working through a queue of old ones.
* :class:`StampedInputs` (lockstep): every sample of the last ``keep`` stamps, so that a tick at
  stamp t takes "the newest sample stamped before t" whatever order the messages arrived in;
  this is what makes lockstep runs bit-identical.
"""
from __future__ import annotations

import dataclasses
from typing import Any, Generic, TypeVar

from .errors import InvalidParameter

T = TypeVar('T')


@dataclasses.dataclass(frozen=True)
class Sample(Generic[T]):
    """One input sample: its header stamp [ns], the value, the wall time it arrived [s]."""

    stamp_ns: int
    value: T
    wall_s: float = 0.0


class LatestInput(Generic[T]):
    """The newest sample of one input (by arrival), and how old it is."""

    def __init__(self) -> None:
        self._sample: Sample[T] | None = None
        self.count = 0

    def set(self, stamp_ns: int, value: T, wall_s: float = 0.0) -> None:
        """Store a sample (replaces the previous one)."""
        self._sample = Sample(int(stamp_ns), value, wall_s)
        self.count += 1

    def get(self) -> Sample[T] | None:
        """The newest sample, or None before the first."""
        return self._sample

    def age_s(self, now_ns: int) -> float:
        """Sim-time age [s] of the newest sample at ``now_ns`` (inf before the first)."""
        if self._sample is None:
            return float('inf')
        return (int(now_ns) - self._sample.stamp_ns) / 1e9

    def is_stale(self, now_ns: int, timeout_s: float) -> bool:
        """True when there is no sample or it is older than ``timeout_s`` at ``now_ns``."""
        return self.age_s(now_ns) > timeout_s

    def wall_age_s(self, wall_now_s: float) -> float:
        """Wall-clock time [s] since the newest sample arrived (inf before the first)."""
        return float('inf') if self._sample is None else wall_now_s - self._sample.wall_s


class StampedInputs:
    """Several inputs that together make one value per stamp (e.g. a target's pose, twist and
    accel, published with one stamp), kept for the last ``keep`` stamps of each.

    :meth:`newest_complete_before` answers "the newest stamp s < t (and s >= not_before) for which
    every input has a sample", independent of the order in which the samples arrived.
    """

    def __init__(self, names: tuple[str, ...], keep: int = 32) -> None:
        if not names or keep < 1:
            raise InvalidParameter('StampedInputs needs at least one input name and keep >= 1')
        self.names = tuple(names)
        self.keep = int(keep)
        self._by_name: dict[str, dict[int, Any]] = {n: {} for n in self.names}
        self._dicts = tuple(self._by_name.values())
        self.newest_complete: int | None = None

    def add(self, name: str, stamp_ns: int, value: Any) -> None:
        """File ``value`` of input ``name`` under its stamp; the oldest-inserted beyond ``keep``
        are dropped. Updates :attr:`newest_complete`, the newest stamp every input has."""
        d = self._by_name[name]
        s = int(stamp_ns)
        d[s] = value
        while len(d) > self.keep:
            del d[next(iter(d))]
        if (self.newest_complete is None or s > self.newest_complete) and \
                all(s in other for other in self._dicts):
            self.newest_complete = s

    def get(self, name: str, stamp_ns: int, default: Any = None) -> Any:
        """Input ``name``'s sample at exactly ``stamp_ns`` (``default`` when missing)."""
        return self._by_name[name].get(int(stamp_ns), default)

    def newest_complete_before(self, t_ns: int, not_before_ns: int | None = None) -> int | None:
        """The newest stamp in [not_before_ns, t_ns) that every input has, or None."""
        first, *rest = self._dicts
        lo = -1 if not_before_ns is None else not_before_ns - 1
        best = None
        for s in first:
            if lo < s < t_ns and (best is None or s > best):
                for d in rest:
                    if s not in d:
                        break
                else:
                    best = s
        return best

    def newest_before(self, name: str, t_ns: int) -> int | None:
        """The newest stamp < t_ns of input ``name`` alone, or None."""
        older = [s for s in self._by_name[name] if s < t_ns]
        return max(older) if older else None
