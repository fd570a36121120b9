"""ArmControllerParams: §4.5 defaults and the cross-parameter checks."""
import pytest

from mm_arm_ctrl.errors import InvalidArmParameter
from mm_arm_ctrl.params import ArmControllerParams


def test_defaults_are_section_4_5():
    """Thresholds, damping and gains of §4.5 (K_Pq's sixth value 1100, docs/errata.md#kpq)."""
    p = ArmControllerParams()
    assert p.alphas == (0.08, 0.08, 0.03) and p.betas == (0.25, 0.15, 0.15) and p.delta == 0.04
    assert (p.k_b0, p.k_i0, p.k_w0) == (1.0, 0.2, 0.2) and (p.w1, p.w2) == (1.0, 1.0)
    assert p.kp_task == (4800.0, 6000.0, 4800.0, 200.0, 200.0, 280.0)
    assert p.kv_task == (80.0, 88.1, 88.2, 22.0, 24.0, 25.6)
    assert p.kp_joint == (2400.0, 2400.0, 2400.0, 1100.0, 1100.0, 1100.0)
    assert p.kv_joint == (50.2, 50.5, 50.1, 36.0, 36.0, 36.0)
    assert p.variant == 'hybrid'


@pytest.mark.parametrize('kw,msg', [
    (dict(variant='pid'), 'variant'),
    (dict(alpha_i_m=0.2), 'alpha_i_m'),              # alpha >= beta
    (dict(alpha_w=0.13), 'dwell band'),             # alpha + delta > beta
    (dict(delta=0.0), 'delta'),
    (dict(kp_task=(1.0, 2.0)), '6 values'),
    (dict(kv_joint=(1.0, 1, 1, 1, 1, -1)), 'positive'),
    (dict(servo_lower_condition=40.0), 'servo'),
    (dict(friction_sign_from='both'), 'friction_sign_from'),
])
def test_invalid_parameters_are_refused(kw, msg):
    """Each bad value raises InvalidArmParameter naming what would be valid."""
    with pytest.raises(InvalidArmParameter, match=msg):
        ArmControllerParams(**kw)
