"""Λ (4.9), J_w^# (4.11) and J^# of §4.3.3: exact inverse at m_s1 = 0, the structure of JJ^# (4.13)."""
import numpy as np
import pytest

from mm_arm_ctrl.arm_state import ArmKinematics, lever_transform_inverse
from mm_arm_ctrl.damped_inverse import (damped_wrist_centre_inverse, damping_factors,
                                        task_damped_inverse)
from mm_arm_ctrl.singularity import singular_conditions

BETAS = (0.25, 0.15, 0.15)
K0 = (1.0, 0.2, 0.2)


@pytest.fixture(scope='module')
def kin():
    return ArmKinematics()


def _z1(kin):
    return kin.data.oMi[2].rotation[:, 2].copy()


def test_damping_factors_table():
    """k = k0 (1 − |γ|/β) ⊕ 0: zero beyond β, k0 at γ = 0, linear between."""
    assert damping_factors([0.5, 0.5, 0.5], BETAS, K0).tolist() == [0, 0, 0]
    np.testing.assert_allclose(damping_factors([0.0, 0.0, 0.0], BETAS, K0), K0)
    np.testing.assert_allclose(damping_factors([0.125, -0.075, 0.075], BETAS, K0),
                               [0.5, 0.1, 0.1])


def test_plain_inverse_when_ms1_is_zero(kin):
    """J_w^# = J_w⁻¹ and J^# = J⁻¹ when m_s1 = 0 ((4.11) reduces to the inverse)."""
    q = np.array([0.2, 0.6, -2.6, 0.4, 0.9, 0.3])
    k = kin.compute(q, np.zeros(6))
    Jws, lam = damped_wrist_centre_inverse(k.J_w, _z1(kin), k.p_wc, np.array([0.3, 0.1, 0.1]), 0.0)
    np.testing.assert_allclose(Jws, np.linalg.inv(k.J_w), atol=1e-10)
    Js = task_damped_inverse(Jws, lever_transform_inverse(k.p - k.p_wc))
    np.testing.assert_allclose(Js, np.linalg.inv(k.J), atol=1e-9)
    assert not lam.any()


def test_jjsharp_is_diagonal_in_the_singular_basis(kin):
    """J J^# = T blockdiag(U11 K1 U11ᵀ, U22 K2 U22ᵀ) T⁻¹ with K = diag(σ²/(σ² + λ)) ((4.13)), when
    the wrist block is undamped; each λ sits on one singular direction."""
    q = np.array([0.1, 0.5, -1.45, 0.3, 0.8, 0.2])       # near the boundary, wrist fine
    k = kin.compute(q, np.zeros(6))
    g = singular_conditions(q)
    lam3 = damping_factors(g, BETAS, K0)
    assert lam3[0] > 0 and lam3[2] == 0
    Jws, lam = damped_wrist_centre_inverse(k.J_w, _z1(kin), k.p_wc, lam3, 1.0)
    W = k.J_w @ Jws
    U, s, _ = np.linalg.svd(k.J_w[:3, :3])
    Kd = U.T @ W[:3, :3] @ U
    np.testing.assert_allclose(Kd, np.diag(s ** 2 / (s ** 2 + lam[:3])), atol=1e-10)
    np.testing.assert_allclose(W[3:, 3:], np.eye(3), atol=1e-10)
    np.testing.assert_allclose(W[:3, 3:], 0.0, atol=1e-12)
    T_inv = lever_transform_inverse(k.p - k.p_wc)
    JJs = k.J @ task_damped_inverse(Jws, T_inv)
    np.testing.assert_allclose(JJs, np.linalg.inv(T_inv) @ W @ T_inv, atol=1e-9)
    # the boundary damping sits on the smallest arm singular value (the straight-arm direction)
    assert np.argmax(lam[:3]) == 2


def test_interior_damping_goes_to_the_lateral_direction(kin):
    """Near γ_i = 0 the interior λ damps the singular direction along z1 (normal to the arm plane)."""
    q = np.array([0.0, 1.2, 0.0, 0.3, 0.9, 0.0])
    for _ in range(40):                                   # put the wrist centre near the axis
        g = singular_conditions(q)[1]
        q[2] -= (g - 0.03) / (-0.0203 * np.sin(q[1] + q[2]) - 0.4318 * np.cos(q[1] + q[2]))
    k = kin.compute(q, np.zeros(6))
    z1 = _z1(kin)
    lam3 = damping_factors(singular_conditions(q), BETAS, K0)
    _, lam = damped_wrist_centre_inverse(k.J_w, z1, k.p_wc, lam3, 1.0)
    U, s, _ = np.linalg.svd(k.J_w[:3, :3])
    j = int(np.argmax(lam[:3]))
    assert lam[j] == pytest.approx(lam3[1])
    assert abs(U[:, j] @ z1) > 0.95
    assert j == 2                                          # it is the smallest singular value


def test_damped_inverse_is_bounded_at_the_singularity(kin):
    """At γ_w = 0 exactly the damped inverse stays finite and bounded."""
    q = np.array([0.1, 0.5, -2.0, 0.4, 0.0, 0.3])
    k = kin.compute(q, np.zeros(6))
    lam3 = damping_factors(singular_conditions(q), BETAS, K0)
    Jws, _ = damped_wrist_centre_inverse(k.J_w, _z1(kin), k.p_wc, lam3, 1.0)
    assert np.all(np.isfinite(Jws)) and np.abs(Jws).max() < 100.0
