"""The ``task_inverse`` baseline: u2 of (4.5) of §4.1 with the plain inverse J⁻¹ (no damping)."""
from __future__ import annotations

from ..baselines import condition_number, plain_inverse
from ..hybrid_control import task_computed_torque
from .arm_law import ArmLaw, LawInput, LawOutput, task_feedback


class TaskInverseLaw(ArmLaw):
    """Task-level computed torque with J⁻¹ (``variant: task_inverse``); keeps no state. Reports
    cond(J)."""

    variant = 'task_inverse'

    def update(self, x: LawInput) -> LawOutput:
        g = self.gains
        k = x.k
        e1, a_task = task_feedback(k, x.p_d, x.R_d, x.v_d, x.a_d, g.kp_task, g.kv_task)
        J_inv = plain_inverse(k.J)
        u = task_computed_torque(k.D, k.h, J_inv, a_task)
        return LawOutput(u, J_inv @ x.v_d, e1, cond=condition_number(k.J))
