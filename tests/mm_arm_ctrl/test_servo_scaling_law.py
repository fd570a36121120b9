"""The servo_scaling baseline alone: its integrated joint reference and the measured period."""
import sys
from pathlib import Path

import numpy as np
import pytest

from mm_arm_ctrl.arm_state import ArmKinematics
from mm_arm_ctrl.laws import ServoScalingLaw
from mm_arm_ctrl.params import ArmControllerParams

sys.path.insert(0, str(Path(__file__).resolve().parent))
from law_input import Q_OMEGA0, law_input  # noqa: E402

P = ArmControllerParams(variant='servo_scaling')


def test_starts_at_the_measured_state():
    """With the path at the measured pose and at rest, the reference stays at q: u = c + g."""
    kin = ArmKinematics()
    law = ServoScalingLaw(P, kin)
    x = law_input(kin, Q_OMEGA0)
    out = law.update(x)
    np.testing.assert_allclose(out.u, x.k.h, atol=1e-9)
    np.testing.assert_allclose(out.dq_des, 0.0, atol=1e-12)
    assert out.scale == 1.0 and out.cond < P.servo_lower_condition


@pytest.mark.parametrize('dt', [1e-3, 2.3e-3])
def test_integrates_over_the_measured_period(dt):
    """One step along a moving path: q_s advances by ½ (q̇_s + q̇_s') dt with the period the tick
    gives, and the new velocity is acceleration-limited by a_max dt."""
    kin = ArmKinematics()
    law = ServoScalingLaw(P, kin)
    x = law_input(kin, Q_OMEGA0, dt=dt, v_d=[0.1, 0.0, 0.0, 0.0, 0.0, 0.0])
    out = law.update(x)
    v = out.dq_des
    q_s, dq_s = law.reference
    np.testing.assert_allclose(q_s, x.q + 0.5 * v * dt, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(dq_s, v)
    assert np.all(np.abs(v) <= np.asarray(P.max_joint_acc_rps2) * dt + 1e-12)
    assert np.abs(v).max() > 0.0


def test_hold_restarts_the_reference():
    """After hold() the next update starts the reference at the newly measured state."""
    kin = ArmKinematics()
    law = ServoScalingLaw(P, kin)
    law.update(law_input(kin, Q_OMEGA0, v_d=[0.1, 0.0, 0.0, 0.0, 0.0, 0.0]))
    law.hold()
    q1 = Q_OMEGA0 + 0.02
    x = law_input(kin, q1)
    out = law.update(x)
    np.testing.assert_allclose(out.u, x.k.h, atol=1e-9)
