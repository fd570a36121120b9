"""Force planning of the cart (§6.3.2): input-output linearisation, PD, backstepping, force map.

Outputs (x_c, y_c), inputs (f1, v2). Differentiating (6.3)-(6.4) once more,

    (x_c'', y_c'') = D(theta_c, v1) (f1, v2),   D = [[cos/m_c, -v1 sin], [sin/m_c, v1 cos]],

the matrix the text calls G (renamed D, the decoupling matrix: (6.11) uses G for the measurement
model). w = D (f1, v2) with the PD of §6.3.2 on (x_c, y_c) gives x'' = w. v2 is the cart's yaw rate,
a state, so it becomes the virtual control phi and f2 follows by backstepping ((6.8)-(6.9), with
the erratum theta'' = L f2 / I_c: f2 = (I_c / L)(phi' - k_theta(theta_c' - phi))). Finally
(f1, f2) is mapped to the end effector's desired force in the world frame
(:func:`mm_cart_pushing.cart_model.world_force_from_components`).

The cart numbers are those of :mod:`mm_cart_pushing.cart_model`: the COM d behind the axle adds
the terms -m d w^2 (forward) and +m d v1 w (yaw) to (6.7), and friction adds Q; f1 and f2 cancel
them (with d = 0 and no friction the laws are the text's).

Singular linearisation (det D = v1 / m_c; docs/mm_cart_pushing.md#singular-linearisation):

* a cart at rest (v1 -> 0; e.g. breaking static friction at the start): the inverse is damped,
  phi = v1 (e2 . w) / (v1^2 + eps^2). f1 = m_c (e1 . w) does not involve v1 and starts the cart
  along its heading; steering fades in as v1 grows past eps. At v1 >> eps, phi is the exact
  inverse (e2 . w) / v1.
* a pivot (the reference turns the cart about its axle midpoint, :class:`~.motion_planning.
  PivotSegment`): (x_c, y_c) are constant, so the outputs carry no heading information; the law
  switches to heading control: f1 holds the axle midpoint along the heading, f2 tracks theta_c^d
  with a PD, through the same inverse dynamics.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from .cart_model import (CartModelParams, friction_generalised_forces,
                         world_force_from_components)
from .errors import InvalidCartParameter
from .motion_planning import CartReference, wrap_angle


@dataclasses.dataclass(frozen=True)
class ForcePlannerParams:
    """Gains and limits of the cart's force planning.

    Attributes:
        kp_per_s2: k_px = k_py of the PD on (x_c, y_c) [1/s^2].
        kd_per_s: k_dx = k_dy [1/s].
        k_theta_per_s: k_theta of the backstepping (6.9) [1/s].
        v1_regularisation_mps: eps of the damped inverse at low forward speed [m/s].
        pivot_kp_per_s2, pivot_kd_per_s: heading PD during a pivot [1/s^2], [1/s].
        use_friction_feedforward: cancel the model's rolling/static resistance.
        friction_lookahead_s: the feed-forward takes the friction's direction from the
            velocity this far ahead (so a cart at rest that is to start gets the breakaway force,
            and one that is to stay at rest gets none) [s].
        max_yaw_rate_radps: phi is saturated smoothly to this bound, phi_max tanh(phi / phi_max),
            so that a lateral error at low speed does not spin the cart round [rad/s].
        max_force_n: bound on |F| of the desired handle force (scaled down as a vector) [N].
        max_curvature_per_m: kappa_max: phi is also bounded by the yaw rate a path of this
            curvature needs at the current speed, phi_lim = phi_max tanh(kappa_max |v1| /
            phi_max) (:func:`yaw_rate_limit`), so that the steering gain, which the damped
            inverse makes largest at v1 = eps, cannot spin a cart that is coming to rest [1/m].
        hold_damping_per_s: k_h of the force while the cart is held back (:func:`held_force`),
            larger than k_d so that the base, which unloads the obstacle's contact, does not
            drag the gripped cart back [1/s].
    """

    kp_per_s2: float = 4.0
    kd_per_s: float = 4.0
    k_theta_per_s: float = 6.0
    v1_regularisation_mps: float = 0.02
    pivot_kp_per_s2: float = 9.0
    pivot_kd_per_s: float = 6.0
    use_friction_feedforward: bool = True
    friction_lookahead_s: float = 0.05
    max_yaw_rate_radps: float = 0.5
    max_force_n: float = 150.0
    max_curvature_per_m: float = 2.0
    hold_damping_per_s: float = 10.0

    def __post_init__(self):
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool):
                continue
            if not (math.isfinite(v) and v > 0.0):
                raise InvalidCartParameter(f'{f.name} must be a finite number > 0, got {v}')


@dataclasses.dataclass(frozen=True)
class ForcePlan:
    """One tick of force planning.

    Attributes:
        f1, f2: along-heading and steering components [N] (force map of §6.3.2).
        force_world: the end effector's desired force on the cart, world frame [N], (2,).
        w: the linearised input (x_c'', y_c'') demanded [m/s^2], (2,).
        phi: the virtual yaw-rate control v2 [rad/s]; phi_dot its rate [rad/s^2].
        omega_dot: the yaw acceleration f2 realises [rad/s^2].
        mode: 'track' (linearisation) or 'pivot' (heading control).
        saturated: |F| was limited to max_force_n.
    """

    f1: float
    f2: float
    force_world: np.ndarray
    w: np.ndarray
    phi: float
    phi_dot: float
    omega_dot: float
    mode: str
    saturated: bool


# ---------------------------------------------------------------------------- pure laws
def decoupling_matrix(theta: float, v1: float, mass_kg: float) -> np.ndarray:
    """D of (x_c'', y_c'') = D (f1, v2) (§6.3.2; the text's G), det D = v1 / m_c, shape (2, 2)."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c / mass_kg, -v1 * s], [s / mass_kg, v1 * c]])


def outer_pd(ref: CartReference, p, v, kp: float, kd: float) -> np.ndarray:
    """w = x^d'' + k_p (x^d - x) + k_d (x^d' - x') on (x_c, y_c) (§6.3.2) [m/s^2], (2,)."""
    return ref.a + kp * (ref.p - np.asarray(p, float)) + kd * (ref.v - np.asarray(v, float))


def damped_inverse_gain(v1: float, eps: float) -> tuple[float, float]:
    """g(v1) = v1 / (v1^2 + eps^2) (-> 1/v1 for v1 >> eps, 0 at rest) and dg/dv1."""
    q = v1 * v1 + eps * eps
    return v1 / q, (eps * eps - v1 * v1) / (q * q)


def invert_decoupling(theta: float, v1: float, w, mass_kg: float, eps: float) -> tuple[float, float]:
    """(f1, v2) = D^{-1} w (§6.3.2), damped in v2 at low speed.

    D^{-1} = [[m c, m s], [-s / v1, c / v1]]: f1 = m_c (e1 . w) is regular; v2 = (e2 . w) / v1 is
    replaced by g(v1) (e2 . w) (:func:`damped_inverse_gain`).
    """
    c, s = math.cos(theta), math.sin(theta)
    g, _ = damped_inverse_gain(v1, eps)
    return mass_kg * (c * w[0] + s * w[1]), g * (-s * w[0] + c * w[1])


def phi_rate(theta: float, v1: float, omega: float, w, w_dot, v1_dot: float, eps: float) -> float:
    """phi' for phi = g(v1) (e2 . w): g'(v1) v1' (e2 . w) + g (e2 . w' - omega (e1 . w))."""
    c, s = math.cos(theta), math.sin(theta)
    g, dg = damped_inverse_gain(v1, eps)
    mu = c * w[0] + s * w[1]
    nu = -s * w[0] + c * w[1]
    return dg * v1_dot * nu + g * (-s * w_dot[0] + c * w_dot[1] - omega * mu)


def saturate_phi(phi: float, phi_dot: float, phi_max: float, phi_max_dot: float = 0.0
                 ) -> tuple[float, float]:
    """phi_max tanh(phi / phi_max) and its rate: a smooth bound on the virtual yaw-rate control
    (phi_max may vary in time at the rate phi_max_dot)."""
    u = phi / phi_max
    t = math.tanh(u)
    return phi_max * t, (1.0 - t * t) * phi_dot + phi_max_dot * (t - u * (1.0 - t * t))


def yaw_rate_limit(v1: float, v1_dot: float, phi_max: float, kappa_max: float
                   ) -> tuple[float, float]:
    """phi_lim = phi_max tanh(kappa_max |v1| / phi_max) (about kappa_max |v1| at low speed, phi_max
    at high speed) and its rate; at least 1e-6 rad/s."""
    t = math.tanh(kappa_max * abs(v1) / phi_max)
    lim = phi_max * t
    if lim < 1e-6:
        return 1e-6, 0.0
    return lim, kappa_max * math.copysign(1.0, v1) * v1_dot * (1.0 - t * t)


def backstepping_yaw_acceleration(phi: float, phi_dot: float, omega: float, k_theta: float) -> float:
    """omega' that makes z = theta_c' - phi obey z' = -k_theta z ((6.8)-(6.9))."""
    return phi_dot - k_theta * (omega - phi)


def inverse_dynamics(v1: float, omega: float, v1_dot: float, omega_dot: float,
                     p: CartModelParams, friction=(0.0, 0.0), yaw_torque_nm: float = 0.0
                     ) -> tuple[float, float]:
    """(f1, f2) that give (v1', omega') under the dynamics of :func:`~.cart_model.body_accelerations`.

    f1 = m v1' + m d omega^2 - Q_1,  f2 = (I_A omega' - m d v1 omega - Q_2 - tau_z) / L: with d = 0
    and Q = 0, f1 = m_c v1' and f2 = (I_c / L) omega', the corrected (6.9).
    """
    m, d, L, I = p.mass_kg, p.com_behind_axle_m, p.handle_to_axle_m, p.yaw_inertia_axle_kgm2
    f1 = m * v1_dot + m * d * omega * omega - friction[0]
    f2 = (I * omega_dot - m * d * v1 * omega - friction[1] - yaw_torque_nm) / L
    return f1, f2


def held_force(theta: float, v1: float, mass_kg: float, kd: float) -> np.ndarray:
    """The handle force while the cart is held back (§6.4.1, Fig. 6.9), world frame [N], (2,).

    s is frozen and s' = 0, so the reference is at rest where the cart is: the PD of §6.3.2 with
    x^d = x and x^d' = 0 leaves w = -k x' = -k v1 e1, and f1 = m_c (e1 . w) = -m_c k v1 (k =
    ``hold_damping_per_s``). No
    friction feed-forward (friction helps bring the cart to rest) and no steering (f2 = 0: a cart
    at rest against an obstacle is not steered; docs/mm_cart_pushing.md#hold-back). Zero for a
    cart at rest, a damping force for one that rebounds from the obstacle.
    """
    return world_force_from_components(-mass_kg * kd * v1, 0.0, theta)


def limit_force(force_world, max_force_n: float) -> tuple[np.ndarray, bool]:
    """Scale the force vector down to |F| <= max_force_n (direction kept)."""
    n = float(np.linalg.norm(force_world))
    if n > max_force_n:
        return np.asarray(force_world) * (max_force_n / n), True
    return np.asarray(force_world, float), False


# ---------------------------------------------------------------------------- the planner
class CartForcePlanner:
    """Desired handle force from the cart state and its reference (composes the laws above).

    Args:
        cart: the cart numbers.
        params: gains and limits.
    """

    def __init__(self, cart: CartModelParams = CartModelParams(),
                 params: ForcePlannerParams = ForcePlannerParams()):
        self.cart = cart
        self.params = params

    def _friction_feedforward(self, v1, omega, v1_dot, omega_dot):
        if not self.params.use_friction_feedforward:
            return np.zeros(2)
        tau = self.params.friction_lookahead_s
        return friction_generalised_forces(v1 + tau * v1_dot, omega + tau * omega_dot, self.cart)

    def plan(self, state, ref: CartReference, yaw_torque_nm: float = 0.0) -> ForcePlan:
        """One tick.

        Args:
            state: (x_c, y_c, theta_c, v1, omega) (the EKF's estimate).
            ref: the cart reference at the projected s (:func:`~.motion_planning.reference_at`).
            yaw_torque_nm: a yaw torque the grasp applies besides the handle force (measured).
        """
        x, y, th, v1, om = (float(v) for v in state[:5])
        if ref.pivot:
            return self._plan_pivot(x, y, th, v1, om, ref, yaw_torque_nm)
        pp, cm = self.params, self.cart
        c, s = math.cos(th), math.sin(th)
        e1, e2 = np.array([c, s]), np.array([-s, c])
        vel = v1 * e1
        w = outer_pd(ref, (x, y), vel, pp.kp_per_s2, pp.kd_per_s)
        _, phi = invert_decoupling(th, v1, w, cm.mass_kg, pp.v1_regularisation_mps)
        v1_dot = float(e1 @ w)                      # what f1 realises: v1' = e1 . w
        acc = v1_dot * e1 + v1 * om * e2            # x'' with that f1 and the actual yaw rate
        w_dot = ref.j + pp.kp_per_s2 * (ref.v - vel) + pp.kd_per_s * (ref.a - acc)
        phi_dot = phi_rate(th, v1, om, w, w_dot, v1_dot, pp.v1_regularisation_mps)
        lim, lim_dot = yaw_rate_limit(v1, v1_dot, pp.max_yaw_rate_radps, pp.max_curvature_per_m)
        phi, phi_dot = saturate_phi(phi, phi_dot, lim, lim_dot)
        om_dot = backstepping_yaw_acceleration(phi, phi_dot, om, pp.k_theta_per_s)
        q = self._friction_feedforward(v1, om, v1_dot, om_dot)
        f1, f2 = inverse_dynamics(v1, om, v1_dot, om_dot, cm, q, yaw_torque_nm)
        return self._finish(f1, f2, th, w, phi, phi_dot, om_dot, 'track')

    def _plan_pivot(self, x, y, th, v1, om, ref, yaw_torque_nm) -> ForcePlan:
        pp, cm = self.params, self.cart
        c, s = math.cos(th), math.sin(th)
        e1 = np.array([c, s])
        w = outer_pd(ref, (x, y), v1 * e1, pp.kp_per_s2, pp.kd_per_s)
        v1_dot = float(e1 @ w)                      # hold the axle midpoint along the heading
        om_dot = (ref.alpha + pp.pivot_kp_per_s2 * wrap_angle(ref.theta - th)
                  + pp.pivot_kd_per_s * (ref.omega - om))
        q = self._friction_feedforward(v1, om, v1_dot, om_dot)
        f1, f2 = inverse_dynamics(v1, om, v1_dot, om_dot, cm, q, yaw_torque_nm)
        return self._finish(f1, f2, th, w, ref.omega, ref.alpha, om_dot, 'pivot')

    def _finish(self, f1, f2, th, w, phi, phi_dot, om_dot, mode) -> ForcePlan:
        F, sat = limit_force(world_force_from_components(f1, f2, th), self.params.max_force_n)
        if sat:
            k = float(np.linalg.norm(F)) / math.hypot(f1, f2)
            f1, f2 = f1 * k, f2 * k
        return ForcePlan(f1, f2, F, w, phi, phi_dot, om_dot, mode, sat)
