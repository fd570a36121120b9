"""Per-input health of a node: which inputs are stale, and rejected messages by input and reason.

Every node that commands an actuator declares its inputs here (:meth:`InputHealth.add`), reports
each input's freshness as its control tick judges it (:meth:`InputHealth.set_stale`: the rule,
sim or wall time, stays the node's, documented in docs/fault_handling.md) and each message it
rejects (:meth:`InputHealth.rejected` with a short reason such as ``non_finite``,
``wrong_size``, ``wrong_names``, ``wrong_frame``, ``out_of_range``). It

* logs a transition to stale and back once each (not once per tick);
* logs rejections once per burst: the first rejection of an input is logged at once, later ones
  are counted and summarised by the first rejection after ``throttle_s`` (wall) has passed;
* gives the /diagnostics values (:meth:`InputHealth.diagnostics`): ``stale_inputs`` (comma-separated
  names or ``none``), one ``stale.<input>`` key per input (True/False), ``stale_episodes.<input>``,
  ``rejected.<input>.<reason>`` per reason seen and ``rejected_total``.

ROS-free (the logger is any object with ``warning`` and ``info``).
"""
from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field


@dataclass
class _Input:
    name: str
    topic: str
    safe_behaviour: str
    stale: bool = False
    stale_episodes: int = 0
    rejected: dict[str, int] = field(default_factory=dict)
    unlogged: int = 0          # rejections since the last log line
    last_log_wall: float = -1e18


class InputHealth:
    """Stale flags and rejection counters of one node's inputs.

    Args:
        logger: receives the throttled warnings (``warning`` / ``info``); None: silent.
        throttle_s: at most one rejection line per input per this wall time [s].
        wall: the wall clock [s] (tests pass a fake).
    """

    def __init__(self, logger=None, throttle_s: float = 5.0,
                 wall: Callable[[], float] = time.monotonic):
        self._log = logger
        self.throttle_s = float(throttle_s)
        self._wall = wall
        self._inputs: dict[str, _Input] = {}
        self.log_lines = 0

    def add(self, name: str, topic: str, safe_behaviour: str = '') -> None:
        """Declare one input (``name`` is the diagnostics key, ``topic`` for the log)."""
        self._inputs[name] = _Input(name, topic, safe_behaviour)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self._inputs)

    def set_stale(self, name: str, stale: bool) -> bool:
        """Record the freshness the node judged for ``name``; returns ``stale``. A change is
        logged once (stale: with the safe behaviour; back: recovered)."""
        inp = self._inputs[name]
        stale = bool(stale)
        if stale != inp.stale:
            inp.stale = stale
            if stale:
                inp.stale_episodes += 1
                what = f': {inp.safe_behaviour}' if inp.safe_behaviour else ''
                self._warn(f'input {inp.topic} stale{what}')
            else:
                self._info(f'input {inp.topic} fresh again: resuming')
        return stale

    def is_stale(self, name: str) -> bool:
        return self._inputs[name].stale

    def stale_inputs(self) -> tuple[str, ...]:
        return tuple(n for n, i in self._inputs.items() if i.stale)

    def rejected(self, name: str, reason: str, detail: str = '') -> None:
        """Count one rejected message of ``name`` for ``reason`` (logged once per burst)."""
        inp = self._inputs[name]
        inp.rejected[reason] = inp.rejected.get(reason, 0) + 1
        inp.unlogged += 1
        now = self._wall()
        if now - inp.last_log_wall >= self.throttle_s:
            more = f' ({inp.unlogged - 1} more rejected since the last report)' \
                if inp.unlogged > 1 else ''
            self._warn(f'rejected {inp.topic}: {reason}{" (" + detail + ")" if detail else ""}'
                       f'{more}; counted in /diagnostics rejected.{name}.*')
            inp.last_log_wall = now
            inp.unlogged = 0

    def rejected_count(self, name: str, reason: str | None = None) -> int:
        r = self._inputs[name].rejected
        return sum(r.values()) if reason is None else r.get(reason, 0)

    def diagnostics(self) -> dict[str, object]:
        stale = self.stale_inputs()
        out: dict[str, object] = {'stale_inputs': ','.join(stale) if stale else 'none'}
        total = 0
        for n, i in self._inputs.items():
            out[f'stale.{n}'] = i.stale
            out[f'stale_episodes.{n}'] = i.stale_episodes
            for reason, c in sorted(i.rejected.items()):
                out[f'rejected.{n}.{reason}'] = c
                total += c
        out['rejected_total'] = total
        return out

    def _warn(self, text: str) -> None:
        self.log_lines += 1
        if self._log is not None:
            self._log.warning(text)

    def _info(self, text: str) -> None:
        self.log_lines += 1
        if self._log is not None:
            self._log.info(text)
