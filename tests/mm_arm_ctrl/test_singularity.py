"""Singular conditions, regions and the dwell band (§4.2) against Pinocchio's Jacobian."""
import math

import numpy as np
import pytest

from mm_arm_ctrl.arm_state import ArmKinematics
from mm_arm_ctrl.singularity import (DET_JW_MAX, Region, in_dwell_band, manipulability,
                                     manipulability_ratio, region, singular_conditions)
from mm_common import puma560_params as P

ALPHAS = (0.08, 0.08, 0.03)
BETAS = (0.25, 0.15, 0.15)


@pytest.fixture(scope='module')
def kin():
    return ArmKinematics()


def _random_q(n, seed=1):
    rng = np.random.default_rng(seed)
    lo, hi = P.joint_limits()
    return rng.uniform(lo, hi, size=(n, 6))


def test_det_j11_is_a2_gamma_b_gamma_i(kin):
    """|det J11| = a2 |γ_b γ_i| for random configurations (J11 from Pinocchio)."""
    for q in _random_q(50):
        k = kin.compute(q, np.zeros(6))
        g = singular_conditions(q)
        assert abs(np.linalg.det(k.J_w[:3, :3])) == pytest.approx(P.A2 * abs(g[0] * g[1]),
                                                                  rel=1e-9, abs=1e-12)


def test_det_j22_is_proportional_to_s5(kin):
    """|det J22| = |s5| = |γ_w| (the wrist block of J_w)."""
    for q in _random_q(50, seed=2):
        k = kin.compute(q, np.zeros(6))
        assert abs(np.linalg.det(k.J_w[3:, 3:])) == pytest.approx(abs(math.sin(q[4])), abs=1e-12)


def test_det_jw_and_manipulability(kin):
    """|det J_w| = a2 |γ_b γ_i γ_w| = manipulability; its ratio to the maximum is in [0, 1]."""
    for q in _random_q(30, seed=3):
        k = kin.compute(q, np.zeros(6))
        g = singular_conditions(q)
        assert abs(np.linalg.det(k.J_w)) == pytest.approx(manipulability(g), abs=1e-12)
        assert 0.0 <= manipulability_ratio(g) <= 1.0 + 1e-9
    assert DET_JW_MAX == pytest.approx(0.1242, abs=5e-4)


def test_conditions_vanish_at_the_singular_configurations(kin):
    """γ_b = 0 with the elbow straight, γ_i = 0 with the wrist centre on the shoulder axis, γ_w = 0
    at q5 = 0; and the Jacobian loses rank there."""
    q3 = math.atan2(-P.D4, P.A3)                       # d4 c3 + a3 s3 = 0
    q = np.array([0.3, 0.4, q3, 0.2, 0.9, 0.1])
    assert abs(singular_conditions(q)[0]) < 1e-12
    assert np.linalg.matrix_rank(kin.compute(q, np.zeros(6)).J_w[:3, :3], tol=1e-9) == 2
    # interior: wrist centre at horizontal distance d3 from the z0 axis
    q = np.array([0.0, 1.2, 0.0, 0.3, 0.9, 0.0])
    q[2] = _solve_gamma_i(q)
    k = kin.compute(q, np.zeros(6))
    assert math.hypot(k.p_wc[0], k.p_wc[1]) == pytest.approx(P.D3, abs=1e-9)
    q = np.array([0.1, 0.5, -2.0, 0.4, 0.0, 0.3])
    assert singular_conditions(q)[2] == 0.0
    assert np.linalg.matrix_rank(kin.compute(q, np.zeros(6)).J_w[3:, 3:], tol=1e-9) == 2


def _solve_gamma_i(q):
    q3 = q[2]
    for _ in range(50):
        g = singular_conditions(np.r_[q[:2], q3, q[3:]])[1]
        dg = -P.A3 * math.sin(q[1] + q3) - P.D4 * math.cos(q[1] + q3)
        q3 -= g / dg
    return q3


@pytest.mark.parametrize('gammas,expected', [
    ((0.5, 0.5, 0.5), Region.OMEGA0),
    ((0.25, 0.5, 0.5), Region.OMEGA1),      # |γ_b| = β_b is in Ω1 (<= β)
    ((0.2, 0.5, 0.5), Region.OMEGA1),
    ((0.5, 0.1, 0.5), Region.OMEGA1),
    ((0.5, 0.5, 0.1), Region.OMEGA1),
    ((0.08, 0.5, 0.5), Region.OMEGA1),      # |γ| = α is not in Ω2 (< α)
    ((0.079, 0.5, 0.5), Region.OMEGA2),
    ((0.5, -0.05, 0.5), Region.OMEGA2),
    ((0.5, 0.5, -0.01), Region.OMEGA2),
])
def test_region_table(gammas, expected):
    """Regions of (4.6): Ω2 = |γ| < α for any γ, Ω1 = |γ| <= β otherwise, Ω0 the rest."""
    assert region(np.array(gammas), ALPHAS, BETAS) is expected


@pytest.mark.parametrize('gamma,inside', [(0.08, False), (0.081, True), (-0.1, True),
                                          (0.119, True), (0.12, False), (0.05, False)])
def test_dwell_band(gamma, inside):
    """Δ of (4.7): α < |γ| < α + δ (α = 0.08, δ = 0.04)."""
    assert in_dwell_band(gamma, 0.08, 0.04) is inside
