"""Desired paths of Chapter 3: graphs y = A sin(k x) + y0 (s = x) and star-shaped closed curves about a
centre (circle, ellipse r_d(psi) = ab / sqrt(b^2 cos^2 psi + a^2 sin^2 psi), s = psi).

Each path gives its reference point x_d(s), its projection gamma(p) with gamma(x_d(s)) = s, and the
geometric distance of points to the curve (cross-track error, for evaluation).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import InvalidPath


@dataclass(frozen=True)
class SinePath:
    """y_d = A sin(k x_d) + y0 for x_d in [x_start, x_end], s = x_d [m] (§3.3.1)."""

    amplitude_m: float = 1.0
    wavenumber_per_m: float = 1.0
    y_offset_m: float = 0.0
    x_start_m: float = 0.0
    x_end_m: float = 8.0

    def __post_init__(self):
        if not self.x_end_m > self.x_start_m:
            raise InvalidPath(f'x_end_m ({self.x_end_m}) must exceed x_start_m ({self.x_start_m})')
        if not self.wavenumber_per_m >= 0.0:
            raise InvalidPath(f'wavenumber_per_m must be >= 0, got {self.wavenumber_per_m}')

    @property
    def s_start(self) -> float:
        return self.x_start_m

    @property
    def s_end(self) -> float:
        return self.x_end_m

    def y(self, x, order: int = 0):
        """d^order y_d / dx^order at x (order 0..3)."""
        A, k = self.amplitude_m, self.wavenumber_per_m
        x = np.asarray(x, dtype=float)
        if order == 0:
            v = A * np.sin(k * x) + self.y_offset_m
        elif order == 1:
            v = A * k * np.cos(k * x)
        elif order == 2:
            v = -A * k * k * np.sin(k * x)
        elif order == 3:
            v = -A * k ** 3 * np.cos(k * x)
        else:
            raise IndexError(f'order must be 0..3, got {order}')
        return v if v.ndim else float(v)

    def point(self, s):
        """x_d(s): (n,) -> (n, 2) or scalar -> (2,)."""
        s = np.asarray(s, dtype=float)
        return np.stack([s, self.y(s)], axis=-1)

    def project(self, p) -> float:
        """gamma(p) = p_x (§3.3.1)."""
        return float(p[0])

    def tangent_speed_factor(self, s):
        """|dx_d/ds| = sqrt(1 + y'(s)^2): path speed per unit ds/dt."""
        return np.sqrt(1.0 + np.asarray(self.y(s, 1)) ** 2)

    def distance(self, pts) -> np.ndarray:
        """Geometric distance of points (n, 2) to the curve [m] (Newton on the foot point)."""
        pts = np.atleast_2d(np.asarray(pts, dtype=float))
        px, py = pts[:, 0], pts[:, 1]
        x = px.copy()
        A, k, c = self.amplitude_m, self.wavenumber_per_m, self.y_offset_m
        for _ in range(20):   # minimise (x - px)^2 + (y(x) - py)^2
            sn, cs = np.sin(k * x), np.cos(k * x)
            f0, f1, f2 = A * sn + c, A * k * cs, -A * k * k * sn
            g = (x - px) + (f0 - py) * f1
            h = 1.0 + f1 * f1 + (f0 - py) * f2
            h = np.where(h > 0.1, h, 0.1)
            step = np.clip(g / h, -0.2, 0.2)
            x = x - step
            if not np.any(np.abs(step) > 1e-12):   # converged (quadratically) everywhere
                break
        return np.hypot(x - px, self.y(x) - py)


@dataclass(frozen=True)
class PolarPath:
    """Closed curve r_d(psi) about ``centre`` traversed counter-clockwise, s = psi [rad] (§3.3.2-3).

    ``kind`` 'circle' (radius a_m) or 'ellipse' (semi-axes a_m along x, b_m along y).
    """

    kind: str = 'circle'
    a_m: float = 0.5
    b_m: float = 0.5
    centre_x_m: float = 0.0
    centre_y_m: float = 0.0
    turns: float = 1.0

    def __post_init__(self):
        if self.kind not in ('circle', 'ellipse'):
            raise InvalidPath(f"kind must be 'circle' or 'ellipse', got {self.kind!r}")
        if not (self.a_m > 0.0 and self.b_m > 0.0):
            raise InvalidPath(f'semi-axes must be > 0, got a={self.a_m}, b={self.b_m}')
        if not self.turns > 0.0:
            raise InvalidPath(f'turns must be > 0, got {self.turns}')

    @property
    def centre(self) -> tuple[float, float]:
        return (self.centre_x_m, self.centre_y_m)

    @property
    def _b(self) -> float:
        return self.a_m if self.kind == 'circle' else self.b_m

    @property
    def mean_radius_m(self) -> float:
        return 0.5 * (self.a_m + self._b)

    def r(self, psi, order: int = 0):
        """d^order r_d / dpsi^order (order 0..2); r_d = ab / sqrt(b^2 cos^2 + a^2 sin^2)."""
        a, b = self.a_m, self._b
        psi = np.asarray(psi, dtype=float)
        if self.kind == 'circle' or a == b:
            v = [np.full_like(psi, a), np.zeros_like(psi), np.zeros_like(psi)][order]
            return v if v.ndim else float(v)
        c, s = np.cos(psi), np.sin(psi)
        q = b * b * c * c + a * a * s * s          # q' = (a^2 - b^2) sin 2psi
        dq = (a * a - b * b) * np.sin(2 * psi)
        ddq = 2 * (a * a - b * b) * np.cos(2 * psi)
        r0 = a * b / np.sqrt(q)
        if order == 0:
            v = r0
        elif order == 1:
            v = -0.5 * r0 * dq / q
        else:
            v = r0 * (0.75 * dq * dq / (q * q) - 0.5 * ddq / q)
        return v if v.ndim else float(v)

    def point(self, s):
        """x_d(s) for s = psi: (n,) -> (n, 2)."""
        s = np.asarray(s, dtype=float)
        r = self.r(s)
        return np.stack([self.centre_x_m + r * np.cos(s), self.centre_y_m + r * np.sin(s)], axis=-1)

    def project(self, p) -> float:
        """gamma(p) = atan2(p_y - c_y, p_x - c_x) in (-pi, pi] (unwrap it for the virtual time)."""
        return math.atan2(p[1] - self.centre_y_m, p[0] - self.centre_x_m)

    def tangent_speed_factor(self, s):
        """|dx_d/dpsi| = sqrt(r^2 + r'^2) [m/rad]."""
        return np.sqrt(np.asarray(self.r(s)) ** 2 + np.asarray(self.r(s, 1)) ** 2)

    def distance(self, pts) -> np.ndarray:
        """Geometric distance of points (n, 2) to the closed curve [m]."""
        pts = np.atleast_2d(np.asarray(pts, dtype=float))
        d = pts - np.array(self.centre)
        if self.kind == 'circle' or self.a_m == self._b:
            return np.abs(np.hypot(d[:, 0], d[:, 1]) - self.a_m)
        a, b = self.a_m, self._b
        t = np.arctan2(a * d[:, 1], b * d[:, 0])   # ellipse's own parameter: (a cos t, b sin t)
        for _ in range(30):
            ex, ey = a * np.cos(t) - d[:, 0], b * np.sin(t) - d[:, 1]
            dx, dy = -a * np.sin(t), b * np.cos(t)
            g = ex * dx + ey * dy
            h = dx * dx + dy * dy + ex * (-a * np.cos(t)) + ey * (-b * np.sin(t))
            h = np.where(h > 1e-3, h, 1e-3)
            t = t - np.clip(g / h, -0.3, 0.3)
        return np.hypot(a * np.cos(t) - d[:, 0], b * np.sin(t) - d[:, 1])


def make_path(path_type: str, **kw):
    """Build a path from the controller parameters' path fields."""
    if path_type == 'sine':
        return SinePath(kw['amplitude_m'], kw['wavenumber_per_m'], kw.get('y_offset_m', 0.0),
                        kw['x_start_m'], kw['x_end_m'])
    if path_type in ('circle', 'ellipse'):
        a = kw['radius_m'] if path_type == 'circle' else kw['a_m']
        b = kw['radius_m'] if path_type == 'circle' else kw['b_m']
        return PolarPath(path_type, a, b, kw.get('centre_x_m', 0.0), kw.get('centre_y_m', 0.0),
                         kw.get('turns', 1.0))
    raise InvalidPath(f"path_type must be one of 'sine', 'circle', 'ellipse', got {path_type!r}")
