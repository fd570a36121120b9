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
   plus the nominal friction compensation, clamped to the PUMA limits.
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
from mm_common.mobile_manipulator import (MobileManipulator, MobileManipulatorParams,
                                          UnifiedModelSingular, oat_from_matrix,
                                          oat_rate_matrix, oat_rate_matrix_derivative,
                                          tracking_law)

from . import switching
from .controller import ArmController, ControllerStatus, TaskTarget, extrapolate_target
from .hybrid_control import clamp_torque
from .params import ArmControllerParams

#: Channels of /arm_controller/unified_state.
UNIFIED_CHANNELS = ('law', 'e_x_m', 'e_y_m', 'e_z_m', 'e_rot_rad', 'u_xb', 'u_yb', 'u_thb',
                    'base_x_m', 'base_y_m', 'base_yaw_rad', 'pd_x', 'pd_y', 'pd_z', 'p_x', 'p_y',
                    'p_z', 'tau_max_ratio')
LAW_UNIFIED, LAW_HYBRID, LAW_HOLD = 0.0, 1.0, 2.0


@dataclasses.dataclass(frozen=True)
class BaseMotion:
    """Measured base pose (x_b, y_b, θ_b) and its world twist (ẋ_b, ẏ_b, θ̇_b) at ``stamp_s``."""

    stamp_s: float
    pose: np.ndarray
    twist: np.ndarray

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Pose and twist extrapolated to t [s] at constant twist."""
        return self.pose + self.twist * (t - self.stamp_s), self.twist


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

    Position and orientation exact; twist relative to the arm base (v − v_o − ω_b × (p − o),
    ω − ω_b, rotated into it); acceleration R_abᵀ a_d (the base's own acceleration terms are
    left out: the hybrid's feedback absorbs them).
    """
    o, R = arm_base_pose(base_pose)
    wb = np.array([0.0, 0.0, float(base_twist[2])])
    r_o = o - np.array([base_pose[0], base_pose[1], 0.0])
    v_o = np.array([base_twist[0], base_twist[1], 0.0]) + np.cross(wb, r_o)
    Rt = R.T
    p = Rt @ (np.asarray(p_d, float) - o)
    v_lin = Rt @ (v_d[:3] - v_o - np.cross(wb, p_d - o))
    v_ang = Rt @ (v_d[3:] - wb)
    a = np.concatenate([Rt @ a_d[:3], Rt @ a_d[3:]])
    return TaskTarget(t, p, Rt @ R_d, np.concatenate([v_lin, v_ang]), a)


def oat_reference(R_d, w_d, dw_d) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(O, A, T), their rates E⁻¹ω and accelerations E⁻¹(ω̇ − Ė (Ȯ, Ȧ, Ṫ)) of a reference."""
    oat = oat_from_matrix(R_d)
    E = oat_rate_matrix(oat)
    doat = np.linalg.solve(E, w_d)
    ddoat = np.linalg.solve(E, dw_d - oat_rate_matrix_derivative(oat, doat) @ doat)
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

    def set_params(self, params: ArmControllerParams) -> None:
        self.params = params
        self.core.set_params(params)

    def gains(self) -> tuple[np.ndarray, np.ndarray]:
        """(K_p, K_v) diagonals (9,) of (5.4) of §5.3.1."""
        p = self.params
        kp = np.concatenate([p.kp_task, [p.base_kp_per_s2] * 2, [p.base_yaw_kp_per_s2]])
        kv = np.concatenate([p.kv_task, [p.base_kv_per_s] * 2, [p.base_yaw_kv_per_s]])
        return kp, kv

    def tick(self, t: float, q, dq, base: BaseMotion | None, target: TaskTarget | None,
             base_target: BaseTarget | None, target_fresh: bool = True) -> np.ndarray:
        """Torques [N m] (6,) for the joint state at t [s]; always finite and within limits.

        No base motion yet, or no / stale / invalid EE target: the Ch. 4 controller's hold.
        No base target: the base rows hold the measured base (x_b^d = x_b, ẋ_b^d = 0).
        """
        q = np.asarray(q, float)
        dq = np.asarray(dq, float)
        if base is None or target is None or not target_fresh or not target.finite() or \
                not (np.all(np.isfinite(base.pose)) and np.all(np.isfinite(base.twist))):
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
        gam = PM.singular_conditions(q)
        in_omega0 = switching.m_s1(gam, self.params.betas) == 0.0
        try:
            tau_u, info = self._unified(t, q, dq, pose_b, twist_b, p_d, R_d, v_d, a_d, base_target)
        except (UnifiedModelSingular, np.linalg.LinAlgError):
            self.singular_ticks += 1
            tau_u, info = None, None
        if in_omega0 and tau_u is not None:
            self.law, tau = LAW_UNIFIED, tau_u
        else:
            self.law, tau = LAW_HYBRID, tau_h
        self._fill(pose_b, p_d, info, tau)
        return tau

    def _unified(self, t, q, dq, pose_b, twist_b, p_d, R_d, v_d, a_d, base_target):
        p9 = np.concatenate([q, pose_b])
        dp9 = np.concatenate([dq, twist_b])
        st = self.model.state(p9, dp9)
        oat, doat, ddoat = oat_reference(R_d, v_d[3:], a_d[3:])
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
        u = tracking_law(x_d, dx_d, ddx_d, st.x, st.dx, kp, kv)
        tau9 = self.model.linearising_torque(st, u)
        dq_des = np.linalg.solve(st.J_x, dx_d)[:6]
        p = self.params
        dq_sign = dq if p.friction_sign_from == 'measured' else dq_des
        tau, _sat = clamp_torque(self.core.friction_compensation(tau9[:6], dq, dq_sign),
                                 self.core.limits)
        return tau, (st, u)

    def _fill(self, pose_b, p_d, info, tau) -> None:
        s = self.state
        s[0] = self.law
        if info is not None:
            st, u = info
            e = p_d - st.tool_position
            s[1:4] = e
            s[5:8] = u[6:9]
            s[14:17] = st.tool_position
        else:
            s[1:4] = math.nan
            s[5:8] = math.nan
            s[14:17] = math.nan
        s[4] = float(self.core.state[10])      # task_rot_err_rad of the hybrid's view
        s[8:11] = pose_b
        s[11:14] = p_d
        s[17] = float(np.max(np.abs(tau) / self.core.limits))
