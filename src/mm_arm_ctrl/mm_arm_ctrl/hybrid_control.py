"""Continuous laws of Ch. 4: u1 (4.2) of §4.1, u3 (4.12) of §4.3.3 and the composite (4.19) of §4.3.3.

The variants that use them are the law classes of :mod:`mm_arm_ctrl.laws`.
"""
from __future__ import annotations

import math

import eigenpy
import numpy as np

from .arm_state import ArmTick, lever_transform_inverse
from .damped_inverse import damped_wrist_centre_inverse, task_damped_inverse
from .joint_replanner import weighted_least_squares_step


def joint_computed_torque(D: np.ndarray, h: np.ndarray, q: np.ndarray, dq: np.ndarray,
                          q_d: np.ndarray, dq_d: np.ndarray, ddq_d: np.ndarray,
                          kp: np.ndarray, kv: np.ndarray) -> np.ndarray:
    """u1 = D (q̈^d + K_Vq e_q2 + K_Pq e_q1) + c + g, (4.2) of §4.1.

    Args:
        D: inertia D(q) [kg m^2], (6, 6); h: c(q, q̇) + g(q) [N m], (6,).
        q, dq: measured joints [rad], [rad/s]; q_d, dq_d, ddq_d: reference [rad, rad/s, rad/s^2].
        kp: K_Pq diagonal [1/s^2]; kv: K_Vq diagonal [1/s], each (6,).

    Returns:
        Joint torques [N m], (6,).
    """
    return D @ (ddq_d + kv * (dq_d - dq) + kp * (q_d - q)) + h


def task_acceleration(a_d: np.ndarray, e1: np.ndarray, e2: np.ndarray, dJdq: np.ndarray,
                      kp: np.ndarray, kv: np.ndarray) -> np.ndarray:
    """ẍ^d − J̇q̇ + K_Vx e_x2 + K_Px e_x1, the bracket of (4.5)/(4.12) of §4.3.3, shape (6,).

    e1 = (p^d − p, log(R^d Rᵀ)) [m, rad]; e2 = ẋ^d − J q̇ [m/s, rad/s]; a_d, dJdq [m/s², rad/s²].
    """
    return a_d - dJdq + kv * e2 + kp * e1


def task_computed_torque(D: np.ndarray, h: np.ndarray, J_sharp: np.ndarray,
                         a_task: np.ndarray) -> np.ndarray:
    """u3 = D J^# (ẍ^d − J̇q̇ + K_Vx e_x2 + K_Px e_x1) + c + g, (4.12) of §4.3.3 [N m], (6,)."""
    return D @ (J_sharp @ a_task) + h


def exact_task_torque(k: ArmTick, a_task: np.ndarray, v_ref: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray]:
    """u3 of (4.12) of §4.3.3 in Ω0, where m_s1 = 0 makes J^# = J⁻¹ exactly ((4.11)).

    One LU of J serves both right-hand sides. Returns (u3 [N m], J⁻¹ ẋ^d [rad/s]), each (6,).
    """
    lu = eigenpy.PartialPivLU(k.J)
    return k.D @ lu.solve(a_task) + k.h, lu.solve(v_ref)


def damped_task_torque(k: ArmTick, a_task: np.ndarray, lambdas: np.ndarray, m_s1: float
                       ) -> np.ndarray:
    """u3 of (4.12) of §4.3.3 with the damped inverse J^# of (4.11) [N m], (6,).

    J_w^# damps J11 and J22 separately by (λ_b, λ_i, λ_w) of (4.9) times m_s1
    (:func:`mm_arm_ctrl.damped_inverse.damped_wrist_centre_inverse`); the tool's lever arm
    from the wrist centre maps it to the tool point.
    """
    Jws, _ = damped_wrist_centre_inverse(k.J_w, k.z1, k.p_wc, lambdas, m_s1)
    J_sharp = task_damped_inverse(Jws, lever_transform_inverse(k.p - k.p_wc))
    return task_computed_torque(k.D, k.h, J_sharp, a_task)


def path_joint_velocity(J: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Joint velocity the path asks for, (JᵀJ + 10⁻⁴ I)⁻¹ Jᵀ v [rad/s] (lightly damped; for the
    friction sign only): the weighted least-squares step with w1 = 1, w2 = 10⁻⁴."""
    return weighted_least_squares_step(J, v, 1.0, 1e-4)


def composite_torque(u1: np.ndarray, u3: np.ndarray, m_s2: np.ndarray) -> np.ndarray:
    """u = (I − m_s2) u3 + m_s2 u1, (4.19) of §4.3.3, with m_s2 given by its diagonal (6,)."""
    return (1.0 - m_s2) * u3 + m_s2 * u1


def friction_torque(dq: np.ndarray, dq_desired: np.ndarray, viscous: np.ndarray,
                    coulomb: np.ndarray, width_rps: float) -> np.ndarray:
    """Nominal friction compensation B q̇ + T_c tanh(q̇^d / width) [N m], shape (6,).

    The viscous part uses the measured velocity; the Coulomb part the desired joint velocity
    (the usual choice: the measured sign flips with noise and small reversals at rest, which would
    make the compensation chatter by ±2 T_c)."""
    return viscous * dq + coulomb * np.tanh(dq_desired / width_rps)


def clamp_torque(u: np.ndarray, limits: np.ndarray) -> tuple[np.ndarray, bool]:
    """Clip to ±limits; non-finite entries become 0. Returns (torque, saturated_or_invalid)."""
    if not math.isfinite(u.sum()):
        v = np.where(np.isfinite(u), u, 0.0)
        return np.clip(v, -limits, limits), True
    out = np.minimum(np.maximum(u, -limits), limits)   # np.clip, without its wrapper's cost
    return out, out.tolist() != u.tolist()
