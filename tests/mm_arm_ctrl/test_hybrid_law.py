"""The hybrid law alone: switching in Ω2, the replanner over the measured period, the switch-out
blend, and Ω0 where it is the dls law."""
import sys
from pathlib import Path

import numpy as np
import pytest

from mm_arm_ctrl.arm_state import ArmKinematics
from mm_arm_ctrl.laws import DlsLaw, HybridLaw
from mm_arm_ctrl.laws.hybrid_law import BLEND_END_RATE_TIMES_S, SwitchOutBlend
from mm_arm_ctrl.params import ArmControllerParams

sys.path.insert(0, str(Path(__file__).resolve().parent))
from law_input import Q_OMEGA0, Q_OMEGA1_WRIST, Q_OMEGA2_WRIST, law_input  # noqa: E402

P = ArmControllerParams()


def test_outside_joint_level_it_is_the_dls_law():
    """In Ω0 and Ω1 without switching, the hybrid's torque is the dls law's, bit for bit."""
    kin = ArmKinematics()
    for q in (Q_OMEGA0, Q_OMEGA1_WRIST):
        x = law_input(kin, q, v_d=[0.02, 0, 0, 0, 0, 0], offset=[0.0, 0.001, 0.0])
        h, d = HybridLaw(P, kin).update(x), DlsLaw(P, kin).update(x)
        np.testing.assert_array_equal(h.u, d.u)
        assert not (h.switched or h.joint_level)


@pytest.mark.parametrize('dt', [1e-3, 2.3e-3])
def test_switches_in_at_the_wrist_and_replans_over_the_measured_period(dt):
    """|γ_w| < α_w turns m8 on once (one switch), joint level with m_s2 = 1 on the wrist; the
    replanner starts at the measured state and advances by ½ (q̇ + q̇') dt of the tick's period."""
    kin = ArmKinematics()
    law = HybridLaw(P, kin)
    dq = np.array([0.0, 0.0, 0.0, 0.1, 0.2, 0.0])
    x = law_input(kin, Q_OMEGA2_WRIST, dq, dt=dt, v_d=[0.0, 0.0, 0.05, 0.0, 0.0, 0.0])
    out = law.update(x)
    assert (law.m7, law.m8) == (0.0, 1.0)
    assert out.switched and out.joint_level and out.replanning and out.ms2_max == 1.0
    r = law.replanner
    np.testing.assert_allclose(r.q, x.q + 0.5 * (x.dq + r.dq) * dt, rtol=1e-12, atol=1e-15)
    again = law.update(law_input(kin, Q_OMEGA2_WRIST, dq, t=dt, dt=dt))
    assert not again.switched and again.joint_level


def test_hold_leaves_joint_level():
    """hold() clears m7, m8 and stops the replanner."""
    kin = ArmKinematics()
    law = HybridLaw(P, kin)
    law.update(law_input(kin, Q_OMEGA2_WRIST))
    law.hold()
    assert (law.m7, law.m8) == (0.0, 0.0) and not law.replanner.active


def test_switch_out_starts_the_blend_at_the_measured_offset():
    """Leaving joint level (|γ_w| beyond α_w + δ) is a switch; the task reference then starts at
    the measured pose, so e1 = 0 although the path is 2 mm away."""
    kin = ArmKinematics()
    law = HybridLaw(P, kin)
    law.update(law_input(kin, Q_OMEGA2_WRIST))
    out = law.update(law_input(kin, Q_OMEGA1_WRIST, t=0.001, offset=[0.002, 0.0, 0.0]))
    assert out.switched and not out.joint_level and law.blend.active
    np.testing.assert_allclose(out.e1, 0.0, atol=1e-12)


def test_blend_decays_and_ends():
    """The blend adds e0 at the start, decays, and is dropped once λτ > 8 (the path itself)."""
    b = SwitchOutBlend(8.0)
    e0 = np.array([0.01, 0.0, 0.0, 0.0, 0.0, 0.0])
    b.start(1.0, e0, np.zeros(6))
    p_d, R_d, v_d, a_d = np.zeros(3), np.eye(3), np.zeros(6), np.zeros(6)
    p, _, v, _ = b.apply(1.0, p_d, R_d, v_d, a_d)
    np.testing.assert_allclose(p, e0[:3])
    np.testing.assert_allclose(v, 0.0, atol=1e-15)
    p_late = b.apply(1.0 + 0.5, p_d, R_d, v_d, a_d)[0]
    assert 0.0 < p_late[0] < 0.01
    t_end = 1.0 + BLEND_END_RATE_TIMES_S / 8.0 + 1e-6
    assert b.apply(t_end, p_d, R_d, v_d, a_d)[0] is p_d and not b.active
