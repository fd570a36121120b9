import math

import numpy as np
import pytest

from mm_platform_ctrl.car_model import (car_model_rhs, chained_coordinates, polar_coordinates,
                                        polar_model_rhs)

L = 0.3053
STATES = [(0.3, -0.2, 0.4, 0.3), (1.0, 2.0, -0.7, -0.5), (-0.4, 0.6, 2.5, 0.1)]


def _rk4(x, u1, u2, h):
    f = lambda s: car_model_rhs(s, u1, u2, L)   # noqa: E731
    k1 = f(x); k2 = f(x + h / 2 * k1); k3 = f(x + h / 2 * k2); k4 = f(x + h * k3)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


@pytest.mark.parametrize('state', STATES)
def test_chained_coordinates_match_car_model(state):
    """z' of (3.3) along (3.1) equals (u1 z2, u1 z3, alpha1 + beta1 u2) of (3.4)."""
    x = np.array(state)
    u1, u2, h = 0.25, 0.4, 1e-5
    zp = np.array(chained_coordinates(_rk4(x, u1, u2, h), u1, L)[:3])
    zm = np.array(chained_coordinates(_rk4(x, u1, u2, -h), u1, L)[:3])
    dz = (zp - zm) / (2 * h)
    z1, z2, z3, a1, b1 = chained_coordinates(x, u1, L)
    assert dz == pytest.approx([u1 * z2, u1 * z3, a1 + b1 * u2], rel=1e-6, abs=1e-8)


@pytest.mark.parametrize('state', STATES)
def test_polar_model_matches_car_model(state):
    """(psi', r') from (3.1) by finite differences equal (3.18); theta', phi' coincide."""
    x = np.array(state)
    u1, u2, h, c = 0.3, -0.2, 1e-5, (0.1, -0.2)
    rp, pp = polar_coordinates(_rk4(x, u1, u2, h), c)
    rm, pm = polar_coordinates(_rk4(x, u1, u2, -h), c)
    r, psi = polar_coordinates(x, c)
    d = polar_model_rhs(r, psi, x[2], x[3], u1, u2, L)
    assert ((pp - pm + math.pi) % (2 * math.pi) - math.pi) / (2 * h) == pytest.approx(d[0], rel=1e-6)
    assert (rp - rm) / (2 * h) == pytest.approx(d[1], rel=1e-6)
    assert d[2:] == pytest.approx(car_model_rhs(x, u1, u2, L)[2:])
