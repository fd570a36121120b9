import math

import numpy as np
import pytest

from mm_platform_ctrl.paths import SinePath
from mm_platform_ctrl.params import PlatformControllerParams
from mm_platform_ctrl.platform_controller import PlatformController, TickStatus



def unicycle_step(pose, v, w, dt):
    x, y, th = pose
    if abs(w) > 1e-9:
        return np.array([x + v / w * (math.sin(th + w * dt) - math.sin(th)),
                         y - v / w * (math.cos(th + w * dt) - math.cos(th)), th + w * dt])
    return np.array([x + v * dt * math.cos(th), y + v * dt * math.sin(th), th])


def _run_blocked(variant, t_block=(10.0, 20.0), t_end=35.0, dt=0.01):
    """Ideal plant that cannot move while blocked; returns t, s, v_cmd, pose history."""
    c = PlatformController(PlatformControllerParams(variant=variant, use_laser_speed_law=False,
                                                    path_x_end_m=20.0))
    pose = np.array([0.0, 0.0, math.atan(1.0)])
    out = []
    for i in range(int(t_end / dt)):
        t = i * dt
        r = c.tick(t, pose)
        out.append((t, r.channels['s'], r.v_mps, r.channels['cross_track_m']))
        if not (t_block[0] <= t < t_block[1]):
            pose = unicycle_step(pose, r.v_mps, r.omega_radps, dt)
    return np.array(out)


def test_non_time_reference_freezes_when_blocked_and_does_not_sprint():
    """Non-time: s constant while blocked; afterwards v_cmd stays at its pre-block level."""
    h = _run_blocked('non_time')
    t, s, v = h[:, 0], h[:, 1], h[:, 2]
    blk = (t >= 10.0) & (t < 20.0)
    assert np.ptp(s[blk]) < 1e-9
    nominal = 0.2 * SinePath().tangent_speed_factor(s)      # v0 sqrt(1 + y'(s)^2)
    ratio = np.abs(v) / nominal
    pre = np.median(ratio[(t > 3.0) & (t < 10.0)])
    assert np.max(ratio[t >= 20.0]) <= 1.05 * pre


def test_time_based_reference_runs_on_and_sprints():
    """Time-based: s keeps growing while blocked and the command after release exceeds 2 v0."""
    h = _run_blocked('time_based')
    t, s, v = h[:, 0], h[:, 1], h[:, 2]
    blk = (t >= 10.0) & (t < 20.0)
    assert np.ptp(s[blk]) > 1.9                  # 10 s at 0.2 m/s
    assert np.max(np.abs(v[t >= 20.0])) >= 2.0 * 0.2


def test_obstacle_freezes_s():
    """A laser distance below the stop distance freezes s and commands zero speed."""
    c = PlatformController(PlatformControllerParams(path_type='circle'))
    pose = np.array([0.5, 0.0, math.pi / 2])
    for i in range(300):
        r = c.tick(i * 0.01, pose, 0.05)
        pose = unicycle_step(pose, r.v_mps, r.omega_radps, 0.01)
    assert r.status is TickStatus.FROZEN and r.v_mps == 0.0


@pytest.mark.parametrize('variant', ['non_time', 'time_based', 'pure_pursuit'])
def test_completes_circle(variant):
    """Every variant completes one turn of the r = 0.5 m circle and then holds still."""
    c = PlatformController(PlatformControllerParams(path_type='circle', variant=variant))
    pose = np.array([0.5, 0.0, math.pi / 2])
    for i in range(2200):
        r = c.tick(i * 0.01, pose)
        pose = unicycle_step(pose, r.v_mps, r.omega_radps, 0.01)
    assert r.status is TickStatus.COMPLETE and r.v_mps == 0.0


def test_laws_integrate_over_the_measured_period():
    """Time-based s advances by v0 dt with dt = t - t_prev of the pose stamps (jittered), not
    the nominal 10 ms; the first tick integrates nothing (s = s_0), a repeated stamp counts as
    the nominal period and a long gap is bounded to 10 x nominal."""
    c = PlatformController(PlatformControllerParams(variant='time_based',
                                                    use_laser_speed_law=False,
                                                    path_x_end_m=20.0))
    pose = np.array([0.0, 0.0, math.atan(1.0)])
    stamps = [0.0, 0.01, 0.023, 0.031, 0.031, 0.041, 5.0]
    expected_dt = [0.0, 0.01, 0.013, 0.008, 0.01, 0.01, 0.1]
    s = [c.tick(t, pose).channels['s'] for t in stamps]
    assert s[0] == 0.0
    np.testing.assert_allclose(np.diff(s), 0.2 * np.array(expected_dt[1:]), rtol=1e-12)


def test_lockstep_period_is_exact():
    """Stamps at multiples of 10 ms give the law exactly 0.01 s each tick."""
    c = PlatformController(PlatformControllerParams(variant='time_based',
                                                    use_laser_speed_law=False))
    periods = []
    law_reference = c.law.reference
    c.law.reference = lambda t, dt, *a: (periods.append(dt), law_reference(t, dt, *a))[1]
    for i in range(500):
        c.tick(i * 0.01, (0.0, 0.0, 0.0))
    assert periods[0] == 0.0 and set(periods[1:]) == {0.01}
