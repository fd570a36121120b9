"""The platform's unified mode (mm_platform_ctrl.unified_base): the base rows of u (5.4) of
§5.3.1 realised on a velocity-commanded base by integration, the anti-windup clamp to the
measured velocity, braking without a target, body-frame commands and limits."""
import math

import numpy as np
import pytest

from mm_common.errors import InvalidParameter
from mm_platform_ctrl.unified_base import UNIFIED_CHANNELS, UnifiedBaseController, UnifiedBaseGains

DT = 0.01


def _body(pose, v_world):
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return np.array([c * v_world[0] + s * v_world[1], -s * v_world[0] + c * v_world[1],
                     v_world[2]])


def test_ideal_velocity_base_converges_to_the_target():
    """A base that follows its command exactly reaches a target 1 m and 0.5 rad away (< 1 mm,
    < 1 mrad after 10 s); the command is in base_link (rotated by θ_b)."""
    ctl = UnifiedBaseController(UnifiedBaseGains(kp_per_s2=4.0, kv_per_s=4.0), DT)
    pose, v = np.array([0.0, 0.0, 0.3]), np.zeros(3)
    target = np.array([1.0, -0.5, 0.8])
    for k in range(1000):
        cmd, ch = ctl.tick(k * DT, pose, _body(pose, v), target, np.zeros(3))
        c, s = math.cos(pose[2]), math.sin(pose[2])
        v = np.array([c * cmd[0] - s * cmd[1], s * cmd[0] + c * cmd[1], cmd[2]])
        pose = pose + v * DT
    np.testing.assert_allclose(pose[:2], target[:2], atol=1e-3)
    assert abs(pose[2] - target[2]) < 1e-3
    assert set(ch) == set(UNIFIED_CHANNELS) and ch['has_target'] == 1.0


def test_blocked_base_does_not_wind_up():
    """Measured velocity 0 (blocked) with a far target: v_ref stays within the lead of rest
    (max_velocity_lead_mps) however long; released, the command starts from there."""
    g = UnifiedBaseGains(max_velocity_lead_mps=0.2, max_yaw_rate_lead_radps=0.5)
    ctl = UnifiedBaseController(g, DT)
    for k in range(2000):
        cmd, _ = ctl.tick(k * DT, np.zeros(3), np.zeros(3), np.array([5.0, 0.0, 2.0]), np.zeros(3))
    assert ctl.v_ref[0] == pytest.approx(0.2) and ctl.v_ref[2] == pytest.approx(0.5)
    np.testing.assert_allclose(cmd, [0.2, 0.0, 0.5])


def test_no_target_brakes_to_rest():
    """Without a base target u_b = −K_v ẋ_b: a moving base is commanded towards rest."""
    ctl = UnifiedBaseController(UnifiedBaseGains(kv_per_s=4.0), DT)
    v = np.array([0.5, 0.0, 0.0])
    ctl.v_ref = v.copy()
    cmd, ch = ctl.tick(0.0, np.zeros(3), v)              # first tick: dt = 0
    cmd, ch = ctl.tick(DT, np.zeros(3), v)
    assert ch['u_x'] == pytest.approx(-2.0) and ch['has_target'] == 0.0
    assert cmd[0] == pytest.approx(0.5 - 2.0 * DT)


def test_speed_limits_and_saturation_flag():
    """The body command is clipped to the linear and angular limits; 'saturated' says so."""
    g = UnifiedBaseGains(max_velocity_lead_mps=5.0, max_linear_vel_mps=0.3)
    ctl = UnifiedBaseController(g, DT)
    ctl.v_ref = np.array([2.0, 0.0, 0.0])
    cmd, ch = ctl.tick(0.0, np.zeros(3), np.array([1.0, 0.0, 0.0]), np.array([10.0, 0.0, 0.0]))
    assert cmd[0] == pytest.approx(0.3) and ch['saturated'] == 1.0


@pytest.mark.parametrize('field', ['kp_per_s2', 'max_velocity_lead_mps', 'max_angular_vel_radps'])
def test_gains_are_validated(field):
    """Negative or non-finite gains and limits are refused with the field's name."""
    with pytest.raises(InvalidParameter, match=field):
        UnifiedBaseGains(**{field: -1.0})
    with pytest.raises(InvalidParameter, match=field):
        UnifiedBaseGains(**{field: math.nan})
