"""Link faults injected at the source: seeded publication drops and a publication delay (ROS-free).

The bridge decides for every publication of a listed topic whether it is dropped
(:func:`dropped`, a pure function of the seed, the topic and the step index: the same run drops
the same samples, in lockstep and realtime alike, independent of the order of the other
topics), and sends a delayed topic's messages through a :class:`DelayLine` (held and published
``delay_s`` of wall time after they were due, in order, by the bridge's stepping loop).
Parameters: ``drop_topics``, ``drop_fraction``, ``drop_seed``, ``delay_topics``,
``publish_delay_s`` (:class:`mm_sim_bridge.params.SimBridgeParams`; docs/fault_handling.md).
"""
from __future__ import annotations

import collections
import time

DROPPABLE_TOPICS = ('joint_states', 'wrist_ft', 'odom', 'scan')
_MASK = (1 << 64) - 1


def _splitmix64(x: int) -> int:
    """One step of splitmix64 (Steele, Lea, Flood 2014): a 64-bit mix of ``x``."""
    x = (x + 0x9E3779B97F4A7C15) & _MASK
    x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
    x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & _MASK
    return x ^ (x >> 31)


def drop_uniform(seed: int, topic: str, step: int) -> float:
    """The publication's uniform number in [0, 1): a hash of (seed, topic, step)."""
    t = DROPPABLE_TOPICS.index(topic)
    h = _splitmix64(_splitmix64(_splitmix64(int(seed) & _MASK) ^ t) ^ (int(step) & _MASK))
    return (h >> 11) * (1.0 / (1 << 53))


def dropped(seed: int, topic: str, step: int, fraction: float) -> bool:
    """Whether the publication of ``topic`` at bridge step ``step`` is dropped.

    Each publication is dropped independently with probability ``fraction`` (Bernoulli), drawn
    from :func:`drop_uniform`, so the share of dropped samples tends to ``fraction``.
    """
    return fraction > 0.0 and drop_uniform(seed, topic, step) < fraction


class DelayLine:
    """Messages held back and published ``delay_s`` [wall s] after their due time, in order.

    No thread of its own: the bridge's stepping loop calls :meth:`pump` at every step and sleeps
    no later than :meth:`next_due`, so a delayed sample goes out from the thread that steps the
    physics, between two steps (a second thread publishing 1000 messages a second cost the bridge
    0.1-0.3 of a CPU in GIL hand-overs and wake-ups). ``push`` takes the wall time the sample
    was due without the fault (the step's scheduled wall time in realtime); each pushed message
    must be owned by the line (serialized bytes or a copy).
    """

    def __init__(self, delay_s: float):
        if not delay_s > 0.0:
            raise ValueError(f'delay_s must be > 0, got {delay_s}')
        self.delay_s = float(delay_s)
        self._q: collections.deque = collections.deque()
        self.published = 0
        self.lateness_s: collections.deque = collections.deque(maxlen=1000)  # actual - intended

    def push(self, publish, msg, now: float) -> None:
        """Hold ``msg`` for ``publish(msg)`` at ``now + delay_s`` (``now``: perf_counter s)."""
        self._q.append((now + self.delay_s, publish, msg))

    def next_due(self) -> float | None:
        """The perf_counter time the oldest held message is due, or None."""
        return self._q[0][0] if self._q else None

    def pump(self, now: float | None = None) -> int:
        """Publish every held message due by ``now`` (perf_counter s; default: the time now),
        oldest first; the number published. An error while publishing (the context shutting
        down) propagates."""
        q = self._q
        n = 0
        if now is None:
            now = time.perf_counter()
        while q and q[0][0] <= now:
            due, publish, msg = q.popleft()
            publish(msg)
            n += 1
            self.lateness_s.append(time.perf_counter() - due)
        self.published += n
        return n

    def close(self) -> None:
        """Forget what is still held (published no more)."""
        self._q.clear()
