"""The control period measured from successive state stamps (ROS-free, for every controller).

A law that integrates or differentiates over the period uses the time that really passed between
the state it answered last and this one, not the nominal period: in realtime mode samples arrive
late, are dropped or bunch up. In lockstep the stamps are exact multiples of the step and the
measured period is the nominal one exactly, so lockstep runs give the same numbers either way.
"""
from __future__ import annotations

import math

from .errors import InvalidParameter

NS_PER_S = 1e9


class MeasuredPeriod:
    """dt_k = t_k − t_{k−1} [s] from the stamps of successive ticks.

    The stamps are rounded to integer nanoseconds (what ROS stamps hold) and their difference is
    divided by 10⁹, so stamps at multiples of the step give the nominal value to the last bit
    (1 000 000 / 10⁹ == 0.001). The first stamp, a non-finite one and a non-positive difference (a
    repeated or backward stamp) give the nominal period; a positive difference is bounded to
    [min_ratio, max_ratio] × nominal (a pause or a run of lost samples does not make a law
    integrate over seconds, a burst does not make it divide by microseconds).

    Args:
        nominal_s: the nominal period [s], > 0.
        min_ratio, max_ratio: the bounds as fractions of it, 0 < min_ratio <= 1 <= max_ratio.
    """

    def __init__(self, nominal_s: float, min_ratio: float = 0.1, max_ratio: float = 10.0):
        if not (math.isfinite(nominal_s) and nominal_s > 0.0):
            raise InvalidParameter(f'nominal period must be finite and > 0 [s], got {nominal_s}')
        if not 0.0 < min_ratio <= 1.0 <= max_ratio:
            raise InvalidParameter('period bounds need 0 < min_ratio <= 1 <= max_ratio, got '
                                   f'{min_ratio}, {max_ratio}')
        self.nominal_s = nominal_s
        self.min_s = min_ratio * nominal_s
        self.max_s = max_ratio * nominal_s
        self._prev_ns: int | None = None

    @property
    def started(self) -> bool:
        """A finite stamp has been seen."""
        return self._prev_ns is not None

    def update(self, t_s: float) -> float:
        """The period [s] ending at stamp t_s [s] (see the class docstring for the fallbacks)."""
        if not math.isfinite(t_s):
            return self.nominal_s
        ns = round(t_s * NS_PER_S)
        prev, self._prev_ns = self._prev_ns, ns
        if prev is None or ns <= prev:
            return self.nominal_s
        return min(max((ns - prev) / NS_PER_S, self.min_s), self.max_s)
