"""Detect a clock that jumped backwards (a simulation reset) from the stamps of a node's inputs.

Pure (no rclpy). Each input is one publisher's stream, whose stamps never decrease while its
clock runs forward (DDS keeps one writer's order); different inputs may be processed in any
order, so they are not compared with each other. A stamp older than the last one of the same
input starts a new *epoch*: the node resets the state that belongs to the old timeline (laws,
integrators, stamp-keyed buffers) and goes on. The reset also forgets every input's last stamp,
so the other inputs, whose first samples of the new timeline come next, do not reset it again.

docs/fault_handling.md, "Clock jumps backwards".
"""
from __future__ import annotations


class StampEpochs:
    """Per-input last stamps; :meth:`observe` says when a sample begins a new epoch."""

    def __init__(self) -> None:
        self._last: dict[str, int] = {}
        self.resets = 0
        self.last_jump_ns = 0      # how far the last jump went back [ns]

    def observe(self, name: str, stamp_ns: int) -> bool:
        """Note a valid sample of ``name`` stamped ``stamp_ns``; True when it is older than the
        last sample of that input (a new epoch: reset the node's state, then use the sample)."""
        last = self._last.get(name)
        if last is not None and stamp_ns < last:
            self.resets += 1
            self.last_jump_ns = last - stamp_ns
            self._last = {name: stamp_ns}
            return True
        self._last[name] = stamp_ns
        return False

    def diagnostics(self) -> dict:
        """``clock_resets`` and ``clock_jump_back_s`` (of the last reset) for /diagnostics."""
        return {'clock_resets': self.resets, 'clock_jump_back_s': self.last_jump_ns / 1e9}
