"""The dls baseline alone: J⁻¹ in Ω0, the damped u3 of (4.11)–(4.12) in Ω1 ∪ Ω2, never joint level."""
import sys
from pathlib import Path

import numpy as np

from mm_arm_ctrl.arm_state import ArmKinematics
from mm_arm_ctrl.laws import DlsLaw, TaskInverseLaw
from mm_arm_ctrl.params import ArmControllerParams

sys.path.insert(0, str(Path(__file__).resolve().parent))
from law_input import Q_OMEGA0, Q_OMEGA2_WRIST, law_input  # noqa: E402

P = ArmControllerParams(variant='dls')


def test_omega0_is_the_exact_inverse():
    """In Ω0 (m_s1 = 0) u = D J⁻¹ (bracket of (4.12)) + h and q̇^d = J⁻¹ ẋ^d."""
    kin = ArmKinematics()
    law = DlsLaw(P, kin)
    v_d = np.array([0.05, 0.0, -0.02, 0.0, 0.1, 0.0])
    x = law_input(kin, Q_OMEGA0, v_d=v_d, offset=[0.001, 0.0, 0.0])
    assert x.m_s1 == 0.0
    out = law.update(x)
    a = np.asarray(P.kp_task) * out.e1 + np.asarray(P.kv_task) * (v_d - x.k.twist) - x.k.dJdq
    np.testing.assert_allclose(out.u, x.k.D @ np.linalg.solve(x.k.J, a) + x.k.h, rtol=1e-9)
    np.testing.assert_allclose(out.dq_des, np.linalg.solve(x.k.J, v_d), rtol=1e-9)


def test_never_switches_and_damps_at_the_singularity():
    """At |γ_w| = 0.01 < α_w (Ω2) the law keeps m7 = m8 = 0 and no joint level, and its torque
    beyond c + g is a third smaller than the plain inverse's for the same 1 mm error."""
    kin = ArmKinematics()
    law = DlsLaw(P, kin)
    plain = TaskInverseLaw(ArmControllerParams(variant='task_inverse'), kin)
    for _ in range(3):
        x = law_input(kin, Q_OMEGA2_WRIST, offset=[0.0, 0.0, 0.001])
        out = law.update(x)
        assert not (out.joint_level or out.switched or out.replanning)
        assert (law.m7, law.m8, out.ms2_max) == (0.0, 0.0, 0.0)
        u_plain = plain.update(x).u
        assert np.linalg.norm(out.u - x.k.h) < 0.7 * np.linalg.norm(u_plain - x.k.h)
