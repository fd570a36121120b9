"""Link faults injected at the source: seeded publication drops and a publication delay (ROS-free).

The bridge decides for every publication of a listed topic whether it is dropped
(:func:`dropped`, a pure function of the seed, the topic and the step index: the same run drops
the same samples, in lockstep and realtime alike, independent of the order of the other
topics), and sends a delayed topic's messages through a :class:`DelayLine` (a thread that
publishes each message ``delay_s`` of wall time after it was handed over, in order).
Parameters: ``drop_topics``, ``drop_fraction``, ``drop_seed``, ``delay_topics``,
``publish_delay_s`` (:class:`mm_sim_bridge.params.SimBridgeParams`; docs/fault_handling.md).
"""
from __future__ import annotations

import collections
import threading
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
    """Publish messages ``delay_s`` [wall s] after :meth:`push`, in push order, from one thread.

    Each pushed message must be owned by the line (serialized bytes or a copy). ``publish`` is
    called with the message; errors while publishing (the context shutting down) end the thread.
    """

    def __init__(self, delay_s: float):
        if not delay_s > 0.0:
            raise ValueError(f'delay_s must be > 0, got {delay_s}')
        self.delay_s = float(delay_s)
        self._q: collections.deque = collections.deque()
        self._cv = threading.Condition()
        self._stop = False
        self.published = 0
        self.lateness_s: list[float] = []     # actual - intended publication time, per message
        self._thread = threading.Thread(target=self._run, name='delay_line', daemon=True)
        self._thread.start()

    def push(self, publish, msg) -> None:
        with self._cv:
            self._q.append((time.perf_counter() + self.delay_s, publish, msg))
            self._cv.notify()

    def _run(self) -> None:
        while True:
            with self._cv:
                while not self._q and not self._stop:
                    self._cv.wait()
                if self._stop:
                    return
                due, publish, msg = self._q[0]
            wait = due - time.perf_counter()
            if wait > 0:
                time.sleep(wait)
            with self._cv:
                if self._stop:
                    return
                self._q.popleft()
            try:
                publish(msg)
            except Exception:   # noqa: BLE001 - the context went away at shutdown
                return
            self.published += 1
            late = time.perf_counter() - due
            if len(self.lateness_s) < 100_000:
                self.lateness_s.append(late)

    def close(self) -> None:
        with self._cv:
            self._stop = True
            self._cv.notify()
        self._thread.join(timeout=1.0)
