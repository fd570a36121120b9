"""The time-based variant, for the side-by-side comparison: s = v(t) (or v(d, t)).

s(t) = s_0 + the integral of v0 sigma(d) dt from the first tick, over the measured periods, held
at the path's end; the same car-like law as the non-time variant evaluated at t. A blocked base
lets s run on; released, the law sprints after it.
"""
from __future__ import annotations

from .platform_law import CarLaw, MotionReference


class TimeBasedLaw(CarLaw):
    """``variant: time_based``: owns s(t), t0 and phi (through :class:`VirtualSteering`)."""

    variant = 'time_based'

    def __init__(self, tracker, params):
        super().__init__(tracker, params)
        self.t0 = 0.0
        self.s = 0.0
        self.s_end = 0.0

    def start(self, t0: float, s_start: float, s_end: float) -> None:
        self.t0 = t0
        self.s = s_start
        self.s_end = s_end

    def reference(self, t: float, dt: float, gamma: float, ds: float, dds: float
                  ) -> MotionReference:
        self.s = min(self.s + ds * dt, self.s_end)
        if self.s >= self.s_end:
            ds, dds = 0.0, 0.0
        return MotionReference(self.s, ds, dds, t - self.t0)
