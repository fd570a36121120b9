"""Singular conditions Γ of the PUMA 560 and the workspace regions Ω0/Ω1/Ω2 (§4.2).

Standard-DH convention of :mod:`mm_common.puma560_params` (Robotics Toolbox), not the
Fu–Gonzalez–Lee convention the text prints (docs/errata.md#puma-convention):

* γ_b = d4 c3 + a3 s3                 boundary (elbow fully extended or folded), (4.3) of §4.2.1
* γ_i = a2 c2 + a3 c23 − d4 s23       interior (wrist centre on the shoulder axis), (4.4) of §4.2.1
* γ_w = −s5                            wrist (axes 4 and 6 aligned), (4.5) of §4.2.1

with |det J11| = a2 |γ_b γ_i| and |det J_w| = a2 |γ_b γ_i γ_w| (tested against Pinocchio).
γ_i is the signed horizontal reach of the wrist centre in the arm plane [m]; γ_b [m]; γ_w [-].
Γ, |det J_w| and its maximum are defined in :mod:`mm_common.puma560` (the coordinator of Ch. 5
uses them too) and re-exported here.
"""
from __future__ import annotations

import enum

import numpy as np

from mm_common import puma560_params as P
# Γ and |det J_w| are shared with the coordinator (Ch. 5), so they live with the PUMA model.
from mm_common.puma560 import (DET_JW_MAX, manipulability, manipulability_ratio,  # noqa: F401
                               singular_conditions)

A2, A3, D4 = P.A2, P.A3, P.D4

#: Index of each condition in Γ = (γ_b, γ_i, γ_w).
B, I, W = 0, 1, 2


class Region(enum.IntEnum):
    """Workspace subspace of (4.6) of §4.2.4."""

    OMEGA0 = 0   # dexterous: every |γ| > β
    OMEGA1 = 1   # near a singularity: some |γ| <= β, none below α
    OMEGA2 = 2   # at a singularity: some |γ| < α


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
