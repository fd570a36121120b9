"""Reference projections gamma with gamma(x_d(s)) = s (2.2), virtual time (2.3), conversion (2.4).

A time-based feedback u(x, t) tracks y_d(v(t)). With a projection gamma and the speed law's
inverse v^-1, the non-time feedback is u(x, T(x)) with T(x) = v^-1(gamma(x)) (2.3)-(2.4).
The paths' own projections (s = x, s = psi) are ``SinePath.project`` and ``PolarPath.project`` of
:mod:`mm_platform_ctrl.paths`.
"""
from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from mm_common.frames import wrap_angle


class AngleUnwrapper:
    """Turns a sequence of wrapped angles into a continuous one (the polar virtual time needs the
    unwrapped psi, docs/errata.md#eq-3-14). Holds only the previous value."""

    def __init__(self, initial: float | None = None):
        self.value = initial

    def __call__(self, wrapped: float) -> float:
        if self.value is None:
            self.value = float(wrapped)
        else:
            self.value = self.value + wrap_angle(wrapped - self.value)
        return self.value


def project_orthogonal(position_xy, curve: Callable[[np.ndarray], np.ndarray],
                       s_lo: float, s_hi: float, samples: int = 2001, iterations: int = 30) -> float:
    """gamma as the orthogonal projection: the s in [s_lo, s_hi] minimising |p - x_d(s)| (§2.2).

    Args:
        position_xy: (2,) point.
        curve: vectorised x_d(s): (n,) -> (n, 2).
        s_lo, s_hi: parameter interval searched.
    """
    p = np.asarray(position_xy, dtype=float)
    s = np.linspace(s_lo, s_hi, samples)
    d = np.sum((curve(s) - p) ** 2, axis=1)
    i = int(np.argmin(d))
    lo, hi = s[max(i - 1, 0)], s[min(i + 1, samples - 1)]
    g = (math.sqrt(5.0) - 1.0) / 2.0
    for _ in range(iterations):          # golden section on the bracketing interval
        a, b = hi - g * (hi - lo), lo + g * (hi - lo)
        fa = float(np.sum((curve(np.array([a]))[0] - p) ** 2))
        fb = float(np.sum((curve(np.array([b]))[0] - p) ** 2))
        if fa < fb:
            hi = b
        else:
            lo = a
    return 0.5 * (lo + hi)


def virtual_time(x, projection: Callable, speed_law_inverse: Callable[[float], float]) -> float:
    """T(x) = v^-1(gamma(x)) [s], (2.3)."""
    return float(speed_law_inverse(projection(x)))


def to_non_time(feedback: Callable, projection: Callable,
                speed_law_inverse: Callable[[float], float]) -> Callable:
    """Convert a time-based feedback u(x, t) into the non-time feedback x -> u(x, T(x)), (2.4).

    Args:
        feedback: u(x, t).
        projection: gamma(x), satisfying gamma(x_d(s)) = s.
        speed_law_inverse: v^-1(s) [s].
    """
    def u_non_time(x):
        return feedback(x, virtual_time(x, projection, speed_law_inverse))
    return u_non_time
