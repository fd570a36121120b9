"""The arm laws' interface: the registry of variants, the shared task feedback of (4.12)."""
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest

from mm_arm_ctrl.arm_state import ArmKinematics
from mm_arm_ctrl.errors import InvalidArmParameter
from mm_arm_ctrl.laws import ARM_LAWS, ArmLaw, make_arm_law
from mm_arm_ctrl.laws.arm_law import task_error, task_feedback
from mm_arm_ctrl.params import VARIANTS, ArmControllerParams

sys.path.insert(0, str(Path(__file__).resolve().parent))
from law_input import Q_OMEGA0  # noqa: E402


def test_one_law_per_variant():
    """Every variant parameter value has exactly one law class, named by its ``variant``."""
    assert set(ARM_LAWS) == set(VARIANTS)
    kin = ArmKinematics()
    for v in VARIANTS:
        law = make_arm_law(ArmControllerParams(variant=v), kin)
        assert isinstance(law, ArmLaw) and law.variant == v and type(law) is ARM_LAWS[v]
        assert (law.m7, law.m8) == (0.0, 0.0)


def test_unknown_variant_is_a_typed_error():
    """A variant no law implements raises InvalidArmParameter naming the known ones."""
    with pytest.raises(InvalidArmParameter, match='hybrid'):
        make_arm_law(SimpleNamespace(variant='unified'), ArmKinematics())


def test_task_feedback_hand_case():
    """e1 = (p^r − p, log(R^r Rᵀ)); the bracket of (4.12) is ẍ^r − J̇q̇ + K_V (ẋ^r − Jq̇) + K_P e1."""
    kin = ArmKinematics()
    dq = np.array([0.1, -0.2, 0.1, 0.3, 0.0, 0.2])
    k = kin.compute(Q_OMEGA0, dq)
    w = np.array([0.0, 0.01, -0.02])
    p_r, R_r = k.p + [0.001, 0.0, -0.002], pin.exp3(w) @ k.R
    v_r, a_r = np.full(6, 0.05), np.arange(6.0) * 0.1
    kp, kv = np.full(6, 100.0), np.full(6, 20.0)
    e1, a = task_feedback(k, p_r, R_r, v_r, a_r, kp, kv)
    np.testing.assert_allclose(e1, np.concatenate([[0.001, 0.0, -0.002], w]), atol=1e-12)
    np.testing.assert_allclose(a, a_r - k.dJdq + kv * (v_r - k.twist) + kp * e1)
    np.testing.assert_array_equal(task_error(k, p_r, R_r), e1)
