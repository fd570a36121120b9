import math

import numpy as np
import pytest

from mm_platform_ctrl.paths import PolarPath, SinePath
from mm_platform_ctrl.reference_projection import (AngleUnwrapper, project_orthogonal,
                                                   to_non_time, virtual_time)
from mm_platform_ctrl.speed_law import LinearSpeedLaw

A = np.array([[-2.0, -2.0], [2.0, 1.0]])     # (2.6)
B = np.array([1.0, -1.0])


def _simulate(feedback, x0, t_end=8.0, dt=1e-3):
    x = np.array(x0, dtype=float)
    for i in range(int(t_end / dt)):
        t = i * dt
        k1 = A @ x + B * feedback(x, t)
        xm = x + 0.5 * dt * k1
        x = x + dt * (A @ xm + B * feedback(xm, t + 0.5 * dt))
    return x


@pytest.mark.parametrize('sine', [SinePath(1.0, 1.0), SinePath(0.4, 2.5, 0.3, -1.0, 5.0)])
def test_sine_projection_inverts_reference(sine):
    """gamma(x_d(s)) = s for the s = x projection (2.2)."""
    for s in np.linspace(sine.s_start, sine.s_end, 37):
        assert sine.project(sine.point(s)) == pytest.approx(s, abs=1e-12)


@pytest.mark.parametrize('path', [PolarPath('circle', 0.5, 0.5), PolarPath('ellipse', 0.6, 0.5),
                                  PolarPath('ellipse', 1.2, 0.4, 0.3, -0.2)])
def test_polar_projection_inverts_reference(path):
    """gamma(x_d(psi)) = psi (unwrapped) for the polar projection psi = atan2(y, x) (2.2)."""
    un = AngleUnwrapper()
    for s in np.linspace(-0.5, 4.0 * math.pi, 200):
        assert un(path.project(path.point(s))) == pytest.approx(s, abs=1e-9)


def test_orthogonal_projection_inverts_reference():
    """gamma(x_d(s)) = s for the orthogonal projection on the sine."""
    sine = SinePath(1.0, 1.0)
    for s in (0.1, 1.0, 2.3, 4.0):
        assert project_orthogonal(sine.point(s), sine.point, 0.0, 8.0) == pytest.approx(s, abs=1e-6)


def test_linear_example_first_feedback_loses_stability():
    """(2.8) u = 2t - 1 tracks x_d(t) in time, but u(x, T(x)) with T = x_1 makes x2 + 1 grow (2.10)."""
    def u(x, t):
        return 2.0 * t - 1.0
    law = LinearSpeedLaw(1.0)
    xt = _simulate(u, [0.5, -0.5], t_end=16.0)
    assert abs(xt[0] - 16.0) < 1e-2 and abs(xt[1] + 1.0) < 1e-2          # time-based: e' = A e (2.9)
    u_nt = to_non_time(u, lambda x: x[0], law.inverse)
    xn = _simulate(lambda x, t: u_nt(x), [0.5, -0.9])
    assert abs(xn[1] + 1.0) > 100.0 * 0.1                                # (2.10): grows like e^t


def test_linear_example_second_feedback_stays_stable():
    """u = 2t - 1 + 3/2 (x1 - t) + 3/2 (x2 + 1) converts into the stable (2.11)."""
    def u(x, t):
        return 2.0 * t - 1.0 + 1.5 * (x[0] - t) + 1.5 * (x[1] + 1.0)
    law = LinearSpeedLaw(1.0)
    xt = _simulate(u, [0.5, -0.5], t_end=16.0)
    assert abs(xt[0] - 16.0) < 1e-2 and abs(xt[1] + 1.0) < 1e-2
    u_nt = to_non_time(u, lambda x: x[0], law.inverse)
    xn = _simulate(lambda x, t: u_nt(x), [0.5, 0.5], t_end=20.0)
    assert abs(xn[1] + 1.0) < 1e-3
    x = np.array([0.3, 0.7])     # (2.11) is exactly the closed loop
    rhs = A @ x + B * u_nt(x)
    assert rhs == pytest.approx([-0.5 * x[1] + 0.5, -0.5 * (x[1] + 1.0)])


def test_virtual_time_inverts_speed_law():
    """T(x_d(v(t))) = t for s = s0 + v0 t (2.3)."""
    law = LinearSpeedLaw(0.2, 1.0)
    for t in (0.0, 3.0, 17.5):
        assert virtual_time((law(t), 0.0), lambda p: p[0], law.inverse) == pytest.approx(t)
