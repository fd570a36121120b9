"""The pure-pursuit peer (:mod:`mm_platform_ctrl.pure_pursuit`) as a base-control variant.

The path is sampled once into a dense polyline at the first tick; each tick finds the closest
vertex (searching on from the previous one), asks for the path's nominal speed there (ds/dt times
the tangent's speed factor, the same nominal speed and speed-law scale as the car-like laws) and
steers towards the lookahead point. s is the same projection gamma(x) as the non-time variant,
reported, not used by the law; phi is the car-like steering angle equivalent to the commanded
curvature, reported only.
"""
from __future__ import annotations

import math

import numpy as np

from ..pure_pursuit import PolylinePath, pure_pursuit_command
from .platform_law import MotionReference, PlatformLaw, projection_virtual_time

#: polyline vertices per unit of s [1/m or 1/rad] (at least 50 in all)
VERTICES_PER_S = 400


class PurePursuitLaw(PlatformLaw):
    """``variant: pure_pursuit``: owns the polyline, the closest vertex and the last curvature
    command."""

    variant = 'pure_pursuit'

    def __init__(self, tracker, params):
        self.path = tracker.path
        self.params = params.pure_pursuit()
        self.rate0 = params.nominal_rate()
        self.wheelbase_m = params.wheelbase_m
        self.polyline: PolylinePath | None = None
        self.index: int | None = None
        self.s_start = 0.0
        self._phi = 0.0
        self._omega = 0.0

    @property
    def phi(self) -> float:
        return self._phi

    def start(self, t0: float, s_start: float, s_end: float) -> None:
        self.s_start = s_start
        n = max(int(abs(s_end - s_start) * VERTICES_PER_S) + 2, 50)
        ss = np.linspace(s_start, s_end, n)
        self.polyline = PolylinePath(ss, self.path.point(ss))

    def reference(self, t: float, dt: float, gamma: float, ds: float, dds: float
                  ) -> MotionReference:
        return MotionReference(gamma, ds, dds,
                               projection_virtual_time(gamma, self.s_start, self.rate0))

    def command(self, pose, ref: MotionReference) -> tuple[float, float, dict]:
        x, y, th = pose
        self.index = self.polyline.closest((x, y), self.index)
        s_pp = float(self.polyline.s[self.index])
        v_path = ref.ds * float(self.path.tangent_speed_factor(s_pp))
        v, self._omega, _ = pure_pursuit_command((x, y, th), self.polyline, self.index, v_path,
                                                 self.params)
        if abs(v) > 1e-6:
            self._phi = math.atan(self._omega * self.wheelbase_m / v)
        foot = self.polyline.p[self.index]
        return v, 0.0, {'e_x_m': x - foot[0], 'e_y_m': y - foot[1]}

    def turn_rate(self, v: float, u2: float, v_turn: float, dt: float) -> float:
        """omega scaled to the speed that really rolls (the curvature kept)."""
        return self._omega / v * v_turn if abs(v) > 1e-9 else 0.0
