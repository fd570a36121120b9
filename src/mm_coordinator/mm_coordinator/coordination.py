"""Event-based coordination of base and arm: the base references (5.6) of §5.3.2 with the r rule.

The base reference is the text's example implementation of g in (5.6) of §5.3.2, with x_1, x_2 the
tool point's p_x, p_y (docs/errata.md#eq-5-6):

    x_b^d = x_b + r (p_x^d − p_x),   y_b^d = y_b + r (p_y^d − p_y),
    θ_b^d = θ_b + r wrap(β − θ_b),   β = atan2(p_y − y_b, p_x − x_b) − ψ_m,

β being the bearing from the base centre to the tool point less the arm's mount yaw ψ_m (the base
heading that points the arm's x axis at the end effector; docs/errata.md#sec-5-3-2-heading). p^d is
the EE reference the coordinator chooses for the base (:func:`base_reference`'s ``ee_reference_xy``).
With r = 0 the base reference is the measured base pose: the base holds still.

The r rule, completed (docs/mm_coordinator.md#r-rule). For each condition γ_k of (5.5) of §5.3.2
(k = b, i, w: (4.3)–(4.5) of §4.2.1) let

* low_k:     |γ_k| ≤ γ_min,k,
* rising_k:  d|γ_k|/dt > ε_k, the measured trend d|γ_k|/dt = sgn(γ_k) (∂γ_k/∂q) q̇ from the joint
  velocities (not ∂γ/∂s, which is undefined while s is frozen),
* clear_k:   |γ_k| ≥ γ_min,k + Δ_k (the release band Δ_k > 0).

Then, with r⁻ the previous value,

    r⁺ = α2   if some k is low_k and not rising_k             (approaching or stalled at a singularity)
         α1   else if r⁻ > 0 and some k is not clear_k      (still helping, gently)
         0    otherwise                                     (r⁻ = 0 and nothing low and not rising,
                                                             or every condition clear)

with α2 > α1 > 0, α2 ≤ 1. The text's three cases are the first, second and "r⁻ = 0" lines for one
γ; the completion uses all three γ's, counts a stalled low condition (trend within ±ε, e.g. with
s frozen at a singularity) as needing help, and returns r to 0 once every |γ_k| has cleared its
band, which also keeps r from chattering at γ_min.

Manipulability ("capability of manipulation", §5.4): |det J_w| = a2 |γ_b γ_i γ_w| reported as a
ratio to its maximum over q (:data:`mm_common.puma560.DET_JW_MAX`, docs/errata.md#manipulability).
"""
from __future__ import annotations

import dataclasses
import enum
import math

import numpy as np

from mm_common.errors import InvalidParameter
from mm_common.frames import wrap_angle
from mm_common.param_fields import check_fields, float_field
from mm_common.puma560 import (MOUNT_YAW_IN_BASE, manipulability_ratio,  # noqa: F401
                               singular_condition_gradients, singular_conditions)


class RCase(enum.IntEnum):
    """Which line of the r rule applied (for diagnostics)."""

    HOLD = 0        # r = 0: the arm is dexterous or recovering by itself
    ASSIST = 1      # r = α1: helping until every condition is clear
    RESCUE = 2      # r = α2: some condition is low and not rising

    @property
    def message(self) -> str:
        return _R_CASE_MESSAGES[self]


_R_CASE_MESSAGES = {
    RCase.HOLD: 'r = 0: base holds (arm dexterous, or a low condition rising with r⁻ = 0)',
    RCase.ASSIST: 'r = alpha1: base assists until every |gamma| clears gamma_min + band',
    RCase.RESCUE: 'r = alpha2: some |gamma| <= gamma_min and not rising',
}


@dataclasses.dataclass(frozen=True)
class CoordinationParams:
    """Parameters of the r rule and the base reference (5.6) of §5.3.2.

    γ_min defaults are the Ω1 boundaries β of §4.5 (β_b = 0.25 m, β_i = β_w = 0.15), so the base
    starts to help before the arm controller enters its near-singular region.
    """

    alpha1: float = float_field(0.2, 'r while assisting, alpha1 > 0 [-]', 1e-6, 1.0)
    alpha2: float = float_field(0.6, 'r near a singularity, alpha1 < alpha2 <= 1 [-]', 1e-6, 1.0)
    gamma_min_b: float = float_field(0.25, 'gamma_min of the boundary condition [m]', 1e-6, 0.43)
    gamma_min_i: float = float_field(0.15, 'gamma_min of the interior condition [m]', 1e-6, 0.86)
    gamma_min_w: float = float_field(0.15, 'gamma_min of the wrist condition [-]', 1e-6, 0.99)
    band_b: float = float_field(0.03, 'release band above gamma_min_b [m]', 1e-6, 0.2)
    band_i: float = float_field(0.03, 'release band above gamma_min_i [m]', 1e-6, 0.2)
    band_w: float = float_field(0.05, 'release band above gamma_min_w [-]', 1e-6, 0.5)
    trend_eps_b: float = float_field(0.002, 'trend dead band of |gamma_b| [m/s]', 0.0, 1.0)
    trend_eps_i: float = float_field(0.002, 'trend dead band of |gamma_i| [m/s]', 0.0, 1.0)
    trend_eps_w: float = float_field(0.005, 'trend dead band of |gamma_w| [1/s]', 0.0, 1.0)

    def __post_init__(self):
        check_fields(type(self), {f.name: getattr(self, f.name) for f in dataclasses.fields(self)})
        if not 0.0 < self.alpha1 < self.alpha2 <= 1.0:
            raise InvalidParameter(f'need 0 < alpha1 < alpha2 <= 1, got alpha1 = {self.alpha1}, '
                                   f'alpha2 = {self.alpha2}')
        if self.gamma_min_w + self.band_w >= 1.0:
            raise InvalidParameter('gamma_min_w + band_w must be < 1 (|gamma_w| = |sin q5| <= 1), '
                                   f'got {self.gamma_min_w + self.band_w}')

    @property
    def gamma_min(self) -> np.ndarray:
        """(γ_min,b, γ_min,i, γ_min,w), shape (3,)."""
        return np.array([self.gamma_min_b, self.gamma_min_i, self.gamma_min_w])

    @property
    def band(self) -> np.ndarray:
        return np.array([self.band_b, self.band_i, self.band_w])

    @property
    def trend_eps(self) -> np.ndarray:
        return np.array([self.trend_eps_b, self.trend_eps_i, self.trend_eps_w])


def gamma_trend(q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """Measured trend d|γ_k|/dt = sgn(γ_k) (∂γ_k/∂q) q̇ of (γ_b, γ_i, γ_w), (5.5) of §5.3.2.

    Args:
        q: arm joint angles [rad] (6,); dq: measured joint velocities [rad/s] (6,).

    Returns:
        [m/s, m/s, 1/s], shape (3,); at γ_k = 0 the rate of |γ_k| is |γ̇_k|.
    """
    g = singular_conditions(q)
    rate = singular_condition_gradients(q) @ np.asarray(dq, dtype=float)
    sign = np.where(g == 0.0, np.sign(rate), np.sign(g))
    return sign * rate


def r_rule(gammas: np.ndarray, trend: np.ndarray, r_prev: float, params: CoordinationParams
           ) -> tuple[float, RCase]:
    """The hybrid r of (5.6) of §5.3.2, completed (module docstring, docs/mm_coordinator.md#r-rule).

    Args:
        gammas: (γ_b, γ_i, γ_w) (3,); trend: d|γ|/dt (3,) from :func:`gamma_trend`.
        r_prev: r⁻, the value before this instant.
        params: α1, α2, γ_min, bands, trend dead bands.

    Returns:
        (r⁺, the case that applied).
    """
    mag = np.abs(np.asarray(gammas, dtype=float))
    low = mag <= params.gamma_min
    rising = np.asarray(trend, dtype=float) > params.trend_eps
    if np.any(low & ~rising):
        return params.alpha2, RCase.RESCUE
    if r_prev > 0.0 and np.any(mag < params.gamma_min + params.band):
        return params.alpha1, RCase.ASSIST
    return 0.0, RCase.HOLD


def base_heading_target(base_pose, ee_xy, mount_yaw_rad: float = MOUNT_YAW_IN_BASE) -> float:
    """β = atan2(p_y − y_b, p_x − x_b) − ψ_m, the base heading pointing the arm at the EE [rad]."""
    return wrap_angle(math.atan2(ee_xy[1] - base_pose[1], ee_xy[0] - base_pose[0]) - mount_yaw_rad)


def base_reference(base_pose, ee_xy, ee_reference_xy, r: float,
                   mount_yaw_rad: float = MOUNT_YAW_IN_BASE) -> np.ndarray:
    """(x_b^d, y_b^d, θ_b^d) of (5.6) of §5.3.2 (the text's g with the heading erratum).

    x_b^d = x_b + r (p_x^d − p_x), y_b^d = y_b + r (p_y^d − p_y), θ_b^d = θ_b + r wrap(β − θ_b).

    Args:
        base_pose: measured (x_b [m], y_b [m], θ_b [rad]).
        ee_xy: measured tool point (p_x, p_y) in the world frame [m].
        ee_reference_xy: the EE reference (p_x^d, p_y^d) [m] the base helps towards.
        r: from :func:`r_rule`.
        mount_yaw_rad: ψ_m of the arm frame in the base frame [rad].

    Returns:
        (x_b^d [m], y_b^d [m], θ_b^d [rad]), θ_b^d not wrapped (θ_b plus a wrapped step).
    """
    x_b, y_b, th = (float(v) for v in base_pose)
    beta = base_heading_target(base_pose, ee_xy, mount_yaw_rad)
    return np.array([x_b + r * (ee_reference_xy[0] - ee_xy[0]),
                     y_b + r * (ee_reference_xy[1] - ee_xy[1]),
                     th + r * wrap_angle(beta - th)])


class Coordination:
    """Holds r between ticks and applies :func:`r_rule` and :func:`base_reference`.

    Args:
        params: the rule's parameters.
        r_initial: r before the first tick (0: the base starts still).
    """

    def __init__(self, params: CoordinationParams = CoordinationParams(), r_initial: float = 0.0):
        self.params = params
        self.r = float(r_initial)
        self.case = RCase.HOLD

    def update(self, q: np.ndarray, dq: np.ndarray, base_pose, ee_xy, ee_reference_xy,
               mount_yaw_rad: float = MOUNT_YAW_IN_BASE) -> np.ndarray:
        """One tick: r from the measured (q, q̇), then the base reference; see the functions."""
        gammas = singular_conditions(q)
        self.r, self.case = r_rule(gammas, gamma_trend(q, dq), self.r, self.params)
        return base_reference(base_pose, ee_xy, ee_reference_xy, self.r, mount_yaw_rad)
