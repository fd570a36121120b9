"""The nonholonomic cart: kinematics (6.3)-(6.6), dynamics (6.7), friction, handle force map.

Frames (docs/mm_cart_pushing.md#frames): world = ``odom``, z up. The cart pose (x_c, y_c, theta_c)
is the **midpoint of the fixed-wheel axle**, theta_c counter-clockwise from the world x axis,
e1 = (cos theta_c, sin theta_c) the heading (from the handle to the axle), e2 = (-sin, cos) its left.
The casters and the handle are L behind the axle, at p_c - L e1. This is the simulated cart's
frame (docs/mm_sim_bridge.md, ``cart_x``, ``cart_y``, ``cart_yaw``).

The handle force F (the force the end effector exerts on the cart, world frame) is decomposed as

    F = f1 e1 - f2 e2,     f1 = F . e1,   f2 = -F . e2,

so that f1 > 0 pushes the cart forward and f2 > 0 (handle pushed to the cart's right) turns it
counter-clockwise: theta_c'' = +L f2 / I (the erratum of (6.7), docs/errata.md#eq-6-7).

Dynamics. The text's (6.7) puts the centre of mass on the axle. Ours is d behind it (the uniform
deck), so Newton-Euler about the axle midpoint with the constraint force eliminated gives

    m v1'  = f1 + Q_1(v1, w) - m d w^2
    I_A w' = L f2 + tau_z + Q_2(v1, w) + m d v1 w,       I_A = I_com + m d^2,

with w = theta_c' (= v2 of (6.5)), Q the wheel friction's generalised forces and tau_z a yaw torque
the grasp may transmit. With d = 0, Q = 0 and tau_z = 0 this is (6.7) with theta'' = L f2 / I_c.
The lateral constraint force of (6.7) is lambda = m (v1 w - d w') + F . e2 (not needed to
integrate: the state (v1, w) satisfies (6.6) by construction).

Friction (the simulator's model, ``mm_sim_bridge.simulation``): at the axle a resistance along the
heading bounded by c_r N_a (rolling) rising to c_s N_a at rest (Stribeck-like, speed scale v_s);
at the casters the same law along the handle point's velocity (free swivel) with N_h; N_a and N_h
from the COM position. Here the Coulomb sign is regularised, F = -lim(|v|) v / sqrt(|v|^2 + v_r^2),
which holds a cart at rest with a small creep (about v_r F / lim) instead of the simulator's
stick-slip spring: this keeps the model smooth for the EKF's Jacobians.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from .errors import InvalidCartParameter

GRAVITY_MPS2 = 9.81


@dataclasses.dataclass(frozen=True)
class CartModelParams:
    """The cart's assumed numbers (docs/mm_cart_pushing.md#cart-numbers).

    Defaults equal the simulated cart (``mm_sim_bridge.model.SceneParams`` and the friction
    defaults of ``mm_sim_bridge.params.SimBridgeParams``); :func:`cart_params_from_simulator`
    reads them from those objects.

    Attributes:
        mass_kg: m_c, 45 kg (§6.4).
        handle_to_axle_m: L, axle midpoint to handle, 0.89 m (§6.4).
        width_m: deck width (assumption, 0.60 m).
        deck_overhang_m: the deck reaches this far behind the handle and ahead of the axle [m].
        rear_overhang_m: the deck's rear face (the face the laser sees) this far behind the
            handle [m]; None: ``deck_overhang_m``. The EKF estimates it from the grasp
            (:mod:`.cart_ekf`, its ninth state), so it can differ from the prior.
        com_behind_axle_m: d, COM distance behind the axle midpoint (uniform deck: 0.445 m).
        yaw_inertia_com_kgm2: I_com, yaw inertia about the COM (uniform deck: 5.03 kg m^2).
        rolling_coeff: rolling resistance / normal load (0.02).
        static_coeff: breakaway resistance / normal load at rest (0.06).
        breakaway_speed_mps: v_s, static-to-rolling speed scale (0.02 m/s).
        lateral_mu: fixed-wheel lateral friction coefficient (0.8): above mu N_a the cart slips.
        friction_regularisation_mps: v_r of the regularised Coulomb sign [m/s].
    """

    mass_kg: float = 45.0
    handle_to_axle_m: float = 0.89
    width_m: float = 0.60
    deck_overhang_m: float = 0.05
    rear_overhang_m: float | None = None
    com_behind_axle_m: float = 0.445
    yaw_inertia_com_kgm2: float = 45.0 * (0.99 ** 2 + 0.60 ** 2) / 12.0
    rolling_coeff: float = 0.02
    static_coeff: float = 0.06
    breakaway_speed_mps: float = 0.02
    lateral_mu: float = 0.8
    friction_regularisation_mps: float = 0.002

    def __post_init__(self):
        for name in ('mass_kg', 'handle_to_axle_m', 'width_m', 'yaw_inertia_com_kgm2',
                     'breakaway_speed_mps', 'friction_regularisation_mps'):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise InvalidCartParameter(f'{name} must be a finite number > 0, got {v}')
        if self.rear_overhang_m is not None and not (
                math.isfinite(self.rear_overhang_m)
                and -self.handle_to_axle_m < self.rear_overhang_m <= self.handle_to_axle_m):
            raise InvalidCartParameter(
                f'rear_overhang_m must lie in (-L, L] = (-{self.handle_to_axle_m}, '
                f'{self.handle_to_axle_m}] m, got {self.rear_overhang_m}')
        for name in ('deck_overhang_m', 'rolling_coeff', 'static_coeff', 'lateral_mu'):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise InvalidCartParameter(f'{name} must be a finite number >= 0, got {v}')
        if not 0.0 <= self.com_behind_axle_m <= self.handle_to_axle_m:
            raise InvalidCartParameter(
                f'com_behind_axle_m must lie between the axle (0) and the handle '
                f'({self.handle_to_axle_m} m), got {self.com_behind_axle_m}')
        if self.static_coeff < self.rolling_coeff:
            raise InvalidCartParameter(
                f'static_coeff ({self.static_coeff}) must be >= rolling_coeff ({self.rolling_coeff})')

    @property
    def yaw_inertia_axle_kgm2(self) -> float:
        """I_A = I_com + m d^2: the I_c of theta'' = L f2 / I_c (about the axle midpoint) [kg m^2]."""
        return self.yaw_inertia_com_kgm2 + self.mass_kg * self.com_behind_axle_m ** 2

    @property
    def axle_load_n(self) -> float:
        """Normal load on the fixed wheels N_a = m g (L - d) / L [N]."""
        L = self.handle_to_axle_m
        return self.mass_kg * GRAVITY_MPS2 * (L - self.com_behind_axle_m) / L

    @property
    def caster_load_n(self) -> float:
        """Normal load on the casters N_h = m g - N_a [N]."""
        return self.mass_kg * GRAVITY_MPS2 - self.axle_load_n

    @property
    def box_x_range_m(self) -> tuple[float, float]:
        """The deck's (rear, front) x in the cart frame [m]: the outline the laser sees."""
        rear = self.deck_overhang_m if self.rear_overhang_m is None else self.rear_overhang_m
        return (-self.handle_to_axle_m - rear, self.deck_overhang_m)


def cart_params_from_simulator(scene, bridge=None, **overrides) -> CartModelParams:
    """The cart numbers of the simulator.

    Args:
        scene: an object with ``SceneParams``' cart attributes (``cart_mass_kg``,
            ``cart_handle_length_m``, ``cart_width_m``, ``cart_com_x_m``, ``cart_yaw_inertia_com``).
        bridge: optionally an object with ``SimBridgeParams``' friction attributes
            (``cart_rolling_coeff``, ``cart_static_coeff``, ``cart_breakaway_speed_mps``,
            ``cart_mu_lateral``); the defaults are kept without it.
        overrides: further :class:`CartModelParams` fields.
    """
    kw = dict(mass_kg=scene.cart_mass_kg, handle_to_axle_m=scene.cart_handle_length_m,
              width_m=scene.cart_width_m,
              deck_overhang_m=0.5 * (scene.cart_deck_length_m - scene.cart_handle_length_m),
              com_behind_axle_m=-scene.cart_com_x_m,
              yaw_inertia_com_kgm2=scene.cart_yaw_inertia_com)
    if bridge is not None:
        kw.update(rolling_coeff=bridge.cart_rolling_coeff, static_coeff=bridge.cart_static_coeff,
                  breakaway_speed_mps=bridge.cart_breakaway_speed_mps,
                  lateral_mu=bridge.cart_mu_lateral)
    kw.update(overrides)
    return CartModelParams(**kw)


# ---------------------------------------------------------------------------- kinematics
def heading_axes(theta: float) -> tuple[np.ndarray, np.ndarray]:
    """(e1, e2): the heading and its left normal in the world frame, each (2,)."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([c, s]), np.array([-s, c])


def kinematics_rates(theta: float, v1: float, v2: float) -> np.ndarray:
    """(x_c', y_c', theta_c') of (6.3)-(6.5) [m/s, m/s, rad/s], shape (3,)."""
    return np.array([v1 * math.cos(theta), v1 * math.sin(theta), v2])


def lateral_velocity(theta: float, x_dot: float, y_dot: float) -> float:
    """x_c' sin theta_c - y_c' cos theta_c: zero under the constraint (6.6) [m/s]."""
    return x_dot * math.sin(theta) - y_dot * math.cos(theta)


def forward_velocity(theta: float, x_dot: float, y_dot: float) -> float:
    """v1 = x_c' cos theta_c + y_c' sin theta_c (§6.3.2) [m/s]."""
    return x_dot * math.cos(theta) + y_dot * math.sin(theta)


def handle_position(pose, handle_to_axle_m: float) -> np.ndarray:
    """Handle point p_c - L e1 in the world [m], shape (2,)."""
    x, y, th = pose[0], pose[1], pose[2]
    return np.array([x - handle_to_axle_m * math.cos(th), y - handle_to_axle_m * math.sin(th)])


def cart_pose_from_handle(handle_xy, theta: float, handle_to_axle_m: float) -> np.ndarray:
    """Axle-midpoint pose whose handle is at ``handle_xy`` with heading ``theta``, shape (3,)."""
    return np.array([handle_xy[0] + handle_to_axle_m * math.cos(theta),
                     handle_xy[1] + handle_to_axle_m * math.sin(theta), theta])


# ---------------------------------------------------------------------------- the force map
def force_components_from_world(force_world, theta: float) -> tuple[float, float]:
    """(f1, f2) of a handle force given in the world frame: f1 = F.e1, f2 = -F.e2 [N].

    Inverse of :func:`world_force_from_components` (§6.3.2, sign derived in
    docs/mm_cart_pushing.md#force-map).
    """
    c, s = math.cos(theta), math.sin(theta)
    fx, fy = float(force_world[0]), float(force_world[1])
    return c * fx + s * fy, s * fx - c * fy


def world_force_from_components(f1: float, f2: float, theta: float) -> np.ndarray:
    """The end effector's force on the cart in the world frame (§6.3.2, corrected) [N], (2,).

    f_x = f1 cos theta_c + f2 sin theta_c,  f_y = f1 sin theta_c - f2 cos theta_c: F = f1 e1 - f2 e2
    with theta_c counter-clockwise from x and the handle behind the axle, so that f2 > 0 gives
    theta_c'' = +L f2 / I_c (docs/errata.md#force-map).
    """
    c, s = math.cos(theta), math.sin(theta)
    return np.array([f1 * c + f2 * s, f1 * s - f2 * c])


# ---------------------------------------------------------------------------- friction
def _stribeck(speed_sq: float, rolling_n: float, static_n: float, v_s: float) -> tuple[float, float]:
    """Friction bound lim(|v|) [N] and d lim / d(|v|^2), as a function of |v|^2."""
    e = math.exp(-speed_sq / (v_s * v_s))
    lim = rolling_n + (static_n - rolling_n) * e
    return lim, -(static_n - rolling_n) * e / (v_s * v_s)


def friction_generalised_forces(v1: float, omega: float, p: CartModelParams,
                                with_jacobian: bool = False):
    """Wheel friction as generalised forces (Q_1 [N] on v1, Q_2 [N m] on omega).

    Axle: -lim_a(|v1|) v1 / sqrt(v1^2 + v_r^2). Casters at the handle, velocity (v1, -L omega) in
    (e1, e2): F_h = -g(rho^2) v_h with g = lim_h(rho) / sqrt(rho^2 + v_r^2), rho^2 = v1^2 + L^2 omega^2,
    whose virtual power gives Q = -g (v1, L^2 omega).

    Returns:
        Q (2,), and with ``with_jacobian`` also dQ/d(v1, omega) (2, 2).
    """
    L = p.handle_to_axle_m
    vr2 = p.friction_regularisation_mps ** 2
    vs = p.breakaway_speed_mps
    na, nh = p.axle_load_n, p.caster_load_n
    # axle
    lim_a, dlim_a = _stribeck(v1 * v1, p.rolling_coeff * na, p.static_coeff * na, vs)
    ra = math.sqrt(v1 * v1 + vr2)
    qa = -lim_a * v1 / ra
    # casters
    rho2 = v1 * v1 + L * L * omega * omega
    lim_h, dlim_h = _stribeck(rho2, p.rolling_coeff * nh, p.static_coeff * nh, vs)
    rh = math.sqrt(rho2 + vr2)
    g = lim_h / rh
    Q = np.array([qa - g * v1, -g * L * L * omega])
    if not with_jacobian:
        return Q
    dqa = -(2.0 * v1 * dlim_a * v1 / ra + lim_a * vr2 / ra ** 3)
    dg_drho2 = dlim_h / rh - 0.5 * lim_h / rh ** 3
    dg = dg_drho2 * np.array([2.0 * v1, 2.0 * L * L * omega])
    J = np.array([[dqa - g - v1 * dg[0], -v1 * dg[1]],
                  [-L * L * omega * dg[0], -g * L * L - L * L * omega * dg[1]]])
    return Q, J


# ---------------------------------------------------------------------------- dynamics
def body_accelerations(v1: float, omega: float, f1: float, f2: float, p: CartModelParams,
                       yaw_torque_nm: float = 0.0, use_friction: bool = True) -> np.ndarray:
    """(v1', omega') of the cart, the dynamics (6.7) with the COM d behind the axle.

    m v1' = f1 + Q_1 - m d omega^2;  I_A omega' = L f2 + tau_z + Q_2 + m d v1 omega
    (module docstring; with d = 0 and no friction: v1' = f1 / m_c, theta'' = L f2 / I_c).
    """
    m, d, L, I = p.mass_kg, p.com_behind_axle_m, p.handle_to_axle_m, p.yaw_inertia_axle_kgm2
    q = friction_generalised_forces(v1, omega, p) if use_friction else (0.0, 0.0)
    return np.array([(f1 + q[0]) / m - d * omega * omega,
                     (L * f2 + yaw_torque_nm + q[1] + m * d * v1 * omega) / I])


def world_accelerations(theta: float, v1: float, omega: float, v1_dot: float) -> np.ndarray:
    """(x_c'', y_c'') = v1' e1 + v1 omega e2: the derivative of (6.3)-(6.4) [m/s^2], (2,)."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([v1_dot * c - v1 * omega * s, v1_dot * s + v1 * omega * c])


def state_derivative(x, force_world, p: CartModelParams, yaw_torque_nm: float = 0.0,
                     use_friction: bool = True) -> np.ndarray:
    """d/dt of the state (x_c, y_c, theta_c, v1, omega) under a world-frame handle force, (5,)."""
    th, v1, w = float(x[2]), float(x[3]), float(x[4])
    f1, f2 = force_components_from_world(force_world, th)
    acc = body_accelerations(v1, w, f1, f2, p, yaw_torque_nm, use_friction)
    return np.array([v1 * math.cos(th), v1 * math.sin(th), w, acc[0], acc[1]])


def state_jacobian(x, force_world, p: CartModelParams, use_friction: bool = True) -> np.ndarray:
    """d(state_derivative)/d(state), analytic, shape (5, 5)."""
    th, v1, w = float(x[2]), float(x[3]), float(x[4])
    c, s = math.cos(th), math.sin(th)
    fx, fy = float(force_world[0]), float(force_world[1])
    m, d, L, I = p.mass_kg, p.com_behind_axle_m, p.handle_to_axle_m, p.yaw_inertia_axle_kgm2
    # f1 = c fx + s fy, f2 = s fx - c fy
    df1 = -s * fx + c * fy
    df2 = c * fx + s * fy
    A = np.zeros((5, 5))
    A[0, 2], A[0, 3] = -v1 * s, c
    A[1, 2], A[1, 3] = v1 * c, s
    A[2, 4] = 1.0
    A[3, 2] = df1 / m
    A[3, 4] = -2.0 * d * w
    A[4, 2] = L * df2 / I
    A[4, 3] = m * d * w / I
    A[4, 4] = m * d * v1 / I
    if use_friction:
        _, Jq = friction_generalised_forces(v1, w, p, with_jacobian=True)
        A[3, 3:5] += Jq[0] / m
        A[4, 3:5] += Jq[1] / I
    return A


class CartModel:
    """The cart's equations with one parameter set (composes the pure functions above).

    Args:
        params: the cart numbers (defaults: the simulated cart).
    """

    def __init__(self, params: CartModelParams = CartModelParams()):
        self.params = params

    def derivative(self, x, force_world, yaw_torque_nm: float = 0.0,
                   use_friction: bool = True) -> np.ndarray:
        """:func:`state_derivative` with this model's parameters."""
        return state_derivative(x, force_world, self.params, yaw_torque_nm, use_friction)

    def step(self, x, force_world, dt: float, yaw_torque_nm: float = 0.0,
             use_friction: bool = True, max_substep_s: float = 1e-3) -> np.ndarray:
        """Integrate (6.3)-(6.7) over ``dt`` [s] with a constant world-frame handle force (RK4).

        The force is constant in the world frame over ``dt``; (f1, f2) follow the heading.
        """
        n = max(1, int(math.ceil(dt / max_substep_s - 1e-9)))
        h = dt / n
        x = np.asarray(x, dtype=float).copy()
        for _ in range(n):
            k1 = self.derivative(x, force_world, yaw_torque_nm, use_friction)
            k2 = self.derivative(x + 0.5 * h * k1, force_world, yaw_torque_nm, use_friction)
            k3 = self.derivative(x + 0.5 * h * k2, force_world, yaw_torque_nm, use_friction)
            k4 = self.derivative(x + h * k3, force_world, yaw_torque_nm, use_friction)
            x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return x

    def step_body_force(self, x, f1: float, f2: float, dt: float, yaw_torque_nm: float = 0.0,
                        use_friction: bool = True, max_substep_s: float = 1e-3) -> np.ndarray:
        """Integrate with (f1, f2) fixed in the cart frame (they turn with the heading)."""
        n = max(1, int(math.ceil(dt / max_substep_s - 1e-9)))
        h = dt / n
        x = np.asarray(x, dtype=float).copy()

        def f(z):
            return self.derivative(z, world_force_from_components(f1, f2, z[2]), yaw_torque_nm,
                                   use_friction)
        for _ in range(n):
            k1 = f(x)
            k2 = f(x + 0.5 * h * k1)
            k3 = f(x + 0.5 * h * k2)
            k4 = f(x + h * k3)
            x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return x
