"""laws/force_push.py: the force law (6.2) with the erratum, its sign and frame, and the limits."""
import math

import numpy as np
import pytest

from mm_common.errors import InvalidParameter
from mm_platform_ctrl.laws.force_push import (FORCE_CHANNELS, ForcePushController,
                                              ForcePushGains, force_law)


def _target(fd, f, yaw=math.pi / 2, a=(0.0, 0.0)):
    return {'force_desired': fd, 'force_measured': f, 'accel_ff': a, 'yaw': yaw,
            'yaw_rate': 0.0}


def test_force_law_is_the_corrected_6_2():
    """u_f = x_f^d'' + k_fp (f^d - f) + k_fi int(f^d - f): hand-computed case."""
    u = force_law((0.1, -0.2), (30.0, 0.0), (20.0, 5.0), (2.0, -1.0), 0.01, 0.05)
    assert u == pytest.approx([0.1 + 0.1 + 0.1, -0.2 - 0.05 - 0.05])


def test_force_error_accelerates_the_base_along_it_in_odom():
    """A held, static cart pushed with less force than desired along +y (odom): the base's
    command grows along +y in odom whatever the base yaw (body frame = R^T odom)."""
    for yaw in (0.0, math.pi / 2, 2.0):
        c = ForcePushController(ForcePushGains(max_integrated_error_n=100.0))
        pose = (0.0, 0.0, yaw)
        for k in range(20):
            cmd, ch = c.tick(0.01 * k, pose, (0.0, 0.0, 0.0), _target((0.0, 30.0), (0.0, 10.0), yaw))
        v_odom = np.array([[math.cos(yaw), -math.sin(yaw)],
                           [math.sin(yaw), math.cos(yaw)]]) @ cmd[:2]
        assert v_odom[1] > 0.05 and abs(v_odom[0]) < 1e-9
        assert set(ch) == set(FORCE_CHANNELS)


def test_an_impact_spike_winds_the_integral_up_by_the_clipped_error_only():
    """A 200 N spike for 50 ms (a cart hitting an obstacle) adds at most max_integrated_error_n x
    50 ms to the force integral."""
    g = ForcePushGains()
    c = ForcePushController(g)
    for k in range(6):
        cmd, ch = c.tick(0.01 * k, (0, 0, 0), (0, 0, 0), _target((10.0, 0.0), (210.0, 0.0), 0.0))
    assert ch['ief_x_ns'] == pytest.approx(-g.max_integrated_error_n * 0.05)


def test_velocity_reference_stays_near_the_measured_velocity():
    """Anti-windup: a blocked base (measured velocity zero) keeps v_ref within the lead."""
    g = ForcePushGains(max_velocity_lead_mps=0.05)
    c = ForcePushController(g)
    for k in range(200):
        cmd, ch = c.tick(0.01 * k, (0, 0, 0), (0, 0, 0), _target((100.0, 0.0), (0.0, 0.0), 0.0))
    assert abs(ch['vref_x']) <= 0.05 + 1e-12
    assert abs(ch['ief_x_ns']) <= g.max_force_integral_ns + 1e-12


def test_no_target_brakes_and_yaw_tracks_the_target():
    """No target: zero linear command; a yaw error gives a yaw rate toward the target."""
    c = ForcePushController()
    cmd, ch = c.tick(0.0, (0, 0, 0), (0.2, 0.0, 0.0), None)
    assert cmd[:2] == pytest.approx([0.0, 0.0]) and ch['has_target'] == 0.0
    cmd, _ = c.tick(0.01, (0, 0, 0), (0, 0, 0), _target((0, 0), (0, 0), 0.1))
    assert cmd[2] == pytest.approx(ForcePushGains().yaw_kp_per_s * 0.1)


def test_bad_gain_refused():
    """Negative or non-finite gains raise InvalidParameter."""
    with pytest.raises(InvalidParameter, match='force_kp'):
        ForcePushGains(force_kp_mps2_per_n=-1.0)


def test_velocity_damping_stops_a_base_moving_back_at_k_v():
    """With the force error zero and a zero velocity target (a held cart), a base moving back at
    0.05 m/s is brought to rest by k_v alone: v_ref decays as exp(-k_v t); without a velocity
    target (or k_v = 0) it keeps its velocity."""
    g = ForcePushGains(velocity_damping_per_s=4.0)
    out = {}
    for name, vt in (('damped', (0.0, 0.0)), ('none', None)):
        c = ForcePushController(g, period_s=0.01)
        v = np.array([0.0, -0.05])
        tgt = {'force_desired': (0.0, 0.0), 'force_measured': (0.0, 0.0), 'accel_ff': (0.0, 0.0),
               'yaw': 0.0, 'yaw_rate': 0.0, 'velocity_target': vt}
        for k in range(51):
            cmd, _ = c.tick(k * 0.01, (0.0, 0.0, 0.0), (v[0], v[1], 0.0), tgt)
            v = cmd[:2]                        # the base follows its command
        out[name] = v[1]
    assert out['damped'] == pytest.approx(-0.05 * (1.0 - 0.04) ** 50, rel=1e-6)
    assert abs(out['damped']) < 0.01
    assert out['none'] == pytest.approx(-0.05)
