"""Event-based motion reference s for the end effector (Ch. 2 method applied to the EE, §5.3.2).

The task is a sequence of EE goals in the world frame, joined by straight segments parameterised
by arc length; s is the arc length along the whole sequence [m]. Each tick:

1. Projection (2.2): s = S_k + γ_k(y), γ_k(y) = clamp(t̂_kᵀ (y − g_k), 0, L_k), the measured tool
   point y (which carries the base's motion, y = y_b' + y_m'(q') of (5.2) of §5.2.1) projected
   onto the current segment k from goal g_k to g_{k+1} (unit tangent t̂_k, length L_k, S_k the
   length before it). γ_k(y_d(σ)) = σ, as (2.2) requires.
2. Speed law and virtual time (2.3)–(2.4): a trapezoidal speed law v(t) (accelerate at a to the
   speed v_p = min(v, sqrt(a L)), cruise, decelerate) is composed with its inverse at the
   projection, T = v⁻¹(σ), so ṡ_d = v̇(T) and s̈_d = v̈(T) are functions of σ alone:

       ṡ_d(σ) = min(v_p, sqrt(2 a σ), sqrt(2 a (L − σ))),   s̈_d = a, 0 or −a by phase,

   with s̈_d = a at σ = 0 (right-continuous, so a task at rest starts) and ṡ_d = s̈_d = 0 at σ = L.
   ``stop_at_goals=False`` runs one law over the whole length (no stop at intermediate goals).
3. Reference y_d(s), the EE part of x_d of (5.4) of §5.3.1: p_d = g_k + t̂_k σ, ṗ_d = t̂_k ṡ_d,
   p̈_d = t̂_k s̈_d; the orientation along the geodesic R_d = exp((σ/L_k) w_k) R_k (w_k = log of
   the rotation from goal k to goal k+1), ω_d = w_k ṡ_d / L_k, ω̇_d = w_k s̈_d / L_k.

s freezes when the EE is held back: the projection does not move, so the reference stays where
the EE is, with the bounded feed-forward ṡ_d(σ), s̈_d(σ) of that point (no windup, no time
running on). On release the EE resumes from the same σ: nothing is replanned. The segment index
only advances, once the EE is within ``arrive_tol_m`` of the segment's goal (``stop_at_goals``)
or its projection within ``arrive_tol_m`` of the segment's end (otherwise).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin

from mm_common.errors import InvalidParameter
from mm_common.param_fields import check_fields, field, float_field


@dataclasses.dataclass(frozen=True)
class MotionReferenceParams:
    """Parameters of the EE motion reference.

    Attributes:
        speed_mps: cruise speed v of the speed law [m/s].
        accel_mps2: acceleration a of the speed law [m/s^2].
        arrive_tol_m: distance that counts as reaching a goal [m].
        stop_at_goals: stop at every goal (point-to-point tasks) or only at the last one.
    """

    speed_mps: float = float_field(0.1, 'EE cruise speed of the speed law [m/s]', 1e-4, 5.0)
    accel_mps2: float = float_field(0.2, 'EE acceleration of the speed law [m/s^2]', 1e-3, 50.0)
    arrive_tol_m: float = float_field(0.005, 'distance that counts as reaching a goal [m]',
                                      1e-5, 0.5)
    stop_at_goals: bool = field(True, 'stop at every goal (else only at the last)')

    def __post_init__(self):
        check_fields(type(self), {f.name: getattr(self, f.name) for f in dataclasses.fields(self)})


def project_onto_segment(y: np.ndarray, start: np.ndarray, tangent: np.ndarray, length: float
                         ) -> float:
    """γ(y) = clamp(t̂ᵀ (y − g), 0, L), the projection (2.2) onto one segment [m]."""
    return float(min(max(float(np.dot(tangent, np.asarray(y, float) - start)), 0.0), length))


def trapezoid_speed_law(sigma: float, length: float, speed: float, accel: float
                        ) -> tuple[float, float]:
    """(ṡ_d, s̈_d) = (v̇(v⁻¹(σ)), v̈(v⁻¹(σ))) of the trapezoidal speed law, (2.3)–(2.4).

    Args:
        sigma: progress along the law's length [m], clamped to [0, L].
        length: L [m]; speed: v [m/s]; accel: a [m/s^2].

    Returns:
        (ṡ_d [m/s], s̈_d [m/s^2]); s̈_d = a at σ = 0, (0, 0) at σ = L.
    """
    if length <= 0.0 or sigma >= length:
        return 0.0, 0.0
    sigma = max(sigma, 0.0)
    v_peak = min(speed, math.sqrt(accel * length))
    up = math.sqrt(2.0 * accel * sigma)
    down = math.sqrt(2.0 * accel * (length - sigma))
    if up < v_peak and up <= down:
        return up, accel
    if down < v_peak:
        return down, -accel
    return v_peak, 0.0


@dataclasses.dataclass(frozen=True)
class MotionReferenceSample:
    """One tick of the motion reference.

    Attributes:
        s: arc length along the task [m]; ds, dds: ṡ_d [m/s], s̈_d [m/s^2].
        segment: index k of the current segment; sigma: progress along it [m].
        done: the last goal is reached.
        p, R: desired tool position [m] (3,) and orientation (3, 3) in the world frame.
        twist: (ṗ_d, ω_d) (6,) [m/s, rad/s]; accel: (p̈_d, ω̇_d) (6,).
    """

    s: float
    ds: float
    dds: float
    segment: int
    sigma: float
    done: bool
    p: np.ndarray
    R: np.ndarray
    twist: np.ndarray
    accel: np.ndarray


class MotionReference:
    """s from the measured EE position on a sequence of goals (see the module docstring).

    Args:
        goals: EE goal positions in the world frame [m], shape (N, 3), N >= 2 (the first is the
            start); consecutive goals must differ.
        rotations: goal orientations (N, 3, 3), or one (3, 3) for all; identity if None.
        params: the speed law and tolerances.
    """

    def __init__(self, goals, rotations=None, params: MotionReferenceParams = MotionReferenceParams()):
        g = np.asarray(goals, dtype=float)
        if g.ndim != 2 or g.shape[1] != 3 or g.shape[0] < 2 or not np.all(np.isfinite(g)):
            raise InvalidParameter(f'goals must be (N >= 2, 3) finite positions, got shape {g.shape}')
        d = np.diff(g, axis=0)
        L = np.linalg.norm(d, axis=1)
        if np.any(L < 1e-9):
            raise InvalidParameter('consecutive goals must differ (segments of zero length)')
        if rotations is None:
            Rs = np.repeat(np.eye(3)[None], len(g), axis=0)
        else:
            Rs = np.asarray(rotations, dtype=float)
            if Rs.shape == (3, 3):
                Rs = np.repeat(Rs[None], len(g), axis=0)
            if Rs.shape != (len(g), 3, 3):
                raise InvalidParameter(f'rotations must be (3, 3) or ({len(g)}, 3, 3), got {Rs.shape}')
        self.params = params
        self.goals = g
        self.rotations = Rs
        self.lengths = L
        self.tangents = d / L[:, None]
        self.offsets = np.concatenate([[0.0], np.cumsum(L)])        # S_k
        self.rot_steps = [pin.log3(Rs[k + 1] @ Rs[k].T) for k in range(len(L))]
        self.segment = 0

    @property
    def total_length(self) -> float:
        """Arc length of the whole task [m]."""
        return float(self.offsets[-1])

    def _advance(self, y: np.ndarray, sigma: float) -> None:
        k = self.segment
        if k + 1 >= len(self.lengths):
            return
        if self.params.stop_at_goals:
            arrived = np.linalg.norm(y - self.goals[k + 1]) <= self.params.arrive_tol_m
        else:
            arrived = sigma >= self.lengths[k] - self.params.arrive_tol_m
        if arrived:
            self.segment = k + 1

    def update(self, ee_position: np.ndarray) -> MotionReferenceSample:
        """Project the measured tool point (world frame [m], (3,)) and return the reference there."""
        y = np.asarray(ee_position, dtype=float)
        k = self.segment
        sigma = project_onto_segment(y, self.goals[k], self.tangents[k], self.lengths[k])
        self._advance(y, sigma)
        if self.segment != k:
            k = self.segment
            sigma = project_onto_segment(y, self.goals[k], self.tangents[k], self.lengths[k])
        return self.sample(k, sigma)

    def sample(self, k: int, sigma: float) -> MotionReferenceSample:
        """The reference at progress ``sigma`` [m] on segment ``k`` (no state change)."""
        prm = self.params
        L_k = float(self.lengths[k])
        s = float(self.offsets[k]) + sigma
        if prm.stop_at_goals:
            ds, dds = trapezoid_speed_law(sigma, L_k, prm.speed_mps, prm.accel_mps2)
        else:
            ds, dds = trapezoid_speed_law(s, self.total_length, prm.speed_mps, prm.accel_mps2)
        t = self.tangents[k]
        w = self.rot_steps[k]
        p = self.goals[k] + t * sigma
        R = pin.exp3(w * (sigma / L_k)) @ self.rotations[k]
        twist = np.concatenate([t * ds, w * (ds / L_k)])
        accel = np.concatenate([t * dds, w * (dds / L_k)])
        last = k == len(self.lengths) - 1
        done = last and (L_k - sigma) <= prm.arrive_tol_m
        return MotionReferenceSample(s, ds, dds, k, sigma, done, p, R, twist, accel)
