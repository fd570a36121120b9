"""How many sensor messages a controller answered, counted by the controller itself.

A controller that answers each synchronous sensor message (the arm controller each
/joint_states, the platform controller each /odom) counts its ticks and the stamps of its first
and last one since it started, or since the clock last jumped back (a new epoch,
:mod:`mm_common.ros.stamp_epochs`). With the sensor's period the bridge publishes it at,

    share answered = ticks / (round((last − first) / period) + 1),

which the realtime loop check reads from /diagnostics (docs/architecture.md "Realtime"): it does
not depend on the recording, whose observer may lose samples on a loaded machine. ROS-free.
"""
from __future__ import annotations


class TickSpan:
    """Ticks and first/last tick stamps [ns] of the current epoch."""

    def __init__(self) -> None:
        self.ticks = 0
        self.first_ns: int | None = None
        self.last_ns: int | None = None

    def tick(self, stamp_ns: int) -> None:
        """One answered sensor message stamped ``stamp_ns``."""
        if self.first_ns is None:
            self.first_ns = int(stamp_ns)
        self.last_ns = int(stamp_ns)
        self.ticks += 1

    def reset(self) -> None:
        """A new epoch (the clock jumped back): count from its first tick."""
        self.__init__()

    def diagnostics(self) -> dict[str, float]:
        """``span_ticks``, ``span_first_stamp_s``, ``span_last_stamp_s`` (the stamps -1 before
        the first tick)."""
        return {'span_ticks': float(self.ticks),
                'span_first_stamp_s': -1.0 if self.first_ns is None else self.first_ns / 1e9,
                'span_last_stamp_s': -1.0 if self.last_ns is None else self.last_ns / 1e9}


def answered_share(ticks: float, first_s: float, last_s: float, period_s: float) -> float | None:
    """ticks / (sensor messages published from the first to the last tick's stamp, both
    included) for a sensor published every ``period_s``; None without a tick."""
    if ticks <= 0 or first_s < 0 or last_s < first_s or period_s <= 0:
        return None
    return ticks / (round((last_s - first_s) / period_s) + 1)
