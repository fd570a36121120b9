"""Command age: from the joint-state stamp a torque command answers to the step it is applied.

The bridge (like a drive that echoes its applied torque) reports in the /joint_states of step k
the torque applied over the step before, ``effort[k] = tau(k - 1)``. A command that is applied
unclamped comes back bit for bit, so the controller can match each echo to the command it sent
and to the stamp that command answered:

    age = (stamp(k) - period) - answered_stamp

0 in lockstep (the command answering step j is applied at step j), one period in realtime when the
reply makes it before the next step. Echoes that match nothing (clamped commands, the bridge
holding the arm, commands lost) are counted as unmatched. ROS-free; integer nanoseconds.
"""
from __future__ import annotations

from collections import Counter, OrderedDict


class CommandAgeTracker:
    """Matches applied-effort echoes to sent commands and keeps the ages [ns]."""

    def __init__(self, keep: int = 64) -> None:
        self._sent: OrderedDict[tuple, int] = OrderedDict()
        self._keep = keep
        self.ages_ns: Counter[int] = Counter()    # age [ns] -> how many commands had it
        self.unmatched = 0

    def sent(self, tau, answered_stamp_ns: int) -> None:
        """A command ``tau`` (6 floats) was published in reply to the state of that stamp."""
        key = tuple(tau)
        self._sent[key] = int(answered_stamp_ns)
        self._sent.move_to_end(key)
        while len(self._sent) > self._keep:
            self._sent.popitem(last=False)

    def echoed(self, effort, stamp_ns: int, period_ns: int) -> int | None:
        """The state of ``stamp_ns`` reports ``effort`` applied over the step before: returns the
        age [ns] of the matching command (None when no sent command matches)."""
        answered = self._sent.pop(tuple(effort), None)
        if answered is None:
            self.unmatched += 1
            return None
        age = int(stamp_ns) - int(period_ns) - answered
        self.ages_ns[age] += 1
        return age

    def percentile_ns(self, q: float) -> int | None:
        """The smallest age with at least ``q`` percent of the matched commands at or below it
        (None before the first match). Ages are whole steps, so a histogram holds them all."""
        total = sum(self.ages_ns.values())
        if not total:
            return None
        need, seen = q / 100.0 * total, 0
        for age in sorted(self.ages_ns):
            seen += self.ages_ns[age]
            if seen >= need:
                return age
        return max(self.ages_ns)

    def summary_ms(self) -> dict[str, float]:
        """p50, p99, max of the ages [ms] and the counts (matched, unmatched)."""
        n = sum(self.ages_ns.values())
        out = {'command_age_matched': float(n), 'command_age_unmatched': float(self.unmatched)}
        if n:
            out.update(command_age_p50_ms=self.percentile_ns(50) / 1e6,
                       command_age_p99_ms=self.percentile_ns(99) / 1e6,
                       command_age_max_ms=max(self.ages_ns) / 1e6)
        return out
