"""A Nav2 regulated-pure-pursuit-style peer (geometric, not time-parameterised), scaled to this base.

Lookahead point at arc length L ahead of the closest path point, curvature kappa = 2 y_L / |p_L|^2 in
the base frame, omega = v kappa, the linear speed regulated down on tight curvature (RPP's
``regulated_linear_scaling_min_radius``) and by the same laser speed scale as the other controllers.
Defaults scaled from RPP (lookahead 0.6 m, min radius 0.9 m for a ~0.5 m robot) to this base at 0.2 m/s:
lookahead 0.3 m (the peer of docs/mm_platform_ctrl.md), min radius 0.25 m.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import InvalidLawSetting


@dataclass(frozen=True)
class PurePursuitParams:
    lookahead_m: float = 0.3
    min_radius_m: float = 0.25
    min_speed_mps: float = 0.05

    def __post_init__(self):
        if not self.lookahead_m > 0.0:
            raise InvalidLawSetting(f'lookahead_m must be > 0, got {self.lookahead_m}')


class PolylinePath:
    """A dense polyline of the path with its arc length and the path parameter s of each vertex."""

    def __init__(self, s_samples: np.ndarray, points: np.ndarray):
        self.s = np.asarray(s_samples, dtype=float)
        self.p = np.asarray(points, dtype=float)
        seg = np.hypot(*np.diff(self.p, axis=0).T)
        self.arc = np.concatenate(([0.0], np.cumsum(seg)))

    def closest(self, p, hint: int | None = None, window: int = 400) -> int:
        if hint is None:
            lo, hi = 0, len(self.p)
        else:
            lo, hi = max(hint - 20, 0), min(hint + window, len(self.p))
        d = np.sum((self.p[lo:hi] - np.asarray(p)[:2]) ** 2, axis=1)
        return lo + int(np.argmin(d))

    def at_arc(self, arc: float) -> np.ndarray:
        arc = min(max(arc, 0.0), self.arc[-1])
        i = int(np.searchsorted(self.arc, arc))
        if i <= 0:
            return self.p[0]
        a0, a1 = self.arc[i - 1], self.arc[i]
        w = 0.0 if a1 == a0 else (arc - a0) / (a1 - a0)
        return (1.0 - w) * self.p[i - 1] + w * self.p[i]


def pure_pursuit_command(pose, path: PolylinePath, index: int, speed_mps: float,
                         params: PurePursuitParams) -> tuple[float, float, float]:
    """(v [m/s], omega [rad/s], kappa [1/m]) towards the lookahead point.

    Args:
        pose: (x, y, theta) of the base [m, m, rad].
        index: the closest vertex (from :meth:`PolylinePath.closest`).
        speed_mps: desired speed (nominal times the speed-law scale).
    """
    x, y, th = pose
    target = path.at_arc(path.arc[index] + params.lookahead_m)
    dx, dy = target[0] - x, target[1] - y
    c, s = math.cos(th), math.sin(th)
    xl, yl = c * dx + s * dy, -s * dx + c * dy
    d2 = xl * xl + yl * yl
    kappa = 0.0 if d2 < 1e-12 else 2.0 * yl / d2
    v = speed_mps
    if abs(kappa) > 1e-9 and 1.0 / abs(kappa) < params.min_radius_m and v > 0.0:
        v = max(v * (1.0 / abs(kappa)) / params.min_radius_m, min(params.min_speed_mps, v))
    return v, v * kappa, kappa
