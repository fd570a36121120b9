"""Damping vector Λ (4.9) and the damped inverse J_w^# (4.11) of §4.3.3, and J^# = J_w^# [I W; 0 I]⁻¹.

How Λ is applied ((4.11) leaves the choice; ours, docs/errata.md#eq-4-9): J_w is block
lower-triangular, J_w = [J11 0; J21 J22], so J11 (arm, wrist-centre position) and J22 (wrist,
orientation) are damped separately, each with the form of (4.11) on its own SVD,

    J11^# = (J11ᵀJ11 + V11 diag(λ_1, λ_2, λ_3) m_s1 V11ᵀ)⁻¹ J11ᵀ = V11 diag(σ_j / (σ_j² + m_s1 λ_j)) U11ᵀ
    J22^# likewise with (λ_4, λ_5, λ_6),
    J_w^# = [J11^# 0; −J22^# J21 J11^#  J22^#]   (the block inverse with damped diagonal blocks),

and each λ goes to the singular direction that degenerates at its singularity:

* k_i ⊕ 0 to the output singular vector of J11 closest to z1 (the joint-2 axis, normal to the arm
  plane: at γ_i = 0 the wrist centre is on the shoulder axis and cannot move along z1);
* k_b ⊕ 0 to the remaining one closest to the shoulder→wrist-centre line in the arm plane (at
  γ_b = 0 the elbow is straight and the wrist centre cannot move along that line);
* k_w ⊕ 0 to the smallest singular direction of J22 (z3 ∥ z5 at γ_w = 0);
* the other three directions are not damped (0), so J J^# = I there (the text's (4.9) also
  puts k_i ⊕ k_b on a third arm direction; damping a direction that never degenerates only
  costs tracking accuracy).

Units: λ for J11 in [m²] (J11's singular values are lengths), for J22 dimensionless.
"""
from __future__ import annotations

import eigenpy
import numpy as np

_SVD_FULL_UV = (int(eigenpy.DecompositionOptions.ComputeFullU)
                | int(eigenpy.DecompositionOptions.ComputeFullV))


def damping_factors(gammas: np.ndarray, betas, k0) -> np.ndarray:
    """(k_b, k_i, k_w) ⊕ 0 of (4.9) of §4.3.3: k = k0 (1 − |γ|/β) clipped at 0.

    Args:
        gammas: (γ_b, γ_i, γ_w); betas: (β_b, β_i, β_w); k0: (k_b0, k_i0, k_w0).

    Returns:
        (λ_b, λ_i, λ_w), shape (3,), each >= 0.
    """
    return np.array([max(k * (1.0 - abs(float(g)) / b), 0.0)
                     for g, b, k in zip(gammas, betas, k0)])


def svd3(A: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(U, σ, V) of a 3×3 block, A = U diag(σ) Vᵀ with σ descending.

    Eigen's two-sided Jacobi SVD through eigenpy (Pinocchio's binding layer): as accurate as
    LAPACK's, at about a third of numpy.linalg.svd's per-call cost on a 3×3."""
    svd = eigenpy.NoPrecondJacobiSVD(A, _SVD_FULL_UV)
    return svd.matrixU(), svd.singularValues(), svd.matrixV()


def inverse3(A: np.ndarray) -> np.ndarray:
    """A⁻¹ of a 3×3 block (Eigen's partial-pivoting LU through eigenpy)."""
    return eigenpy.PartialPivLU(A).inverse()


def _damped_from_svd(U, s, V, lam) -> np.ndarray:
    """V diag(σ_j / (σ_j² + λ_j)) Uᵀ."""
    return (V * (s / (s * s + lam))) @ U.T


def arm_block_damping(U11: np.ndarray, z1: np.ndarray, p_wc: np.ndarray, lam_b: float,
                      lam_i: float) -> np.ndarray:
    """λ per singular direction of J11 (columns of U11, descending σ), shape (3,)."""
    lam = [0.0, 0.0, 0.0]
    radial = p_wc - (p_wc @ z1) * z1
    ai, ab = np.abs(np.array((z1, radial)) @ U11).tolist()   # |z1·u_j|, |radial·u_j|
    j_i = ai.index(max(ai))
    ab[j_i] = -1.0
    j_b = ab.index(max(ab))
    lam[j_i] = lam_i
    lam[j_b] = lam_b
    return np.array(lam)


def damped_wrist_centre_inverse(J_w: np.ndarray, z1: np.ndarray, p_wc: np.ndarray,
                                lambdas: np.ndarray, m_s1: float
                                ) -> tuple[np.ndarray, np.ndarray]:
    """J_w^# of (4.11) of §4.3.3, damping J11 and J22 separately (see the module docstring).

    Args:
        J_w: wrist-centre Jacobian (linear; angular), shape (6, 6).
        z1: joint-2 axis in arm_base, shape (3,).
        p_wc: wrist centre in arm_base [m], shape (3,).
        lambdas: (λ_b, λ_i, λ_w) from :func:`damping_factors`.
        m_s1: the switching value m_s1 ∈ {0, 1}.

    Returns:
        (J_w^# (6, 6), Λ per direction (6,): the three J11 values then the three J22 values,
        each in the order of that block's descending singular values).
    """
    J11, J21, J22 = J_w[:3, :3], J_w[3:, :3], J_w[3:, 3:]
    lam_b, lam_i, lam_w = (np.asarray(lambdas) * m_s1).tolist()
    # A block with Λ = 0 (m_s1 = 0, or its conditions beyond β) is inverted plainly:
    # σ/(σ² + 0) = 1/σ, so its damped inverse is J⁻¹ and needs no SVD.
    if lam_b == 0.0 and lam_i == 0.0:
        J11s, lam1 = inverse3(J11), np.zeros(3)
    else:
        U11, s11, V11 = svd3(J11)
        lam1 = arm_block_damping(U11, z1, p_wc, lam_b, lam_i)
        J11s = _damped_from_svd(U11, s11, V11, lam1)
    if lam_w == 0.0:
        J22s, lam2 = inverse3(J22), np.zeros(3)
    else:
        U22, s22, V22 = svd3(J22)
        lam2 = np.array([0.0, 0.0, lam_w])
        J22s = _damped_from_svd(U22, s22, V22, lam2)
    out = np.zeros((6, 6))
    out[:3, :3] = J11s
    out[3:, 3:] = J22s
    out[3:, :3] = -J22s @ J21 @ J11s
    return out, np.concatenate([lam1, lam2])


def task_damped_inverse(J_w_sharp: np.ndarray, T_inv: np.ndarray) -> np.ndarray:
    """J^# = J_w^# [I 0; 0 Ψ]⁻¹ [I W; 0 I]⁻¹ ((4.7) of §4.3.3) with Ψ = I (rotation-vector
    orientation), T_inv from :func:`mm_arm_ctrl.arm_state.lever_transform_inverse`."""
    return J_w_sharp @ T_inv
