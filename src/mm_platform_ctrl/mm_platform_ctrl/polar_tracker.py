"""Tracking circles and ellipses: the polar controller (3.14)-(3.28) with its errata (docs/errata.md#eq-3-23).

Polar coordinates about the path centre (3.14) with psi = atan2(y, x); the model (3.18). The law is
the time-based u(x, t) whose time dependence enters through the motion reference psi_d = s = v(t),
psi_d' = s'; the non-time form replaces t by T(x) = v^-1(psi) with psi unwrapped, i.e. psi_d = psi.

    u_1 = r (psi_d' - k_1 e_psi) / sin(theta - psi)                  (3.19), e_psi wrapped
    g_1 = psi + atan2(r (psi_d' - k_1 e_psi), r_d' - k_2 e_r)        (3.23) corrected (cot(theta-psi) = X)
    g_2 = atan(l / u_1 (g_1' - k_3 e_theta))                          (3.25) (the factor l (3.28) drops)
    u_2 = g_2' - k_4 e_phi                                           (3.27)

g_1' and g_2' are the derivatives along the closed loop (3.18), here evaluated as central differences
of g_1 and g_2 along the model's flow (exact to O(h^2); g_2' nests the difference of g_1').

:class:`PolarTracker` puts the law behind the path-tracker interface the platform's laws compose
(projection, s range, steering demand, command).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mm_common.frames import wrap_angle

from .errors import NotHurwitz
from .paths import PolarPath
from .reference_projection import AngleUnwrapper


@dataclass(frozen=True)
class PolarTrackerGains:
    """k_1..k_4 of (3.28) [1/s], all > 0 (the text: 1, 0.4, 8, 3)."""

    k1: float = 1.0
    k2: float = 0.4
    k3: float = 8.0
    k4: float = 3.0

    def __post_init__(self):
        for n in ('k1', 'k2', 'k3', 'k4'):
            v = getattr(self, n)
            if not (math.isfinite(v) and v > 0.0):
                raise NotHurwitz(f'polar gain {n} must be > 0 (each error loop of (3.20)-(3.27) is '
                                 f'e\' = -k e), got {v}')


@dataclass(frozen=True)
class PolarTrackerOutput:
    u1: float
    u2: float
    e_r: float       # r - r_d [m]
    e_psi: float     # wrapped psi - psi_d [rad]
    e_theta: float   # wrapped theta - g_1 [rad]
    e_phi: float     # phi - g_2 [rad]
    g1: float
    g2: float


def _reference(path: PolarPath, s: float, ds: float, tau: float):
    psi_d = s + ds * tau
    return psi_d, ds, path.r(psi_d), path.r(psi_d, 1) * ds


def _u1_and_g1(x, y, th, tau, s, ds, path, g: PolarTrackerGains):
    cx, cy = path.centre
    r = math.hypot(x - cx, y - cy)
    psi = math.atan2(y - cy, x - cx)
    psi_d, dpsi_d, r_d, dr_d = _reference(path, s, ds, tau)
    e_psi = wrap_angle(psi - psi_d)
    om = dpsi_d - g.k1 * e_psi
    sd = math.sin(th - psi)
    if abs(sd) < 1e-2:
        sd = math.copysign(1e-2, sd if sd != 0.0 else 1.0)
    u1 = r * om / sd
    g1 = psi + math.atan2(r * om, dr_d - g.k2 * (r - r_d))
    return u1, g1, r, psi, e_psi, r - r_d


def _dg1(x, y, th, tau, s, ds, path, g, h):
    u1, g1, *_ = _u1_and_g1(x, y, th, tau, s, ds, path, g)
    vx, vy = u1 * math.cos(th), u1 * math.sin(th)
    _, gp, *_ = _u1_and_g1(x + h * vx, y + h * vy, th, tau + h, s, ds, path, g)
    _, gm, *_ = _u1_and_g1(x - h * vx, y - h * vy, th, tau - h, s, ds, path, g)
    return wrap_angle(gp - gm) / (2.0 * h), u1, g1


def _g2(x, y, th, tau, s, ds, path, g, l, h):
    dg1, u1, g1 = _dg1(x, y, th, tau, s, ds, path, g, h)
    e_th = wrap_angle(th - g1)
    if abs(u1) < 1e-6:
        u1 = math.copysign(1e-6, u1 if u1 != 0.0 else 1.0)
    return math.atan(l / u1 * (dg1 - g.k3 * e_th)), u1, g1, e_th


def polar_tracker_law(state, s: float, ds: float, path: PolarPath, gains: PolarTrackerGains,
                      wheelbase_m: float, min_rate: float = 1e-5, h_outer_s: float = 1e-3,
                      h_inner_s: float = 1e-4) -> PolarTrackerOutput:
    """The feedback (3.28) (corrected) at state (x, y, theta, phi) and motion reference psi_d = s.

    Args:
        state: (4,) (x [m], y [m], theta [rad], phi [rad]) in the frame of the path's centre.
        s: psi_d [rad] (unwrapped; the non-time controller passes the unwrapped measured psi).
        ds: psi_d' [rad/s] (the speed law's rate).
        path: r_d(psi) and centre.
        gains: k_1..k_4.
        wheelbase_m: l [m].
        min_rate: below this |psi_d'| (s frozen) the law returns u = 0.

    Returns:
        u_1 [m/s], u_2 [rad/s], the errors and g_1, g_2.
    """
    x, y, th, ph = (float(v) for v in state)
    l = wheelbase_m
    g = gains
    u1, g1, r, psi, e_psi, e_r = _u1_and_g1(x, y, th, 0.0, s, ds, path, g)
    if abs(ds) < min_rate and abs(e_psi) < 1e-9:
        return PolarTrackerOutput(0.0, 0.0, e_r, e_psi, wrap_angle(th - g1), float('nan'), g1,
                                  float('nan'))
    g2, u1, g1, e_th = _g2(x, y, th, 0.0, s, ds, path, g, l, h_inner_s)
    vx, vy, om = u1 * math.cos(th), u1 * math.sin(th), u1 * math.tan(ph) / l
    ho = h_outer_s
    gp = _g2(x + ho * vx, y + ho * vy, th + ho * om, ho, s, ds, path, g, l, h_inner_s)[0]
    gm = _g2(x - ho * vx, y - ho * vy, th - ho * om, -ho, s, ds, path, g, l, h_inner_s)[0]
    dg2 = (gp - gm) / (2.0 * ho)
    e_phi = ph - g2
    u2 = dg2 - g.k4 * e_phi
    return PolarTrackerOutput(u1, u2, e_r, e_psi, e_th, e_phi, g1, g2)


class PolarTracker:
    """The polar controller on a :class:`PolarPath` as a path tracker: projection s = psi
    (unwrapped, its only state), s over the path's turns from the start, the law's steering
    demand g_2 and its command (3.28).

    Args:
        path: r_d(psi) and centre; gains: k_1..k_4; wheelbase_m: l [m].
    """

    def __init__(self, path: PolarPath, gains: PolarTrackerGains, wheelbase_m: float):
        self.path = path
        self.gains = gains
        self.wheelbase_m = wheelbase_m
        self._unwrap = AngleUnwrapper()

    def project(self, x: float, y: float) -> float:
        """psi = atan2(y, x) about the centre [rad], unwrapped along the calls (3.14)."""
        return self._unwrap(self.path.project((x, y)))

    def s_range(self, gamma: float) -> tuple[float, float]:
        """(s_start, s_end) [rad]: from the start's psi over the path's turns."""
        return gamma, gamma + 2.0 * math.pi * self.path.turns

    def steering_demand(self, pose, s: float, ds: float) -> float:
        """g_2 [rad] of (3.25) at phi = 0; 0 where the law is undefined."""
        x, y, th = pose
        o = polar_tracker_law((x, y, th, 0.0), s, ds, self.path, self.gains, self.wheelbase_m)
        return o.g2 if math.isfinite(o.g2) else 0.0

    def command(self, state, s: float, ds: float) -> tuple[float, float, dict]:
        """(u_1 [m/s], u_2 [rad/s], channels {e_r_m, e_psi_rad, e_theta_rad, e_phi_rad, e_x_m,
        e_y_m}) at (x, y, theta, phi); e_x, e_y against the path point at psi = s."""
        o = polar_tracker_law(state, s, ds, self.path, self.gains, self.wheelbase_m)
        pd = self.path.point(np.array([s]))[0]
        return o.u1, o.u2, {'e_r_m': o.e_r, 'e_psi_rad': o.e_psi, 'e_theta_rad': o.e_theta,
                            'e_phi_rad': o.e_phi, 'e_x_m': state[0] - pd[0],
                            'e_y_m': state[1] - pd[1]}
