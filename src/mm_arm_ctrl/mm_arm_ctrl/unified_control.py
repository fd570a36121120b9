"""The arm's ``unified`` mode (Ch. 5): torques from the unified model, the Ch. 4 hybrid as net.

ROS-free. Each tick, with the measured arm joints (q, q̇), the measured base pose and world
twist (from /odom, extrapolated to the tick by its twist), the EE target in ``odom`` and the
base target (pose and twist in ``odom``):

1. **Unified law.** p = (q, x_b, y_b, θ_b), ṗ = (q̇, ẋ_b, ẏ_b, θ̇_b);
   :meth:`mm_common.mobile_manipulator.MobileManipulator.state` gives x, ẋ, J_x, J̇_x ṗ, M, h.
   x_d = (p_d, O_d, A_d, T_d, x_b^d, y_b^d, θ_b^d) with the angle rates E⁻¹ ω_d and accelerations
   E⁻¹(ω̇_d − Ė (Ȯ, Ȧ, Ṫ)_d); u = ẍ_d + K_v (ẋ_d − ẋ) + K_p (x_d − x) ((5.4) of §5.3.1) with the
   Ch. 4 task gains K_Px, K_Vx on the EE rows and ``base_kp_per_s2``, ``base_kv_per_s`` on the
   base rows (the same gains as the platform's unified mode, which realises the base rows of
   u); τ = M J_x⁻¹(u − J̇_x ṗ) + h ((5.1) of §5.3.1); the arm's six rows τ_1 are commanded,
   plus the nominal friction compensation, clamped to the PUMA limits. With
   ``use_measured_base_accel`` the base rows of p̈ are the measured base acceleration instead of
   u_b (the velocity-commanded base realises u_b only approximately, and not at all when
   blocked), so the EE rows still give ẍ = u for the base motion that happens.
2. **Hybrid safety net.** The EE target is also expressed in ``arm_base`` with the measured base
   motion (pose p_rel = R_abᵀ(p − o_ab), twist relative to the moving arm base, acceleration
   R_abᵀ ẍ_d without the base's acceleration terms) and the Ch. 4 controller
   (:class:`mm_arm_ctrl.controller.ArmController`, variant ``hybrid``) ticks on it every tick,
   so its switching state (m7, m8, dwell, replanner) is always current.
3. **How they combine.** In Ω0 (m_s1 = 0 of (4.3) of §4.3.2: every |γ| above its β) the
   unified torque is commanded. In Ω1 ∪ Ω2 (m_s1 = 1), or when J_x is singular
   (:class:`~mm_common.mobile_manipulator.UnifiedModelSingular`), the hybrid's torque is
   commanded: its damped inverse (4.11) in Ω1 and joint-level control (4.19) in Ω2. The switch is
   per tick and takes the state as it is (both laws are computed-torque laws on the same
   target and gains, so the torque changes little at the Ω0 boundary). The coordinator's r
   rule keeps the arm in Ω0 when the base can help; the net is for when it cannot (base held or
   blocked).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from mm_common import puma560 as PM
from mm_common.frames import rot_z, wrap_angle
from mm_common.mobile_manipulator import (MobileManipulator, MobileManipulatorParams, TaskRows,
                                          UnifiedModelSingular, oat_from_matrix,
                                          oat_rate_matrix_derivative, oat_rate_matrix_inverse,
                                          task_rows_from_arm, tracking_law)

from .controller import (STATE_CHANNELS, ArmController, ControllerStatus, TaskTarget,
                         extrapolate_target)
from .hybrid_control import clamp_torque
from .params import ArmControllerParams

#: Channels of /arm_controller/unified_state.
UNIFIED_CHANNELS = ('law', 'e_x_m', 'e_y_m', 'e_z_m', 'e_rot_rad', 'u_xb', 'u_yb', 'u_thb',
                    'base_x_m', 'base_y_m', 'base_yaw_rad', 'pd_x', 'pd_y', 'pd_z', 'p_x', 'p_y',
                    'p_z', 'tau_max_ratio')
LAW_UNIFIED, LAW_HYBRID, LAW_HOLD = 0.0, 1.0, 2.0
_I_MS1 = STATE_CHANNELS.index('m_s1')


@dataclasses.dataclass(frozen=True)
class BaseMotion:
    """Measured base pose (x_b, y_b, θ_b), world twist (ẋ_b, ẏ_b, θ̇_b) and acceleration at
    ``stamp_s`` (the acceleration from the last two /odom twists; None: 0)."""

    stamp_s: float
    pose: np.ndarray
    twist: np.ndarray
    accel: np.ndarray | None = None

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Pose and twist extrapolated to t [s] at constant acceleration."""
        dt = t - self.stamp_s
        if self.accel is None:
            return self.pose + self.twist * dt, self.twist
        return (self.pose + (self.twist + 0.5 * dt * self.accel) * dt,
                self.twist + self.accel * dt)


@dataclasses.dataclass(frozen=True)
class BaseTarget:
    """Base reference (x_b^d, y_b^d, θ_b^d) and feed-forward twist in ``odom`` at ``stamp_s``."""

    stamp_s: float
    pose: np.ndarray
    twist: np.ndarray

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        return self.pose + self.twist * (t - self.stamp_s), self.twist


def arm_base_pose(base_pose, mount_xyz=PM.MOUNT_XYZ_IN_BASE,
                  mount_yaw: float = PM.MOUNT_YAW_IN_BASE) -> tuple[np.ndarray, np.ndarray]:
    """(o (3,) [m], R (3, 3)) of ``arm_base`` in ``odom`` for the base pose (x_b, y_b, θ_b)."""
    x, y, th = (float(v) for v in base_pose)
    o = np.array([x, y, 0.0]) + rot_z(th) @ np.asarray(mount_xyz, float)
    return o, rot_z(th + mount_yaw)


def target_in_arm_base(p_d, R_d, v_d, a_d, base_pose, base_twist, t: float) -> TaskTarget:
    """The world EE target (p_d (3,), R_d, v_d (6,), a_d (6,)) as seen from the moving arm base.

    Position and orientation exact; twist relative to the arm base (v − v_o − ω_b × (p − o) =
    v − (ẋ_b, ẏ_b, 0) − ω_b × (p − b), b the base centre; ω − ω_b), rotated into it;
    acceleration R_abᵀ a_d (the base's own acceleration terms are left out: the hybrid's
    feedback absorbs them).
    """
    # (scalar arithmetic on floats: numpy's per-call cost dominates on 3-vectors)
    x, y, th = float(base_pose[0]), float(base_pose[1]), float(base_pose[2])
    vx, vy, w = float(base_twist[0]), float(base_twist[1]), float(base_twist[2])
    c, s = math.cos(th), math.sin(th)
    mx, my, mz = PM.MOUNT_XYZ_IN_BASE
    ca, sa = math.cos(th + PM.MOUNT_YAW_IN_BASE), math.sin(th + PM.MOUNT_YAW_IN_BASE)
    px, py, pz = (float(v) for v in p_d)
    v0, v1, v2, w0, w1, w2 = v_d.tolist()
    rx, ry = px - x, py - y
    dx, dy, dz = rx - (c * mx - s * my), ry - (s * mx + c * my), pz - mz    # p − o
    lx, ly = v0 - vx + w * ry, v1 - vy - w * rx
    a0, a1, a2, b0, b1, b2 = a_d.tolist()
    Rt = np.array([[ca, sa, 0.0], [-sa, ca, 0.0], [0.0, 0.0, 1.0]])
    return TaskTarget(t, np.array([ca * dx + sa * dy, -sa * dx + ca * dy, dz]), Rt @ R_d,
                      np.array([ca * lx + sa * ly, -sa * lx + ca * ly, v2,
                                ca * w0 + sa * w1, -sa * w0 + ca * w1, w2 - w]),
                      np.array([ca * a0 + sa * a1, -sa * a0 + ca * a1, a2,
                                ca * b0 + sa * b1, -sa * b0 + ca * b1, b2]))


def oat_reference(R_d, w_d: np.ndarray, dw_d: np.ndarray, min_cos_a: float = 1e-8
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(O, A, T), their rates E⁻¹ω and accelerations E⁻¹(ω̇ − Ė (Ȯ, Ȧ, Ṫ)) of a reference.

    Raises:
        UnifiedModelSingular: |cos A| of the reference below ``min_cos_a``.
    """
    oat = oat_from_matrix(R_d)
    if not abs(math.cos(float(oat[1]))) >= min_cos_a:
        raise UnifiedModelSingular('the reference orientation has cos A = 0')
    if not any(w_d.tolist()) and not any(dw_d.tolist()):      # a fixed orientation
        return oat, np.zeros(3), np.zeros(3)
    E_inv = oat_rate_matrix_inverse(oat)
    doat = E_inv @ w_d
    ddoat = E_inv @ (dw_d - oat_rate_matrix_derivative(oat, doat) @ doat)
    return oat, doat, ddoat


class UnifiedArmController:
    """The unified law with the Ch. 4 hybrid as the net (module docstring).

    Args:
        params: the arm controller's parameters (``variant`` must be ``hybrid``).
        base_mass_kg, base_yaw_inertia_kgm2: the base's inertia for the 9-DOF model.
    """

    def __init__(self, params: ArmControllerParams, base_mass_kg: float,
                 base_yaw_inertia_kgm2: float):
        self.params = params
        self.core = ArmController(params)
        self.model = MobileManipulator(MobileManipulatorParams(
            base_mass_kg=base_mass_kg, base_yaw_inertia_kgm2=base_yaw_inertia_kgm2,
            tool_offset_m=params.tool_offset_m, payload_mass_kg=params.payload_mass_kg,
            payload_com_m=params.payload_com_m))
        self.state = np.zeros(len(UNIFIED_CHANNELS))
        self.law = LAW_HOLD
        self.singular_ticks = 0
        self._gains_for = None
        self._gains = None

    def set_params(self, params: ArmControllerParams) -> None:
        self.params = params
        self.core.set_params(params)

    def gains(self) -> tuple[np.ndarray, np.ndarray]:
        """(K_p, K_v) diagonals (9,) of (5.4) of §5.3.1 (rebuilt when the parameters change)."""
        p = self.params
        if self._gains_for is not p:
            kp = np.concatenate([p.kp_task, [p.base_kp_per_s2] * 2, [p.base_yaw_kp_per_s2]])
            kv = np.concatenate([p.kv_task, [p.base_kv_per_s] * 2, [p.base_yaw_kv_per_s]])
            self._gains, self._gains_for = (kp, kv), p
        return self._gains

    def tick(self, t: float, q, dq, base: BaseMotion | None, target: TaskTarget | None,
             base_target: BaseTarget | None, target_fresh: bool = True) -> np.ndarray:
        """Torques [N m] (6,) for the joint state at t [s]; always finite and within limits.

        No base motion yet, or no / stale / invalid EE target: the Ch. 4 controller's hold.
        No base target: the base rows hold the measured base (x_b^d = x_b, ẋ_b^d = 0).
        The hybrid's kinematics pass serves the unified law too (:func:`task_rows_from_arm`),
        and the unified law is computed only where it is commanded (Ω0).
        """
        q = np.asarray(q, float)
        dq = np.asarray(dq, float)
        if base is None or target is None or not target_fresh or not target.finite() or \
                not math.isfinite(float(base.pose.sum() + base.twist.sum())):
            self.law = LAW_HOLD
            tau = self.core.tick(t, q, dq, None if base is None or target is None else target,
                                 target_fresh and base is not None)
            self.state[0] = self.law
            return tau
        pose_b, twist_b = base.at(t)
        p_d, R_d, v_d, a_d = extrapolate_target(target, t)
        rel = target_in_arm_base(p_d, R_d, v_d, a_d, pose_b, twist_b, t)
        tau_h = self.core.tick(t, q, dq, rel, True)
        if self.core.status is ControllerStatus.INVALID_STATE:
            self.law = LAW_HOLD
            self.state[0] = self.law
            return tau_h
        k = self.core.kinematics
        mp = self.model.params
        rows = task_rows_from_arm(k.p, k.R, k.J, k.dJdq, k.twist, pose_b, twist_b,
                                  mp.mount_xyz_in_base_m, mp.mount_yaw_in_base_rad)
        u = None
        if self.core.state[_I_MS1] == 0.0:          # Ω0: m_s1 = 0 of (4.3) of §4.3.2
            try:
                tau, u = self._unified(t, q, dq, pose_b, twist_b, rows, p_d, R_d, v_d, a_d,
                                       base_target, base.accel)
            except UnifiedModelSingular:
                self.singular_ticks += 1
        if u is None:
            tau = tau_h
        self.law = LAW_UNIFIED if u is not None else LAW_HYBRID
        self._fill(pose_b, p_d, rows, u, tau)
        return tau

    def _unified(self, t, q, dq, pose_b, twist_b, rows: TaskRows, p_d, R_d, v_d, a_d,
                 base_target, base_accel=None):
        """(τ_1 with friction compensation, clamped (6,); u (9,)) of (5.1), (5.4) of §5.3.1.

        The base rows of p̈ are u_b as (5.1) prints them, or, with ``use_measured_base_accel``,
        the measured base acceleration: the arm rows then give the EE ẍ = u_task for the base
        motion that happens (a base that lags u_b, or is blocked), not the one asked for.
        """
        min_cos_a = 1.0 / self.model.params.max_condition_number
        oat, doat, ddoat = oat_reference(R_d, v_d[3:], a_d[3:], min_cos_a)
        if base_target is not None:
            xb_d, dxb_d = base_target.at(t)
            xb_d = xb_d.copy()
            xb_d[2] = pose_b[2] + wrap_angle(xb_d[2] - pose_b[2])
        else:
            xb_d, dxb_d = pose_b, np.zeros(3)
        x_d = np.concatenate([p_d, oat, xb_d])
        dx_d = np.concatenate([v_d[:3], doat, dxb_d])
        ddx_d = np.concatenate([a_d[:3], ddoat, np.zeros(3)])
        kp, kv = self.gains()
        u = tracking_law(x_d, dx_d, ddx_d, np.concatenate([rows.x, pose_b]),
                         np.concatenate([rows.dx, twist_b]), kp, kv)
        # p̈ = J_x⁻¹(u − J̇_x ṗ) and the joint velocity the reference asks for, J_x⁻¹ ẋ_d (the
        # Coulomb sign), from one factorisation; τ = M p̈ + h by one Newton–Euler pass
        p = self.params
        ddp_b = (base_accel if p.use_measured_base_accel and base_accel is not None
                 else u[6:])
        sol = rows.solve(np.column_stack([u[:6] - rows.dJdp, dx_d[:6]]),
                         np.column_stack([ddp_b, dx_d[6:]]), min_cos_a)
        tau9 = self.model.inverse_dynamics(np.concatenate([q, pose_b]),
                                           np.concatenate([dq, twist_b]), sol[:, 0])
        dq_sign = dq if p.friction_sign_from == 'measured' else sol[:6, 1]
        tau, _sat = clamp_torque(self.core.friction_compensation(tau9[:6], dq, dq_sign),
                                 self.core.limits)
        return tau, u

    def _fill(self, pose_b, p_d, rows: TaskRows, u, tau) -> None:
        s = self.state
        s[0] = self.law
        s[1:4] = p_d - rows.tool_position
        s[5:8] = u[6:9] if u is not None else math.nan
        s[14:17] = rows.tool_position
        s[4] = float(self.core.state[10])      # task_rot_err_rad of the hybrid's view
        s[8:11] = pose_b
        s[11:14] = p_d
        s[17] = float(np.max(np.abs(tau) / self.core.limits))
