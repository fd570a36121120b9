"""Speed laws s = v(t) and s = v(d, t) (§2.2, §3.3.3) and the laser's distance d to obstacles ahead.

The motion reference s advances at ds/dt = v_0 * sigma, where sigma in [0, 1] is the speed-law scale:
1 far from obstacles, falling as the nearest obstacle ahead comes closer, 0 ("s frozen") very near
(the three regimes of §3.3.3, made continuous in between). A first-order filter smooths sigma so that
ds/dt is continuous and d2s/dt2 is known.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import InvalidLawSetting


@dataclass(frozen=True)
class LinearSpeedLaw:
    """s = v(t) = s_0 + v_0 t and its inverse (the s = v t of §3.3).

    Attributes:
        rate: v_0 [unit of s per second], > 0.
        s0: s at t = 0.
    """

    rate: float
    s0: float = 0.0

    def __post_init__(self):
        if not self.rate > 0.0:
            raise InvalidLawSetting(f'speed law rate must be > 0, got {self.rate}')

    def __call__(self, t: float) -> float:
        return self.s0 + self.rate * t

    def inverse(self, s: float) -> float:
        """T = v^-1(s) [s]."""
        return (s - self.s0) / self.rate


def obstacle_speed_scale(distance_m: float, stop_distance_m: float, slow_distance_m: float) -> float:
    """Speed-law scale sigma(d) of §3.3.3: 1 for d >= slow, 0 for d <= stop, linear between.

    Args:
        distance_m: distance d to the nearest obstacle ahead [m] (inf when none).
        stop_distance_m: below it s is frozen [m].
        slow_distance_m: above it the obstacle is ignored [m], > stop_distance_m.

    Returns:
        sigma in [0, 1]; 0 for NaN input (unknown means stop).
    """
    if math.isnan(distance_m):
        return 0.0
    if distance_m >= slow_distance_m:
        return 1.0
    if distance_m <= stop_distance_m:
        return 0.0
    return (distance_m - stop_distance_m) / (slow_distance_m - stop_distance_m)


def nearest_obstacle_ahead(ranges, angle_min: float, angle_increment: float, range_min: float,
                           range_max: float, corridor_half_width_m: float) -> float:
    """Distance d [m] along the base's x axis from the laser to the nearest return inside the
    corridor |y| <= corridor_half_width_m ahead of the base (the "distance to the obstacle in the
    moving direction" of §2.2). Returns inf when nothing is in the corridor.

    Args:
        ranges: (n,) LaserScan ranges [m]; values outside [range_min, range_max) or non-finite are
            "no return".
        angle_min, angle_increment: beam angles [rad] in the laser frame (x forward).
    """
    r = np.asarray(ranges, dtype=float)
    a = angle_min + angle_increment * np.arange(r.size)
    ok = np.isfinite(r) & (r >= range_min) & (r < range_max)
    if not np.any(ok):
        return math.inf
    x = r[ok] * np.cos(a[ok])
    y = r[ok] * np.sin(a[ok])
    inside = (x > 0.0) & (np.abs(y) <= corridor_half_width_m)
    if not np.any(inside):
        return math.inf
    return float(np.min(x[inside]))


class SpeedScaleFilter:
    """First-order filter sigma' = (sigma_target - sigma) / tau; drops to 0 below ``freeze_below``
    so that "s frozen" is exact. Returns (sigma, dsigma/dt)."""

    def __init__(self, time_constant_s: float, freeze_below: float = 0.02, initial: float = 1.0):
        if not time_constant_s > 0.0:
            raise InvalidLawSetting(f'time constant must be > 0, got {time_constant_s}')
        self.tau = time_constant_s
        self.freeze_below = freeze_below
        self.value = initial

    def update(self, target: float, dt: float) -> tuple[float, float]:
        target = min(max(target, 0.0), 1.0)
        if dt <= 0.0:
            return self.value, 0.0
        a = 1.0 - math.exp(-dt / self.tau)
        new = self.value + a * (target - self.value)
        if target == 0.0 and new < self.freeze_below:
            new = 0.0
        if self.value == 0.0 and target > 0.0 and new < self.freeze_below:
            new = min(target, self.freeze_below)
        rate = (new - self.value) / dt
        self.value = new
        return new, rate
