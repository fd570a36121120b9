"""Baselines: MoveIt-Servo-style scaling by condition number and the plain inverse."""
import numpy as np
import pytest

from mm_arm_ctrl.baselines import condition_number, plain_inverse, servo_velocity_scale


@pytest.mark.parametrize('now,nxt,expected', [
    (10.0, 11.0, 1.0),           # below the lower threshold
    (17.0, 18.0, 1.0),           # at the threshold: scale 1
    (23.5, 24.0, 0.5),           # halfway to the hard stop, approaching
    (30.0, 31.0, 0.0),           # hard stop
    (40.0, 41.0, 0.0),
    (25.0, 24.0, 1.0),           # moving away: not scaled
    (40.0, 39.0, 1.0),           # moving away from beyond the hard stop is allowed
])
def test_servo_scale_table(now, nxt, expected):
    """Linear from 17 to 30 when approaching (Servo's defaults), stop beyond."""
    assert servo_velocity_scale(now, nxt, 17.0, 30.0) == pytest.approx(expected)


def test_condition_number_and_inverse():
    """cond = σmax/σmin (inf if singular); plain_inverse falls back to pinv when singular."""
    J = np.diag([2.0, 1, 1, 1, 1, 0.5])
    assert condition_number(J) == pytest.approx(4.0)
    assert condition_number(np.diag([1.0, 1, 1, 1, 1, 0])) == np.inf
    np.testing.assert_allclose(plain_inverse(J), np.linalg.inv(J))
    Js = np.diag([1.0, 1, 1, 1, 1, 0])
    np.testing.assert_allclose(plain_inverse(Js), np.linalg.pinv(Js))
