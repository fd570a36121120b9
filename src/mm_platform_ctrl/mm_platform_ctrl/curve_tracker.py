"""Tracking curves without U-turns: the controller (3.2)-(3.13) for the car-like model (3.1).

The law is written as the time-based u(x, t) of §3.2.2 whose time dependence enters only through the
motion reference (s, s', s'', s''') = (v(t), v'(t), ...): x_d = s, y_d = y_d(s). The non-time form
(§3.3.1) is the same function with t replaced by the virtual time T(x) = v^-1(x), i.e. s = gamma(x) = x
(so x - x_d = 0) and s' the speed law's rate.

u_1 (3.2) is the relative-degree law (2.37) with r = 1 and k_1 = ``x_gain`` (= -1 in the text):
    u_1 = (x_d' + k_1 (x - x_d)) / cos(theta).
u_2 (3.11) linearises z_1..z_3 of (3.3) so that the errors (3.5) obey e' = u_1 A e (3.10), with
(3.7) corrected (docs/errata.md#eq-3-7: the first term is y_d''' / u_1^2).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .car_model import chained_coordinates
from .errors import NotHurwitz
from .paths import SinePath
from .relative_degree import check_relative_degree_gains, gains_from_poles, is_hurwitz


@dataclass(frozen=True)
class CurveTrackerGains:
    """Gains of (3.2) and (3.9).

    Attributes:
        a: (a_1, a_2, a_3) of the companion matrix A in (3.10) [1/m^3, 1/m^2, 1/m] (per metre of
           travel, since e' = u_1 A e).
        x_gain: k_1 of (2.37)/(3.2) [1/s], < 0 by (2.38).
    """

    a: tuple[float, float, float]
    x_gain: float = -1.0

    def __post_init__(self):
        check_relative_degree_gains([self.x_gain])
        poly = [1.0, -self.a[2], -self.a[1], -self.a[0]]
        if not is_hurwitz(poly):
            raise NotHurwitz(f'(3.10): A with a = {list(self.a)} has eigenvalues '
                             f'{np.round(np.roots(poly), 4).tolist()}, not all in Re < 0')

    @classmethod
    def from_poles(cls, poles, x_gain: float = -1.0) -> 'CurveTrackerGains':
        """Gains placing the eigenvalues of A at ``poles`` (the text: -3, -5 +- i)."""
        a = gains_from_poles(poles)
        if a.size != 3:
            raise NotHurwitz(f'(3.10) needs exactly 3 poles, got {len(poles)}')
        return cls(tuple(float(v) for v in a), x_gain)


@dataclass(frozen=True)
class CurveTrackerOutput:
    u1: float        # forward speed of the rear axle [m/s]
    u2: float        # steering rate [rad/s]
    e: tuple[float, float, float]   # (e_1 [m], e_2 [-], e_3 [1/m]) of (3.5)
    ex: float        # x - x_d [m]


def curve_tracker_law(state, s: float, ds: float, dds: float, path: SinePath,
                      gains: CurveTrackerGains, wheelbase_m: float, dddds: float = 0.0,
                      min_speed_mps: float = 1e-4) -> CurveTrackerOutput:
    """The feedback (3.13) u = (u_1, u_2) at state (x, y, theta, phi) and reference s.

    Args:
        state: (4,) (x [m], y [m], theta [rad], phi [rad]).
        s, ds, dds, dddds: motion reference x_d = s [m] and its time derivatives [m/s, m/s^2, m/s^3].
            The time-based controller passes s = v(t); the non-time one s = gamma(x) = x (t -> T(x)).
        path: y_d(x).
        gains: (a_1, a_2, a_3), k_1.
        wheelbase_m: l [m].
        min_speed_mps: below this |u_1| the car cannot steer (theta' = u_1 tan(phi) / l): u_2 = 0.

    Returns:
        u_1, u_2, the errors (3.5) and x - x_d.
    """
    x, y, th, ph = (float(v) for v in state)
    l = wheelbase_m
    k = gains.x_gain
    a1, a2, a3 = gains.a
    # reference and its derivatives: x_d = s, y_d = f(s)
    f1, f2, f3 = path.y(s, 1), path.y(s, 2), path.y(s, 3)
    yd = path.y(s)
    dyd = f1 * ds
    ddyd = f2 * ds * ds + f1 * dds
    dddyd = f3 * ds ** 3 + 3.0 * f2 * ds * dds + f1 * dddds
    # (3.2): w = x' = x_d' + k (x - x_d), u_1 = w / cos(theta)
    c, sn = math.cos(th), math.sin(th)
    if abs(c) < 1e-3:
        c = math.copysign(1e-3, c)
    w = ds + k * (x - s)
    dw = dds + k * (w - ds)
    ddw = dddds + k * (dw - dds)
    u1 = w / c
    e1 = y - yd
    if abs(u1) < min_speed_mps:
        return CurveTrackerOutput(u1, 0.0, (e1, float('nan'), float('nan')), x - s)
    tp = math.tan(ph)
    om = u1 * tp / l                                    # theta'
    du1 = dw / c + w * sn * om / c ** 2
    ddth0 = du1 * tp / l                                # theta'' = ddth0 + ddth_u u_2
    ddth_u = u1 / (l * math.cos(ph) ** 2)
    ddu1_0 = ddw / c + 2.0 * dw * sn * om / c ** 2 + w * (om ** 2 / c + sn * ddth0 / c ** 2
                                                          + 2.0 * sn ** 2 * om ** 2 / c ** 3)
    ddu1_u = w * sn * ddth_u / c ** 2
    # (3.7) corrected: D = y_d'''/u1^2 - 3 y_d'' u1'/u1^3 + 3 y_d' u1'^2/u1^4 - y_d' u1''/u1^3
    D0 = (dddyd / u1 ** 2 - 3.0 * ddyd * du1 / u1 ** 3 + 3.0 * dyd * du1 ** 2 / u1 ** 4
          - dyd * ddu1_0 / u1 ** 3)
    beta2 = -dyd * ddu1_u / u1 ** 3                     # (3.8): D = alpha_2 + beta_2 u_2
    z1, z2, z3, alpha1, beta1 = chained_coordinates((x, y, th, ph), u1, l)
    e2 = z2 - dyd / u1
    e3 = z3 - (ddyd / u1 - dyd * du1 / u1 ** 2) / u1
    den = beta1 - beta2
    if abs(den) < 1e-9:
        den = math.copysign(1e-9, den)
    u2 = (D0 - alpha1 + u1 * (a1 * e1 + a2 * e2 + a3 * e3)) / den     # (3.11)
    return CurveTrackerOutput(u1, u2, (e1, e2, e3), x - s)


class CurveTracker:
    """The curve controller on a :class:`SinePath` as a path tracker: projection s = gamma(x) = x,
    the path's own s range, the law's steering demand and its command (3.13).

    Args:
        path: y_d(x); gains: (a_1, a_2, a_3), k_1; wheelbase_m: l [m].
    """

    def __init__(self, path: SinePath, gains: CurveTrackerGains, wheelbase_m: float):
        self.path = path
        self.gains = gains
        self.wheelbase_m = wheelbase_m

    def project(self, x: float, y: float) -> float:
        """gamma(x) = x [m] (§3.3.1)."""
        return x

    def s_range(self, gamma: float) -> tuple[float, float]:
        """(s_start, s_end) [m]: the path's x interval, whatever the start."""
        return self.path.s_start, self.path.s_end

    def steering_demand(self, pose, s: float, ds: float) -> float:
        """The phi [rad] at which e_3 = 0 (z_3 = cos(theta) tan(phi) / l equal to its reference),
        by three fixed-point steps from phi = 0; 0 where the law is undefined."""
        x, y, th = pose
        l = self.wheelbase_m
        phi = 0.0
        for _ in range(3):
            o = curve_tracker_law((x, y, th, phi), s, ds, 0.0, self.path, self.gains, l)
            if not math.isfinite(o.e[2]):
                return 0.0
            ref = math.cos(th) * math.tan(phi) / l - o.e[2]
            c = math.cos(th) if abs(math.cos(th)) > 1e-3 else 1e-3
            phi = math.atan(l * ref / c)
        return phi

    def command(self, state, s: float, ds: float) -> tuple[float, float, dict]:
        """(u_1 [m/s], u_2 [rad/s], channels {e_x_m, e_y_m, e2, e3}) at (x, y, theta, phi)."""
        o = curve_tracker_law(state, s, ds, 0.0, self.path, self.gains, self.wheelbase_m)
        return o.u1, o.u2, {'e_x_m': o.ex, 'e_y_m': o.e[0], 'e2': o.e[1], 'e3': o.e[2]}
