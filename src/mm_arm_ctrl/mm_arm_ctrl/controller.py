"""The arm controller's tick: one command per joint state (ROS-free, used by the node and bench).

:class:`ArmController` does what every variant shares and composes one law object for the rest
(compose, don't inherit): :class:`ArmKinematics` (one Pinocchio pass), the target at the tick's
time, the singular conditions, m_s1 and the damping values, friction compensation, the torque
clamp and the state channels are here; the variant's law (:mod:`mm_arm_ctrl.laws`: hybrid, dls,
task_inverse, servo_scaling) turns them into a torque and owns the state it keeps between ticks.
Holding position (no, stale or invalid target) is the controller's, with every law.
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import eigenpy
import numpy as np
import pinocchio as pin

from mm_common import puma560_params as P
from mm_common.measured_period import MeasuredPeriod

from . import switching
from .arm_state import ArmKinematics, ArmTick
from .damped_inverse import damping_factors, inverse3, svd3
from .hybrid_control import (clamp_torque, friction_torque, joint_computed_torque,
                             path_joint_velocity)
from .laws import ArmLaw, LawInput, LawOutput, make_arm_law
from .params import ArmControllerParams
from .singularity import manipulability_ratio, region, singular_conditions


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

    The laws integrate and differentiate over the measured period, the difference of successive
    joint-state stamps t − t_prev (:class:`~mm_common.measured_period.MeasuredPeriod`: stamps
    rounded to integer ns, so lockstep's 1 ms steps give exactly ``dt``); the first tick and a
    non-positive gap fall back to ``dt``, other gaps are bounded to [0.1, 10] × ``dt``.

    Args:
        params: validated :class:`ArmControllerParams`.
        dt: nominal control period [s].
    """

    def __init__(self, params: ArmControllerParams, dt: float = 1e-3):
        self.params = params
        self.dt = dt
        self.period = MeasuredPeriod(dt)
        self.kin = ArmKinematics(params.tool_offset_m, with_armature=True,
                                 payload_mass_kg=params.payload_mass_kg,
                                 payload_com_m=params.payload_com_m)
        self._tick = ArmTick()
        _prime_decompositions()
        self.limits = P.TORQUE_LIMITS_NM * params.torque_limit_scale
        self.viscous = P.viscous_friction()
        self.coulomb = P.coulomb_friction()
        self.law: ArmLaw = make_arm_law(params, self.kin)
        self._hold_q = None
        self._last_q = None        # last valid q: its gravity torque is the answer to a bad state
        self.state = np.zeros(len(STATE_CHANNELS))
        self.status = ControllerStatus.WAITING
        self.switch_count = 0

    @property
    def m7(self) -> float:
        """m7 of (4.17) of §4.3.3 after the last tick (0 for variants that never switch)."""
        return self.law.m7

    @property
    def m8(self) -> float:
        """m8 of (4.18) of §4.3.3 after the last tick (0 for variants that never switch)."""
        return self.law.m8

    @property
    def kinematics(self) -> ArmTick:
        """The kinematics pass of the last tick with a valid joint state (overwritten by the
        next tick: copy what must be kept)."""
        return self._tick

    def set_params(self, params: ArmControllerParams) -> None:
        """Swap the parameter snapshot (tool offset is read-only). A new variant starts its law
        from rest; the same variant keeps its law's state."""
        self.params = params
        self.limits = P.TORQUE_LIMITS_NM * params.torque_limit_scale
        if params.variant == self.law.variant:
            self.law.set_params(params)
        else:
            self.law = make_arm_law(params, self.kin)

    # ------------------------------------------------------------------ tick
    def tick(self, t: float, q, dq, target: TaskTarget | None, target_fresh: bool = True
             ) -> np.ndarray:
        """Compute the torque command [N m] (6,) for the joint state at sim time t [s].

        ``target`` None means no target yet; ``target_fresh`` False means it is stale.
        Torques are always finite and within the limits. Every call counts for the measured
        period (the state's stamp t is the end of the period the laws advance over).
        """
        dt = self.period.update(t)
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
        return self._track(t, dt, q, dq, k, gam, target)

    def _hold(self, q, dq, k: ArmTick, gam) -> np.ndarray:
        p = self.params
        if self._hold_q is None:
            self._hold_q = q.copy()
        self.law.hold()
        u = joint_computed_torque(k.D, k.h, q, dq, self._hold_q, np.zeros(6), np.zeros(6),
                                  np.asarray(p.kp_joint), np.asarray(p.kv_joint))
        u = self._with_friction(u, dq, np.zeros(6))
        tau, sat = clamp_torque(u, self.limits)
        self._fill_state(k, gam, 0.0, np.zeros(3), np.zeros(6), np.nan, 1.0, sat, k.p, 0.0)
        return tau

    def _track(self, t, dt, q, dq, k: ArmTick, gam, target: TaskTarget) -> np.ndarray:
        p = self.params
        p_d, R_d, v_d, a_d = extrapolate_target(target, t)
        ms1 = switching.m_s1(gam, p.betas)
        lambdas = damping_factors(gam, p.betas, (p.k_b0, p.k_i0, p.k_w0))
        out: LawOutput = self.law.update(
            LawInput(t, dt, q, dq, k, gam, p_d, R_d, v_d, a_d, ms1, lambdas))
        if out.switched:
            self.switch_count += 1
        dq_f = dq if p.friction_sign_from == 'measured' else out.dq_des
        tau, sat = clamp_torque(self._with_friction(out.u, dq, dq_f), self.limits)
        self.status = (ControllerStatus.SATURATED if sat else
                       ControllerStatus.JOINT_LEVEL if out.joint_level else ControllerStatus.OK)
        self._fill_state(k, gam, ms1, lambdas, out.e1, out.cond, out.scale, sat, p_d,
                         1.0 if out.replanning else 0.0, out.ms2_max)
        return tau

    def friction_compensation(self, u: np.ndarray, dq: np.ndarray, dq_sign: np.ndarray
                              ) -> np.ndarray:
        """u plus the nominal friction compensation when it is on (the unified mode's too)."""
        return self._with_friction(u, dq, dq_sign)

    def _with_friction(self, u: np.ndarray, dq: np.ndarray, dq_sign: np.ndarray) -> np.ndarray:
        """u plus the nominal friction compensation when it is on (Coulomb sign from dq_sign)."""
        p = self.params
        if not p.use_friction_compensation:
            return u
        return u + friction_torque(dq, dq_sign, self.viscous, self.coulomb,
                                   p.friction_velocity_width_rps)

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
