"""Joystick teleop of the EE velocity: teleop_twist_joy mapping, dead-man, turbo, timeout, decel."""
import math

import numpy as np
import pytest

from mm_common.errors import InvalidParameter
from mm_coordinator.teleop import (JoyInput, TeleopParams, TeleopTarget, joy_to_velocity,
                                   rate_limit)

PRM = TeleopParams(enable_button=4, enable_turbo_button=5, axis_linear=(1, 0, -1),
                   scale_linear=(0.1, 0.2, 0.3), scale_linear_turbo=(0.3, 0.4, 0.5))
AXES = (0.5, -1.0, 0.0, 0.0)


def _joy(stamp, buttons, axes=AXES):
    return JoyInput(stamp, axes, buttons)


@pytest.mark.parametrize('buttons, v, enabled, turbo', [
    ((0, 0, 0, 0, 0, 0), (0.0, 0.0, 0.0), False, False),          # dead-man released
    ((0, 0, 0, 0, 1, 0), (-0.1, 0.1, 0.0), True, False),          # enable: scale_linear
    ((0, 0, 0, 0, 1, 1), (-0.3, 0.2, 0.0), True, True),           # turbo wins
    ((0, 0, 0, 0, 0, 1), (-0.3, 0.2, 0.0), True, True),           # turbo alone (teleop_twist_joy)
    ((0, 0, 0, 0), (0.0, 0.0, 0.0), False, False),                # buttons missing: released
])
def test_mapping_table(buttons, v, enabled, turbo):
    """axis_linear picks axes (−1: none), scale_linear or scale_linear_turbo, as teleop_twist_joy."""
    out, en, tu = joy_to_velocity(_joy(0.0, buttons), PRM)
    np.testing.assert_allclose(out, v)
    assert (en, tu) == (enabled, turbo)


def test_require_enable_button_false_and_missing_axes():
    """Without require_enable_button the axes move the EE; an axis index beyond the message is 0."""
    prm = TeleopParams(require_enable_button=False, axis_linear=(1, 0, 9))
    v, en, _ = joy_to_velocity(_joy(0.0, ()), prm)
    assert en
    np.testing.assert_allclose(v, [-0.05, 0.025, 0.0])


def test_release_decelerates_with_the_bound_not_a_step():
    """Releasing the dead-man brings the target velocity to rest at max_decel_mps2, position continuous."""
    prm = TeleopParams(enable_button=0, axis_linear=(0, -1, -1), scale_linear=(0.2, 0, 0),
                       max_accel_mps2=0.5, max_decel_mps2=0.25)
    tgt = TeleopTarget(prm, np.zeros(3), 0.0)
    dt = 0.01
    vs = []
    for k in range(1, 301):
        pressed = 1 if k <= 100 else 0
        _, v, a = tgt.update(k * dt, JoyInput(k * dt, (1.0,), (pressed,)))
        vs.append(v[0])
        assert np.linalg.norm(a) <= (0.5 if pressed else 0.25) + 1e-9
    vs = np.array(vs)
    assert vs[99] == pytest.approx(0.2)                  # reached 0.2 m/s after 0.4 s at 0.5 m/s^2
    # the release read at a tick plans the coming period: one bounded step per period after it
    assert vs[100] == pytest.approx(0.2)
    assert vs[101] == pytest.approx(0.2 - 0.25 * dt)
    assert np.all(np.diff(vs[100:]) <= 1e-12)
    assert vs[101 + 80] == pytest.approx(0.0, abs=1e-12)  # 0.2 / 0.25 = 0.8 s to rest
    # distance: accel 0.04 m + cruise 0.12 m + decel 0.08 m (trapezoidal integration is exact here)
    assert tgt.position[0] == pytest.approx(0.04 + 0.2 * 0.6 + 0.08, abs=1e-9)


def test_stale_joy_counts_as_release():
    """A joy message older than joy_timeout_s stops the target (bounded), as a released dead-man."""
    prm = TeleopParams(enable_button=0, axis_linear=(0, -1, -1), scale_linear=(0.1, 0, 0),
                       joy_timeout_s=0.2, max_accel_mps2=10.0, max_decel_mps2=1.0)
    tgt = TeleopTarget(prm, np.zeros(3), 0.0)
    joy = JoyInput(0.0, (1.0,), (1,))
    for t in (0.01, 0.02, 0.03):                          # the first tick plans, then 0.1 m/s
        tgt.update(t, joy)
    assert tgt.velocity[0] == pytest.approx(0.1) and not tgt.stale
    tgt.update(0.2, joy)                                  # age 0.2 s: still fresh
    assert tgt.velocity[0] == pytest.approx(0.1) and not tgt.stale
    tgt.update(0.21, joy)                                 # age 0.21 s: stale, braking planned
    assert tgt.stale and tgt.acceleration[0] == pytest.approx(-1.0)
    tgt.update(0.22, None)
    assert tgt.velocity[0] == pytest.approx(0.1 - 1.0 * 0.01)
    tgt.update(0.5, None)
    assert tgt.velocity[0] == 0.0


def test_base_frame_rotates_by_the_base_yaw_and_ticks_are_deterministic():
    """frame = base: the velocity is rotated to the world by θ_b; the same stamps give the same target."""
    prm = TeleopParams(enable_button=0, axis_linear=(0, -1, -1), scale_linear=(0.1, 0, 0),
                       frame='base', max_accel_mps2=50.0)
    runs = []
    for _ in range(2):
        tgt = TeleopTarget(prm, np.zeros(3), 0.0)
        for k in range(1, 11):
            tgt.update(k * 0.01, JoyInput(k * 0.01, (1.0,), (1,)), base_yaw_rad=math.pi / 2)
        runs.append(tgt.position.copy())
        np.testing.assert_allclose(tgt.velocity, [0.0, 0.1, 0.0], atol=1e-12)
    np.testing.assert_array_equal(runs[0], runs[1])
    tgt.update(0.05, JoyInput(0.05, (1.0,), (1,)))       # an older stamp does not move the target
    np.testing.assert_array_equal(tgt.position, runs[1])


def test_rate_limit_keeps_direction():
    """The step toward the target is along (target − v), at most a · dt long."""
    v = rate_limit(np.zeros(3), np.array([3.0, 4.0, 0.0]), 0.1, 10.0, 1.0)
    np.testing.assert_allclose(v, [0.6, 0.8, 0.0])


def test_params_and_ros_names():
    """teleop_twist_joy names (axis_linear.x, scale_linear_turbo.z) map to the fields; bad values raise."""
    prm = TeleopParams.from_ros_names({'axis_linear.x': 3, 'scale_linear_turbo.z': 0.7,
                                       'enable_button': 2, 'require_enable_button': True})
    assert prm.axis_linear == (3, 0, 4) and prm.scale_linear_turbo[2] == 0.7 and prm.enable_button == 2
    with pytest.raises(InvalidParameter):
        TeleopParams.from_ros_names({'axis_angular.yaw': 2})
    with pytest.raises(InvalidParameter):
        TeleopParams(frame='map')
    with pytest.raises(InvalidParameter):
        TeleopParams(scale_linear=(0.1, 0.1))
    with pytest.raises(InvalidParameter):
        TeleopParams(max_decel_mps2=0.0)


def test_feed_forward_extrapolation_reaches_the_next_sample_and_stops_at_rest():
    """ẍ_d is the coming period's acceleration: extrapolating a sample at constant acceleration
    over the period gives the next sample's position and velocity, also across a release, and
    never reverses the velocity at the stop."""
    prm = TeleopParams(enable_button=0, axis_linear=(0, -1, -1), scale_linear=(0.25, 0, 0),
                       max_accel_mps2=2.0, max_decel_mps2=4.0)
    tgt = TeleopTarget(prm, np.zeros(3), 0.0)
    h = 0.01
    samples = [tgt.update(k * h, JoyInput(k * h, (1.0,), (1 if k < 50 else 0,)))
               for k in range(1, 80)]
    for (p0, v0, a0), (p1, v1, _) in zip(samples[1:-1], samples[2:]):
        np.testing.assert_allclose(p0 + v0 * h + 0.5 * a0 * h * h, p1, atol=1e-12)
        np.testing.assert_allclose(v0 + a0 * h, v1, atol=1e-12)
        for tau in np.linspace(0.0, h, 5):
            assert (v0 + a0 * tau)[0] >= -1e-12
    assert samples[-1][1][0] == 0.0 and samples[-1][2][0] == 0.0
