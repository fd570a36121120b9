"""The arm controller's tick: one command per joint state (ROS-free, used by the node and bench).

:class:`ArmController` composes the pieces (compose, don't inherit): :class:`ArmKinematics`
(one Pinocchio pass), the singular conditions and switching, the damped inverse, the continuous
laws, the joint-space replanner and the baselines. It holds the only state the laws need
between ticks: m7(t⁻), m8(t⁻), the replanner's reference, the switch-out blend and the servo
baseline's integrated reference.
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import eigenpy
import numpy as np
import pinocchio as pin

from mm_common import puma560_params as P

from . import switching
from .arm_state import ArmKinematics, ArmTick, lever_transform_inverse, rotation_error
from .baselines import condition_number, plain_inverse, servo_velocity_scale
from .damped_inverse import (damped_wrist_centre_inverse, damping_factors, inverse3, svd3,
                             task_damped_inverse)
from .hybrid_control import (clamp_torque, composite_torque, friction_torque,
                             joint_computed_torque, task_acceleration, task_computed_torque)
from .joint_replanner import JointReplanner, limit_velocity, weighted_least_squares_step
from .params import ArmControllerParams
from .singularity import Region, manipulability_ratio, region, singular_conditions


class ControllerStatus(enum.Enum):
    """Status of a tick: (level, human message) for /diagnostics."""

    OK = ('OK', 'tracking the EE target')
    WAITING = ('OK', 'no EE target yet: holding position with gravity compensation')
    JOINT_LEVEL = ('OK', 'joint-level control near a singularity (Omega2)')
    SATURATED = ('WARN', 'torque command clamped to the joint limits')
    STALE_TARGET = ('WARN', 'EE target stale: holding position with gravity compensation')
    INVALID_TARGET = ('ERROR', 'EE target not finite: holding position with gravity compensation')
    INVALID_STATE = ('ERROR', 'joint state malformed or not finite: holding the last gravity torque')


#: State channels published on /arm_controller/state (order of :meth:`ArmController.state_vector`).
STATE_CHANNELS = (
    'region', 'm7', 'm8', 'm_s1', 'm_s2', 'gamma_b', 'gamma_i', 'gamma_w',
    'manipulability_ratio', 'task_pos_err_m', 'task_rot_err_rad', 'cond_J', 'servo_scale',
    'lambda_b', 'lambda_i', 'lambda_w', 'replanning', 'saturated', 'status',
    'p_x', 'p_y', 'p_z', 'pd_x', 'pd_y', 'pd_z', 'tick_us')

STATUS_CODES = {s: i for i, s in enumerate(ControllerStatus)}
_CODE_BY_NAME = {s.name: i for s, i in STATUS_CODES.items()}


@dataclass
class TaskTarget:
    """EE target in arm_base: pose, feed-forward twist and acceleration, and its stamp [s].

    p (3,) [m]; R (3, 3); v (6,) [m/s; rad/s]; a (6,) [m/s²; rad/s²]."""

    stamp_s: float
    p: np.ndarray
    R: np.ndarray
    v: np.ndarray
    a: np.ndarray

    def finite(self) -> bool:
        # (sums of the element lists: the same test as numpy's .sum(), at a third of the cost)
        return math.isfinite(sum(self.p.tolist()) + sum(self.R.ravel().tolist())
                             + sum(self.v.tolist()) + sum(self.a.tolist()))


def extrapolate_target(tg: TaskTarget, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                         np.ndarray]:
    """Target at time t [s] by its feed-forward (constant acceleration from its stamp).

    Returns (p [m], R, v (6,), a (6,)); arrival jitter of the target messages does not matter.
    """
    dt = t - tg.stamp_s
    a_dt = tg.a * dt
    v_dt = tg.v * dt
    half = 0.5 * a_dt * dt                # ½ a dt², linear rows then angular rows
    p = tg.p + v_dt[:3] + half[:3]
    w = v_dt[3:] + half[3:]
    # exp3(0) = I: skip the exponential for a fixed orientation (most targets)
    R = pin.exp3(w) @ tg.R if (w[0] != 0.0 or w[1] != 0.0 or w[2] != 0.0) else tg.R
    v = tg.v + a_dt
    return p, R, v, tg.a


def blend_offset(e0: np.ndarray, de0: np.ndarray, rate: float, tau: float
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Critically damped decay o(τ) = (e0 + (ė0 + λ e0) τ) e^{−λτ} and its two derivatives.

    Used after leaving joint level so that the task reference starts at the measured pose and
    twist (ẋ = J q̇, §4.3.3) and converges to the path. Shapes (6,).
    """
    A = e0
    B = de0 + rate * e0
    ex = math.exp(-rate * tau)
    # [o; ȯ; ö] = e^{−λτ} [[1, τ], [−λ, 1 − λτ], [λ², λ(λτ − 2)]] [A; B]: one product for all three
    C = np.array([[ex, ex * tau],
                  [-rate * ex, ex * (1.0 - rate * tau)],
                  [rate * rate * ex, rate * ex * (rate * tau - 2.0)]])
    o, do, ddo = C @ np.array((A, B))
    return o, do, ddo


def path_joint_velocity(J: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Joint velocity the path asks for, (JᵀJ + 10⁻⁴ I)⁻¹ Jᵀ v [rad/s] (lightly damped; for the
    friction sign only): the weighted least-squares step with w1 = 1, w2 = 10⁻⁴."""
    return weighted_least_squares_step(J, v, 1.0, 1e-4)


def _prime_decompositions() -> None:
    """Use each eigenpy decomposition of the tick once: the first call of each in a process is
    0.02–0.1 ms slower (one-time set-up), which would otherwise land in the first Ω1 tick."""
    A = np.arange(9.0).reshape(3, 3) ** 0.5      # any non-diagonal matrix (Jacobi sweeps run)
    svd3(A)
    inverse3(A + np.eye(3))
    B = np.kron(np.eye(2), A) + np.eye(6)
    eigenpy.PartialPivLU(B).solve(np.ones(6))
    path_joint_velocity(B, np.ones(6))


class ArmController:
    """Hybrid singularity-free PUMA 560 controller (Ch. 4) and its baselines.

    Args:
        params: validated :class:`ArmControllerParams`.
        dt: control period [s].
    """

    def __init__(self, params: ArmControllerParams, dt: float = 1e-3):
        self.params = params
        self.dt = dt
        self.kin = ArmKinematics(params.tool_offset_m, with_armature=True,
                                 payload_mass_kg=params.payload_mass_kg,
                                 payload_com_m=params.payload_com_m)
        self._tick = ArmTick()
        _prime_decompositions()
        self.limits = P.TORQUE_LIMITS_NM * params.torque_limit_scale
        self.viscous = P.viscous_friction()
        self.coulomb = P.coulomb_friction()
        self.replanner = JointReplanner(self.kin, params.w1, params.w2, params.max_joint_vel_rps,
                                        params.max_joint_acc_rps2,
                                        params.replan_residual_gain_per_s,
                                        params.replan_task_scale, params.replan_step_about)
        self._gains = self._gain_arrays(params)
        self.m7 = 0.0
        self.m8 = 0.0
        self._blend = None         # (t0, e0, de0) after a switch out
        self._servo_q = None
        self._servo_dq = np.zeros(6)
        self._hold_q = None
        self._last_q = None        # last valid q: its gravity torque is the answer to a bad state
        self.state = np.zeros(len(STATE_CHANNELS))
        self.status = ControllerStatus.WAITING
        self.switch_count = 0

    @staticmethod
    def _gain_arrays(p: ArmControllerParams):
        return (np.asarray(p.kp_task), np.asarray(p.kv_task), np.asarray(p.kp_joint),
                np.asarray(p.kv_joint))

    def set_params(self, params: ArmControllerParams) -> None:
        """Swap the parameter snapshot (tool offset is read-only)."""
        self.params = params
        self._gains = self._gain_arrays(params)
        self.limits = P.TORQUE_LIMITS_NM * params.torque_limit_scale
        self.replanner.w1, self.replanner.w2 = params.w1, params.w2
        self.replanner.v_max = np.asarray(params.max_joint_vel_rps)
        self.replanner.a_max = np.asarray(params.max_joint_acc_rps2)
        self.replanner.residual_gain_per_s = params.replan_residual_gain_per_s
        self.replanner.task_scale = params.replan_task_scale
        self.replanner.step_about = params.replan_step_about

    # ------------------------------------------------------------------ tick
    def tick(self, t: float, q, dq, target: TaskTarget | None, target_fresh: bool = True
             ) -> np.ndarray:
        """Compute the torque command [N m] (6,) for the joint state at sim time t [s].

        ``target`` None means no target yet; ``target_fresh`` False means it is stale.
        Torques are always finite and within the limits.
        """
        q = np.asarray(q, dtype=float)
        dq = np.asarray(dq, dtype=float)
        if q.shape != (6,) or dq.shape != (6,) or not math.isfinite(q.sum() + dq.sum()):
            self.status = ControllerStatus.INVALID_STATE
            self.state[STATE_CHANNELS.index('status')] = _CODE_BY_NAME[self.status.name]
            g = self.kin.gravity(self._last_q) if self._last_q is not None else np.zeros(6)
            tau, _ = clamp_torque(g, self.limits)
            return tau
        k = self.kin.compute(q, dq, self._tick)
        self._last_q = q.copy()   # gravity computed only when needed (saves a pass per tick)
        gam = singular_conditions(q).tolist()     # (γ_b, γ_i, γ_w) as floats for the scalar laws
        if target is None or not target_fresh or not target.finite():
            self.status = (ControllerStatus.WAITING if target is None else
                           ControllerStatus.STALE_TARGET if target.finite() and not target_fresh
                           else ControllerStatus.INVALID_TARGET)
            return self._hold(q, dq, k, gam)
        self._hold_q = None
        return self._track(t, q, dq, k, gam, target)

    def _hold(self, q, dq, k: ArmTick, gam) -> np.ndarray:
        p = self.params
        if self._hold_q is None:
            self._hold_q = q.copy()
        self.replanner.stop()
        self._servo_q = None
        self.m7 = self.m8 = 0.0
        u = joint_computed_torque(k.D, k.h, q, dq, self._hold_q, np.zeros(6), np.zeros(6),
                                  np.asarray(p.kp_joint), np.asarray(p.kv_joint))
        if p.use_friction_compensation:
            u = u + friction_torque(dq, np.zeros(6), self.viscous, self.coulomb,
                                    p.friction_velocity_width_rps)
        tau, sat = clamp_torque(u, self.limits)
        self._fill_state(k, gam, 0.0, np.zeros(3), np.zeros(6), np.nan, 1.0, sat, k.p, 0.0)
        return tau

    def _track(self, t, q, dq, k: ArmTick, gam, target: TaskTarget) -> np.ndarray:
        p = self.params
        kpx, kvx, kpq, kvq = self._gains
        p_d, R_d, v_d, a_d = extrapolate_target(target, t)
        status = ControllerStatus.OK
        ms1 = switching.m_s1(gam, p.betas)
        lambdas = damping_factors(gam, p.betas, (p.k_b0, p.k_i0, p.k_w0))
        ms2 = None                 # diagonal of m_s2 while joint level is on (hybrid only)
        cond = np.nan
        scale = 1.0

        # Switching (hybrid only): m7, m8 from their previous values, (4.17)–(4.18) of §4.3.3.
        if p.variant == 'hybrid':
            was_joint = self.m7 > 0.0 or self.m8 > 0.0
            self.m7, self.m8 = switching.step_switching((self.m7, self.m8), gam, p.alphas, p.delta)
            now_joint = self.m7 > 0.0 or self.m8 > 0.0
            if now_joint:
                ms2 = switching.m_s2_diag(self.m7, self.m8)
            if now_joint != was_joint:
                # Velocity continuity at each switch (§4.3.3): the reference restarts at the
                # measured pose and twist ẋ = J q̇ and merges into the path (critically damped),
                # so neither law is asked to remove the error of the other at once.
                if now_joint:
                    self.replanner.start(q, dq)
                else:
                    self.replanner.stop()
                e0 = np.concatenate([k.p - p_d, rotation_error(k.R, R_d)])
                self._blend = (t, e0, k.twist - v_d)
                self.switch_count += 1
        else:
            self.m7 = self.m8 = 0.0

        # Task reference: the path, or the path plus the decaying switch-out blend.
        p_ref, R_ref, v_ref, a_ref = p_d, R_d, v_d, a_d
        if self._blend is not None:
            t0, e0, de0 = self._blend
            tau_b = t - t0
            rate = p.switch_out_blend_rate_per_s
            if tau_b * rate > 8.0:
                self._blend = None
            else:
                o, do, ddo = blend_offset(e0, de0, rate, tau_b)
                p_ref = p_d + o[:3]
                R_ref = pin.exp3(o[3:]) @ R_d
                v_ref = v_d + do
                a_ref = a_d + ddo
        e1 = np.concatenate([p_ref - k.p, rotation_error(R_ref, k.R)])
        e2 = v_ref - k.twist
        a_task = task_acceleration(a_ref, e1, e2, k.dJdq, kpx, kvx)

        if p.variant in ('hybrid', 'dls') and ms1 == 0.0 and ms2 is None:
            # Ω0: J^# = J⁻¹ exactly ((4.11) with m_s1 = 0); one LU of J for both right-hand sides.
            lu = eigenpy.PartialPivLU(k.J)
            u = k.D @ lu.solve(a_task) + k.h
            dq_des = lu.solve(v_ref)
        elif p.variant in ('hybrid', 'dls'):
            # u3 (4.12) with J^#; at m7 = 1, m_s2 = I and (4.19) is u1 alone: u3 is not needed.
            u3 = None
            if self.m7 == 0.0:
                Jws, lam6 = damped_wrist_centre_inverse(k.J_w, k.z1, k.p_wc, lambdas, ms1)
                J_sharp = task_damped_inverse(Jws, lever_transform_inverse(k.p - k.p_wc))
                u3 = task_computed_torque(k.D, k.h, J_sharp, a_task)
            dq_des = path_joint_velocity(k.J, v_ref)
            if ms2 is not None:
                status = ControllerStatus.JOINT_LEVEL
                # the reference at this tick (compared with the state measured now) and its
                # acceleration over the period
                q_r, dq_r, ddq_r = self.replanner.step(p_ref, R_ref, v_ref, self.dt)
                u1 = joint_computed_torque(k.D, k.h, q, dq, q_r, dq_r, ddq_r, kpq, kvq)
                u = composite_torque(u1, u3, ms2) if u3 is not None else u1
                # (the Coulomb sign keeps following the path-implied velocity: the replanned
                # reference can reverse briefly at a crossing, which would flip ±T_c)
            else:
                u = u3
        elif p.variant == 'task_inverse':
            J_inv = plain_inverse(k.J)
            u = task_computed_torque(k.D, k.h, J_inv, a_task)
            dq_des = J_inv @ v_ref
            cond = condition_number(k.J)
        else:  # servo_scaling
            u, cond, scale = self._servo(q, dq, k, p_d, R_d, v_d, kpq, kvq)
            dq_des = self._servo_dq

        if p.use_friction_compensation:
            dq_f = dq if p.friction_sign_from == 'measured' else dq_des
            u = u + friction_torque(dq, dq_f, self.viscous, self.coulomb,
                                    p.friction_velocity_width_rps)
        tau, sat = clamp_torque(u, self.limits)
        if sat:
            status = ControllerStatus.SATURATED
        self.status = status
        self._fill_state(k, gam, ms1, lambdas, e1, cond, scale, sat, p_d,
                         1.0 if self.replanner.active else 0.0,
                         max(self.m7, self.m8) if ms2 is not None else 0.0)
        return tau

    def _servo(self, q, dq, k, p_d, R_d, v_d, kpq, kvq):
        p = self.params
        if self._servo_q is None:
            self._servo_q = q.copy()
            self._servo_dq = dq.copy()
        qs = self._servo_q
        ps, Rs, Js = self.kin.tool_pose_and_jacobian(qs)
        v_cmd = v_d.copy()
        v_cmd += p.servo_position_gain_per_s * np.concatenate([p_d - ps, rotation_error(R_d, Rs)])
        dq_cmd = np.linalg.pinv(Js, rcond=1e-9) @ v_cmd
        cond = condition_number(Js)
        _, _, Jn = self.kin.tool_pose_and_jacobian(qs + dq_cmd * 0.01)
        scale = servo_velocity_scale(cond, condition_number(Jn), p.servo_lower_condition,
                                     p.servo_hard_stop_condition)
        v = limit_velocity(self._servo_dq, scale * dq_cmd, np.asarray(p.max_joint_vel_rps),
                           np.asarray(p.max_joint_acc_rps2), self.dt)
        ddq = (v - self._servo_dq) / self.dt
        self._servo_q = qs + 0.5 * (self._servo_dq + v) * self.dt
        self._servo_dq = v
        # k.* belong to the measured q (the kinematic pass above used the model's data again).
        u = joint_computed_torque(k.D, k.h, q, dq, self._servo_q, v, ddq, kpq, kvq)
        return u, cond, scale

    def _fill_state(self, k, gam, ms1, lambdas, e1, cond, scale, sat, p_d, replanning,
                    ms2max=0.0):
        gb, gi, gw = float(gam[0]), float(gam[1]), float(gam[2])
        e = e1.tolist()
        lb, li, lw = lambdas.tolist()
        px, py, pz = k.p.tolist()
        pdx, pdy, pdz = p_d.tolist()
        self.state[:25] = (
            float(region(gam, self.params.alphas, self.params.betas)),
            self.m7, self.m8, ms1, ms2max, gb, gi, gw, manipulability_ratio(gam),
            math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]),
            math.sqrt(e[3] * e[3] + e[4] * e[4] + e[5] * e[5]),
            cond, scale, lb, li, lw, replanning, 1.0 if sat else 0.0,
            _CODE_BY_NAME[self.status.name], px, py, pz, pdx, pdy, pdz)

    def region_of(self, q) -> Region:
        return region(singular_conditions(np.asarray(q)), self.params.alphas, self.params.betas)
