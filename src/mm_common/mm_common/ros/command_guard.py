"""The last check before an actuator command leaves a node: finite, right size, within limits.

The laws already produce finite, clamped commands (by construction); this guard at the publisher
makes that a checked property. :func:`guard_command` is the pure rule, :class:`CommandGuard` adds
the counters for /diagnostics and a throttled log line:

* wrong size or any non-finite value: the whole command is replaced by the node's safe
  ``fallback`` (itself checked; zeros when it fails too), reason ``wrong_size`` / ``non_finite``;
* a value beyond its limit: clipped to ``[-limit, limit]``, reason ``clamped``.
"""
from __future__ import annotations

import time
from collections.abc import Callable, Sequence

import numpy as np


def guard_command(values, limits: Sequence[float], fallback=None) -> tuple[np.ndarray, str | None]:
    """(command, reason) for ``values`` against the symmetric ``limits`` (> 0, one per entry).

    ``reason`` is None for a command that passes unchanged, else ``wrong_size``,
    ``non_finite`` (replaced by ``fallback``, or zeros; a callable ``fallback`` is called only
    then) or ``clamped``. The returned command
    always has ``len(limits)`` finite entries within the limits.
    """
    if isinstance(values, np.ndarray) and isinstance(limits, np.ndarray) and \
            values.shape == limits.shape and values.ndim == 1:
        # the 1 kHz case (a law's float array against the node's limits): the same rule on
        # Python floats, a few microseconds instead of a dozen NumPy calls
        vals, lims = values.tolist(), limits.tolist()
        if all(-b <= x <= b for x, b in zip(vals, lims)):   # False for NaN, too
            return values.astype(float, copy=False), None
    lim = np.asarray(limits, dtype=float)
    try:
        v = np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        v = None
    reason = None
    if v is None or v.shape != lim.shape:
        reason = 'wrong_size'
    elif not np.all(np.isfinite(v)):
        reason = 'non_finite'
    if reason is not None:
        if callable(fallback):
            fallback = fallback()
        fb = np.zeros(lim.shape) if fallback is None else np.asarray(fallback, dtype=float)
        if fb.shape != lim.shape or not np.all(np.isfinite(fb)):
            fb = np.zeros(lim.shape)
        return np.clip(fb, -lim, lim), reason
    if np.any(np.abs(v) > lim):
        return np.clip(v, -lim, lim), 'clamped'
    return v, None


class CommandGuard:
    """:func:`guard_command` with counters (``command_<reason>``) and one log line per burst.

    Args:
        name: the command's name in the log (its topic).
        limits: the symmetric limits, one per entry.
        logger: ``warning``-capable logger or None.
        throttle_s: at most one log line per this wall time [s].
        log_clamped: log clamping too (a law that saturates by design clamps every tick).
    """

    REASONS = ('wrong_size', 'non_finite', 'clamped')

    def __init__(self, name: str, limits: Sequence[float], logger=None, throttle_s: float = 5.0,
                 log_clamped: bool = False, wall: Callable[[], float] = time.monotonic):
        self.name = name
        self.limits = np.asarray(limits, dtype=float)
        if self.limits.ndim != 1 or not np.all(self.limits > 0) or \
                not np.all(np.isfinite(self.limits)):
            raise ValueError(f'{name}: command limits must be finite and > 0, got {limits}')
        self._log = logger
        self._throttle_s = throttle_s
        self._log_clamped = log_clamped
        self._wall = wall
        self._last_log = -1e18
        self.counts = {r: 0 for r in self.REASONS}
        self.checked = 0

    def check(self, values, fallback=None) -> np.ndarray:
        """The command to publish (see :func:`guard_command`)."""
        out, reason = guard_command(values, self.limits, fallback)
        self.checked += 1
        if reason is not None:
            self.counts[reason] += 1
            if (reason != 'clamped' or self._log_clamped) and self._log is not None:
                now = self._wall()
                if now - self._last_log >= self._throttle_s:
                    self._last_log = now
                    self._log.warning(f'{self.name}: command {reason} at the publisher; '
                                      f'sent the safe command (counts in /diagnostics)')
        return out

    def diagnostics(self) -> dict[str, int]:
        return {f'command_{r}': c for r, c in self.counts.items()}
