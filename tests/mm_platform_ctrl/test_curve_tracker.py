import numpy as np
import pytest

from mm_platform_ctrl.car_model import car_model_rhs
from mm_platform_ctrl.curve_tracker import (CurveTracker, CurveTrackerGains,
                                            curve_tracker_law)
from mm_platform_ctrl.errors import NotHurwitz
from mm_platform_ctrl.paths import SinePath

L = 0.3053
GAINS = CurveTrackerGains.from_poles([-3, -5 + 1j, -5 - 1j])


def _closed_loop(state, t, path, v0):
    o = curve_tracker_law(state, v0 * t, v0, 0.0, path, GAINS, L)
    return car_model_rhs(state, o.u1, o.u2, L), o


def test_error_dynamics_are_linear_in_travel():
    """Along the time-based closed loop e' = u1 A e (3.10) and (x - x_d)' = -(x - x_d) (3.2)."""
    path, v0 = SinePath(1.0, 1.0), 0.2
    A = np.array([[0, 1, 0], [0, 0, 1], list(GAINS.a)])
    for state, t in [((0.1, -0.2, 0.5, 0.1), 0.3), ((1.3, 1.1, -0.2, -0.3), 6.0)]:
        x = np.array(state)
        f, o = _closed_loop(x, t, path, v0)
        h = 1e-6
        op = _closed_loop(x + h * f, t + h, path, v0)[1]
        om = _closed_loop(x - h * f, t - h, path, v0)[1]
        de = (np.array(op.e) - np.array(om.e)) / (2 * h)
        assert de == pytest.approx(o.u1 * A @ np.array(o.e), rel=1e-4, abs=1e-6)
        assert (op.ex - om.ex) / (2 * h) == pytest.approx(-o.ex, abs=1e-6)


@pytest.mark.parametrize('amp, k', [(1.0, 1.0), (0.5, 2.0), (1.5, 0.6)])
def test_non_time_law_converges_from_initial_error(amp, k):
    """The non-time law (s = x) removes a 0.3 m initial error on y = A sin(k x)."""
    path, v0, dt = SinePath(amp, k, 0.0, 0.0, 50.0), 0.2, 0.005
    x = np.array([0.0, -0.3, 0.0, 0.0])
    for _ in range(int(30.0 / dt)):
        o = curve_tracker_law(x, x[0], v0, 0.0, path, GAINS, L)
        x = x + dt * car_model_rhs(x, o.u1, o.u2, L)
    assert path.distance(x[:2])[0] < 2e-3


def test_frozen_reference_commands_no_motion():
    """With ds/dt = 0 (s frozen) the non-time law commands u1 = 0 and no steering."""
    o = curve_tracker_law((1.0, 0.9, 0.3, 0.1), 1.0, 0.0, 0.0, SinePath(), GAINS, L)
    assert o.u1 == 0.0 and o.u2 == 0.0


def test_bad_poles_refused():
    """A non-Hurwitz A or x gain > 0 refuses with the reason."""
    with pytest.raises(NotHurwitz):
        CurveTrackerGains((78.0, -56.0, -13.0))
    with pytest.raises(NotHurwitz, match='2.38'):
        CurveTrackerGains.from_poles([-3, -5 + 1j, -5 - 1j], x_gain=0.5)


def test_curve_tracker_interface():
    """CurveTracker: s = x, the path's own s range, a steering demand that cuts e_3 to a
    third of its value at phi = 0, and the law's command with its channels."""
    path = SinePath(1.0, 1.0)
    tr = CurveTracker(path, GAINS, L)
    assert tr.project(0.7, 5.0) == 0.7
    assert tr.s_range(3.0) == (path.s_start, path.s_end)
    pose = (0.4, 0.5, 0.6)
    phi = tr.steering_demand(pose, 0.4, 0.2)
    v, u2, ch = tr.command((*pose, phi), 0.4, 0.2)
    o = curve_tracker_law((*pose, phi), 0.4, 0.2, 0.0, path, GAINS, L)
    assert (v, u2) == (o.u1, o.u2) and ch == {'e_x_m': o.ex, 'e_y_m': o.e[0], 'e2': o.e[1],
                                              'e3': o.e[2]}
    assert abs(ch['e3']) < abs(tr.command((*pose, 0.0), 0.4, 0.2)[2]['e3']) / 3.0
