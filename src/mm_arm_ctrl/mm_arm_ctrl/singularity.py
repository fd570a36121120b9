"""Singular conditions Γ of the PUMA 560 and the workspace regions Ω0/Ω1/Ω2 (§4.2).

Standard-DH convention of :mod:`mm_common.puma560_params` (Robotics Toolbox), not the
Fu–Gonzalez–Lee convention the text prints (docs/errata.md#puma-convention):

* γ_b = d4 c3 + a3 s3                 boundary (elbow fully extended or folded), (4.3) of §4.2.1
* γ_i = a2 c2 + a3 c23 − d4 s23       interior (wrist centre on the shoulder axis), (4.4) of §4.2.1
* γ_w = −s5                            wrist (axes 4 and 6 aligned), (4.5) of §4.2.1

with |det J11| = a2 |γ_b γ_i| and |det J_w| = a2 |γ_b γ_i γ_w| (tested against Pinocchio).
γ_i is the signed horizontal reach of the wrist centre in the arm plane [m]; γ_b [m]; γ_w [-].
"""
from __future__ import annotations

import enum
import math

import numpy as np

from mm_common import puma560_params as P

A2, A3, D4 = P.A2, P.A3, P.D4

#: Index of each condition in Γ = (γ_b, γ_i, γ_w).
B, I, W = 0, 1, 2


class Region(enum.IntEnum):
    """Workspace subspace of (4.6) of §4.2.4."""

    OMEGA0 = 0   # dexterous: every |γ| > β
    OMEGA1 = 1   # near a singularity: some |γ| <= β, none below α
    OMEGA2 = 2   # at a singularity: some |γ| < α


def singular_conditions(q: np.ndarray) -> np.ndarray:
    """Γ = (γ_b, γ_i, γ_w), (4.3)–(4.5) of §4.2.1 re-derived for standard DH.

    Args:
        q: joint angles [rad], shape (6,).

    Returns:
        (γ_b [m], γ_i [m], γ_w [-]), shape (3,).
    """
    c2, c3, s3 = math.cos(q[1]), math.cos(q[2]), math.sin(q[2])
    c23, s23 = math.cos(q[1] + q[2]), math.sin(q[1] + q[2])
    return np.array([D4 * c3 + A3 * s3, A2 * c2 + A3 * c23 - D4 * s23, -math.sin(q[4])])


def _det_jw_max() -> float:
    """max over q of a2 |γ_b γ_i| (|γ_w| <= 1): a grid search refined twice [m^2] (about 0.124)."""
    c2, c3, span = 0.0, 0.0, math.pi
    best = 0.0
    for _ in range(4):
        g2 = np.linspace(c2 - span, c2 + span, 241)
        g3 = np.linspace(c3 - span, c3 + span, 241)
        Q2, Q3 = np.meshgrid(g2, g3, indexing='ij')
        v = np.abs((D4 * np.cos(Q3) + A3 * np.sin(Q3))
                   * (A2 * np.cos(Q2) + A3 * np.cos(Q2 + Q3) - D4 * np.sin(Q2 + Q3)))
        i, j = np.unravel_index(int(np.argmax(v)), v.shape)
        best, c2, c3 = float(v[i, j]), float(g2[i]), float(g3[j])
        span *= 0.05
    return A2 * best


#: max |det J_w| = max a2 |γ_b γ_i γ_w| [m^2] (Yoshikawa's measure for J_w, docs/errata.md#manipulability).
DET_JW_MAX = _det_jw_max()


def manipulability(gammas: np.ndarray) -> float:
    """Yoshikawa's measure of J_w, |det J_w| = a2 |γ_b γ_i γ_w| [m^2] (§4.2.1, docs/errata.md#manipulability)."""
    return A2 * abs(gammas[0] * gammas[1] * gammas[2])


def manipulability_ratio(gammas: np.ndarray) -> float:
    """|det J_w| / max |det J_w| in [0, 1]."""
    return manipulability(gammas) / DET_JW_MAX


def region(gammas: np.ndarray, alphas, betas) -> Region:
    """Region of (4.6) of §4.2.4 for Γ = ``gammas``.

    Args:
        gammas: (γ_b, γ_i, γ_w), shape (3,).
        alphas: (α_b, α_i, α_w); betas: (β_b, β_i, β_w), with 0 < α < β.
    """
    a = [abs(float(g)) for g in gammas]
    if any(x < al for x, al in zip(a, alphas)):
        return Region.OMEGA2
    if any(x <= be for x, be in zip(a, betas)):
        return Region.OMEGA1
    return Region.OMEGA0


def in_dwell_band(gamma: float, alpha: float, delta: float) -> bool:
    """True when α < |γ| < α + δ: the dwell region Δ of (4.7) of §4.2.4 for one condition."""
    return alpha < abs(gamma) < alpha + delta
