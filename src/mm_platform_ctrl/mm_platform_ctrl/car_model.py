"""Car-like model (3.1), its chained coordinates (3.3)-(3.4) and polar form (3.14)-(3.18).

State (x, y, theta, phi): (x, y) the rear-axle midpoint [m] (here the base frame origin), theta the
heading [rad], phi the virtual steering angle [rad]; inputs u_1 the rear-axle forward speed [m/s] and
u_2 the steering rate [rad/s]; l the wheelbase [m]. On the holonomic base the controller integrates phi
and commands the body twist (v, omega) = (u_1, u_1 tan(phi) / l).
"""
from __future__ import annotations

import math

import numpy as np

WHEELBASE_M = 0.3053   # XR4000 front-rear wheel distance (§3.3)


def car_model_rhs(state, u1: float, u2: float, wheelbase_m: float = WHEELBASE_M) -> np.ndarray:
    """(x', y', theta', phi') of (3.1).

    Args:
        state: (4,) (x, y, theta, phi).
    """
    x, y, th, ph = state
    return np.array([u1 * math.cos(th), u1 * math.sin(th), u1 * math.tan(ph) / wheelbase_m, u2])


def chained_coordinates(state, u1: float, wheelbase_m: float = WHEELBASE_M):
    """(z_1, z_2, z_3, alpha_1, beta_1) of (3.3): with v = alpha_1 + beta_1 u_2 the last three
    equations of (3.1) become z_1' = u_1 z_2, z_2' = u_1 z_3, z_3' = v (3.4)."""
    x, y, th, ph = state
    l = wheelbase_m
    z1 = y
    z2 = math.sin(th)
    z3 = math.cos(th) * math.tan(ph) / l
    alpha1 = -u1 / l ** 2 * math.sin(th) * math.tan(ph) ** 2
    beta1 = math.cos(th) / (l * math.cos(ph) ** 2)
    return z1, z2, z3, alpha1, beta1


def polar_coordinates(state, centre_xy=(0.0, 0.0)) -> tuple[float, float]:
    """(r, psi) of (3.14) about ``centre_xy``, psi = atan2(y, x) (erratum) [m, rad]."""
    dx, dy = state[0] - centre_xy[0], state[1] - centre_xy[1]
    return math.hypot(dx, dy), math.atan2(dy, dx)


def polar_model_rhs(r: float, psi: float, theta: float, phi: float, u1: float, u2: float,
                    wheelbase_m: float = WHEELBASE_M) -> np.ndarray:
    """(psi', r', theta', phi') of the polar model (3.18)."""
    return np.array([u1 / r * math.sin(theta - psi), u1 * math.cos(theta - psi),
                     u1 * math.tan(phi) / wheelbase_m, u2])


def body_twist(u1: float, phi: float, wheelbase_m: float = WHEELBASE_M) -> tuple[float, float]:
    """Body twist (v [m/s], omega [rad/s]) that realises the virtual car on a holonomic base."""
    return u1, u1 * math.tan(phi) / wheelbase_m


def integrate_steering(phi: float, u2: float, dt: float, max_steering_rad: float) -> float:
    """phi(t + dt) = clip(phi + u2 dt) [rad] (phi' = u_2 of (3.1), the controller's own state)."""
    return min(max(phi + u2 * dt, -max_steering_rad), max_steering_rad)
