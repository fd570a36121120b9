"""The task_inverse baseline alone: u2 of (4.5) with J⁻¹ and the condition number it reports."""
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

from mm_arm_ctrl.arm_state import ArmKinematics
from mm_arm_ctrl.baselines import condition_number
from mm_arm_ctrl.laws import TaskInverseLaw
from mm_arm_ctrl.params import ArmControllerParams

sys.path.insert(0, str(Path(__file__).resolve().parent))
from law_input import Q_OMEGA1_WRIST, law_input  # noqa: E402


def test_realises_the_task_acceleration_and_reports_cond():
    """Through ABA the torque gives ẍ = ẍ^d + K_V e2 + K_P e1 (J̇q̇ cancelled), also in Ω1 where
    it does not damp; q̇^d = J⁻¹ ẋ^d; cond(J) is reported; no state, no joint level."""
    kin = ArmKinematics()
    P = ArmControllerParams(variant='task_inverse')
    law = TaskInverseLaw(P, kin)
    dq = np.array([0.1, 0.0, -0.1, 0.2, 0.0, 0.1])
    v_d, a_d = np.array([0.02, 0.0, 0.0, 0.0, 0.0, 0.1]), np.array([0.0, 0.1, 0.0, 0.0, 0.0, 0.0])
    x = law_input(kin, Q_OMEGA1_WRIST, dq, v_d=v_d, a_d=a_d, offset=[0.0, 0.001, 0.0])
    out = law.update(x)
    ddq = pin.aba(kin.model, kin.data, x.q, x.dq, out.u)
    xdd = x.k.J @ ddq + x.k.dJdq
    expected = a_d + np.asarray(P.kv_task) * (v_d - x.k.twist) + np.asarray(P.kp_task) * out.e1
    np.testing.assert_allclose(xdd, expected, atol=1e-6)
    np.testing.assert_allclose(out.dq_des, np.linalg.solve(x.k.J, v_d), rtol=1e-9)
    assert out.cond == condition_number(x.k.J) and not out.joint_level
