import math

import numpy as np
import pytest

from mm_platform_ctrl.car_model import car_model_rhs
from mm_platform_ctrl.errors import NotHurwitz
from mm_platform_ctrl.paths import PolarPath
from mm_platform_ctrl.polar_tracker import (PolarTracker, PolarTrackerGains,
                                            polar_tracker_law)
from mm_platform_ctrl.reference_projection import AngleUnwrapper

L = 0.3053
G = PolarTrackerGains()


def _run(path, x0, mode, t_end, rate, dt=0.005):
    x, un = np.array(x0, dtype=float), AngleUnwrapper()
    for i in range(int(t_end / dt)):
        psi = un(path.project(x[:2]))
        s = psi if mode == 'non_time' else rate * i * dt
        o = polar_tracker_law(x, s, rate, path, G, L)
        x = x + dt * car_model_rhs(x, o.u1, o.u2, L)
    return x


@pytest.mark.parametrize('mode', ['non_time', 'time_based'])
@pytest.mark.parametrize('path', [PolarPath('circle', 0.5, 0.5), PolarPath('ellipse', 0.6, 0.5),
                                  PolarPath('ellipse', 0.9, 0.4, 0.2, 0.1)])
def test_converges_from_initial_error(mode, path):
    """The corrected (3.28) converges to circles and ellipses from a 0.1 m radial error."""
    c = path.centre
    x0 = (c[0] + path.r(0.0) + 0.1, c[1], math.pi / 2, 0.0)
    x = _run(path, x0, mode, 30.0, 0.2 / path.mean_radius_m)
    assert path.distance(x[:2])[0] < 3e-3


def test_psi_error_decays_at_k1():
    """Along the time-based loop d(e_psi)/dt = -k1 e_psi (3.20)."""
    path = PolarPath('ellipse', 0.6, 0.5)
    x = np.array([0.55, 0.1, 1.9, 0.2])
    s, rate, h = 0.05, 0.36, 1e-6
    o = polar_tracker_law(x, s, rate, path, G, L)
    f = car_model_rhs(x, o.u1, o.u2, L)
    op = polar_tracker_law(x + h * f, s + rate * h, rate, path, G, L)
    om = polar_tracker_law(x - h * f, s - rate * h, rate, path, G, L)
    assert (op.e_psi - om.e_psi) / (2 * h) == pytest.approx(-G.k1 * o.e_psi, rel=1e-4)


def test_gains_must_be_positive():
    """k_i <= 0 is refused."""
    with pytest.raises(NotHurwitz):
        PolarTrackerGains(k2=-0.4)


def test_polar_tracker_interface():
    """PolarTracker: psi unwrapped along the calls, s over the turns from the start, g_2 as the
    steering demand and the law's command with e_x, e_y against the path point at psi = s."""
    path = PolarPath('circle', 0.5, 0.5)
    tr = PolarTracker(path, G, L)
    assert tr.project(0.5, 0.0) == 0.0
    assert tr.project(0.0, 0.5) == pytest.approx(math.pi / 2)
    assert tr.project(-0.5, -1e-3) == pytest.approx(math.pi + 2e-3, abs=1e-6)   # unwrapped
    assert tr.s_range(0.3) == (0.3, 0.3 + 2.0 * math.pi)
    pose = (0.55, 0.05, 1.4)
    o = polar_tracker_law((*pose, 0.0), 0.1, 0.4, path, G, L)
    assert tr.steering_demand(pose, 0.1, 0.4) == o.g2
    v, u2, ch = tr.command((*pose, 0.2), 0.1, 0.4)
    o = polar_tracker_law((*pose, 0.2), 0.1, 0.4, path, G, L)
    pd = path.point(np.array([0.1]))[0]
    assert (v, u2, ch['e_r_m'], ch['e_phi_rad']) == (o.u1, o.u2, o.e_r, o.e_phi)
    assert (ch['e_x_m'], ch['e_y_m']) == (pose[0] - pd[0], pose[1] - pd[1])
