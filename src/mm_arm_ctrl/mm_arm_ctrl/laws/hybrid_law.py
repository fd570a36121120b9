"""The singularity-free hybrid law of Ch. 4: task level u3 with switching to joint level u1.

Per tick, (4.17)–(4.18) of §4.3.3 update m7, m8 from their previous values; m_s2 (4.19) blends
the joint-level u1 (4.2) of §4.1, which tracks the joint-space replanner's reference (§4.3.3 "Path
planning for switching"), into the task-level u3 (4.12) with the damped inverse (4.11). In Ω0
(m_s1 = 0, no joint level) J^# = J⁻¹ exactly.

Velocity continuity at each switch (§4.3.3): the replanner starts at the measured joint state,
and the task reference restarts at the measured pose and twist ẋ = J q̇ and merges into the path
along a critically damped offset (:class:`SwitchOutBlend`), so neither law is asked to remove
the error of the other at once.
"""
from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from .. import switching
from ..arm_state import ArmKinematics, rotation_error
from ..hybrid_control import (composite_torque, damped_task_torque, exact_task_torque,
                              joint_computed_torque, path_joint_velocity)
from ..joint_replanner import JointReplanner
from ..params import ArmControllerParams
from .arm_law import ArmLaw, LawInput, LawOutput, task_feedback

#: the blend is dropped once λτ exceeds this (e^{-8} (1 + 8) ≈ 3 × 10⁻³ of the initial offset)
BLEND_END_RATE_TIMES_S = 8.0


def blend_offset(e0: np.ndarray, de0: np.ndarray, rate: float, tau: float
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Critically damped decay o(τ) = (e0 + (ė0 + λ e0) τ) e^{−λτ} and its two derivatives.

    Used after each switch so that the task reference starts at the measured pose and twist
    (ẋ = J q̇, §4.3.3) and converges to the path. Shapes (6,).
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


class SwitchOutBlend:
    """The task reference's offset from the path after a switch, decaying at ``rate_per_s``.

    :meth:`start` at the switch with the measured offset e0 = (p − p^d, log(R R^dᵀ)) and its
    rate ė0 = J q̇ − ẋ^d; :meth:`apply` adds o(t − t0) and its derivatives to the path.
    """

    def __init__(self, rate_per_s: float):
        self.rate_per_s = rate_per_s
        self._start: tuple[float, np.ndarray, np.ndarray] | None = None

    @property
    def active(self) -> bool:
        return self._start is not None

    def start(self, t: float, e0: np.ndarray, de0: np.ndarray) -> None:
        self._start = (t, e0, de0)

    def apply(self, t: float, p_d: np.ndarray, R_d: np.ndarray, v_d: np.ndarray,
              a_d: np.ndarray):
        """(p^r, R^r, ẋ^r, ẍ^r): the path plus the offset at t [s] (the path itself when none)."""
        if self._start is None:
            return p_d, R_d, v_d, a_d
        t0, e0, de0 = self._start
        tau = t - t0
        if tau * self.rate_per_s > BLEND_END_RATE_TIMES_S:
            self._start = None
            return p_d, R_d, v_d, a_d
        o, do, ddo = blend_offset(e0, de0, self.rate_per_s, tau)
        return p_d + o[:3], pin.exp3(o[3:]) @ R_d, v_d + do, a_d + ddo


class HybridLaw(ArmLaw):
    """The hybrid of Ch. 4 (``variant: hybrid``): owns m7(t⁻), m8(t⁻), the replanner and the
    switch-out blend."""

    variant = 'hybrid'

    def __init__(self, params: ArmControllerParams, kin: ArmKinematics):
        self.replanner = JointReplanner(kin, params.w1, params.w2, params.max_joint_vel_rps,
                                        params.max_joint_acc_rps2,
                                        params.replan_residual_gain_per_s,
                                        params.replan_task_scale, params.replan_step_about)
        self.blend = SwitchOutBlend(params.switch_out_blend_rate_per_s)
        self.m7 = 0.0
        self.m8 = 0.0
        super().__init__(params, kin)

    def set_params(self, params: ArmControllerParams) -> None:
        super().set_params(params)
        r = self.replanner
        r.w1, r.w2 = params.w1, params.w2
        r.v_max = np.asarray(params.max_joint_vel_rps)
        r.a_max = np.asarray(params.max_joint_acc_rps2)
        r.residual_gain_per_s = params.replan_residual_gain_per_s
        r.task_scale = params.replan_task_scale
        r.step_about = params.replan_step_about
        self.blend.rate_per_s = params.switch_out_blend_rate_per_s

    def hold(self) -> None:
        self.replanner.stop()
        self.m7 = self.m8 = 0.0

    def update(self, x: LawInput) -> LawOutput:
        ms2, switched = self._switch(x)
        p_ref, R_ref, v_ref, a_ref = self.blend.apply(x.t, x.p_d, x.R_d, x.v_d, x.a_d)
        g = self.gains
        e1, a_task = task_feedback(x.k, p_ref, R_ref, v_ref, a_ref, g.kp_task, g.kv_task)
        if x.m_s1 == 0.0 and ms2 is None:
            u, dq_des = exact_task_torque(x.k, a_task, v_ref)
            return LawOutput(u, dq_des, e1, switched=switched)
        # at m7 = 1, m_s2 = I and (4.19) is u1 alone: u3 is not needed
        u3 = damped_task_torque(x.k, a_task, x.lambdas, x.m_s1) if self.m7 == 0.0 else None
        dq_des = path_joint_velocity(x.k.J, v_ref)
        if ms2 is None:
            return LawOutput(u3, dq_des, e1, switched=switched)
        # the reference at this tick (compared with the state measured now) and its
        # acceleration over the period; the Coulomb sign keeps following the path-implied
        # velocity (the replanned reference can reverse briefly at a crossing)
        q_r, dq_r, ddq_r = self.replanner.step(p_ref, R_ref, v_ref, x.dt)
        u1 = joint_computed_torque(x.k.D, x.k.h, x.q, x.dq, q_r, dq_r, ddq_r, g.kp_joint,
                                   g.kv_joint)
        u = composite_torque(u1, u3, ms2) if u3 is not None else u1
        return LawOutput(u, dq_des, e1, joint_level=True, switched=switched, replanning=True,
                         ms2_max=max(self.m7, self.m8))

    def _switch(self, x: LawInput) -> tuple[np.ndarray | None, bool]:
        """m7, m8 from their previous values, (4.17)–(4.18) of §4.3.3; on a switch, restart the
        replanner and the blend at the measured state. Returns (diag m_s2 or None, switched)."""
        p = self.params
        was_joint = self.m7 > 0.0 or self.m8 > 0.0
        self.m7, self.m8 = switching.step_switching((self.m7, self.m8), x.gammas, p.alphas,
                                                    p.delta)
        now_joint = self.m7 > 0.0 or self.m8 > 0.0
        ms2 = switching.m_s2_diag(self.m7, self.m8) if now_joint else None
        if now_joint == was_joint:
            return ms2, False
        if now_joint:
            self.replanner.start(x.q, x.dq)
        else:
            self.replanner.stop()
        k = x.k
        e0 = np.concatenate([k.p - x.p_d, rotation_error(k.R, x.R_d)])
        self.blend.start(x.t, e0, k.twist - x.v_d)
        return ms2, True
