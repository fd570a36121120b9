"""The non-time-based variant (Ch. 2–3): the time-based law evaluated at the virtual time.

s = gamma(x), the projection (s = x for curves, the unwrapped psi for polar paths), and ds/dt the
speed law's rate: the law u(x, T(x)) with T(x) = v^-1(gamma(x)), (2.4) of §2.2. A blocked base
freezes s; released, it resumes where it stopped, without sprinting.
"""
from __future__ import annotations

from .platform_law import CarLaw, MotionReference, projection_virtual_time


class NonTimeLaw(CarLaw):
    """``variant: non_time``: owns phi (through :class:`VirtualSteering`) and s_start."""

    variant = 'non_time'

    def __init__(self, tracker, params):
        super().__init__(tracker, params)
        self.s_start = 0.0

    def start(self, t0: float, s_start: float, s_end: float) -> None:
        self.s_start = s_start

    def reference(self, t: float, dt: float, gamma: float, ds: float, dds: float
                  ) -> MotionReference:
        return MotionReference(gamma, ds, dds,
                               projection_virtual_time(gamma, self.s_start, self.rate0))
