"""The ``dls`` baseline: the seed's "DLS only" of Fig. 4.6 and 4.8.

u3 of (4.12) of §4.3.3 with the variable damping of (4.9)–(4.11) everywhere and m_s2 ≡ 0: the
hybrid's task level without ever switching to joint level. In Ω0 (m_s1 = 0) J^# = J⁻¹ exactly.
"""
from __future__ import annotations

from ..hybrid_control import damped_task_torque, exact_task_torque, path_joint_velocity
from .arm_law import ArmLaw, LawInput, LawOutput, task_feedback


class DlsLaw(ArmLaw):
    """Damped least squares only (``variant: dls``); keeps no state between ticks."""

    variant = 'dls'

    def update(self, x: LawInput) -> LawOutput:
        g = self.gains
        e1, a_task = task_feedback(x.k, x.p_d, x.R_d, x.v_d, x.a_d, g.kp_task, g.kv_task)
        if x.m_s1 == 0.0:
            u, dq_des = exact_task_torque(x.k, a_task, x.v_d)
        else:
            u = damped_task_torque(x.k, a_task, x.lambdas, x.m_s1)
            dq_des = path_joint_velocity(x.k.J, x.v_d)
        return LawOutput(u, dq_des, e1)
