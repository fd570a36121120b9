"""Max-plus switching functions m_s1, m7, m8, m_s2 of §4.3 ((4.3) of §4.3.2, (4.17)–(4.18) of §4.3.3).

Max-plus algebra: a ⊕ b = max(a, b), a ⊗ b = a + b, and the power a^⊗b is the ordinary product
b·a (docs/errata.md#eq-4-17). So m(t⁻)^⊗e with e ∈ {0, 1} keeps the previous value while e = 1 (inside
Ω2 ∪ Δ) and clears it when e = 0 (an ordinary power would latch: m⁰ = 1).

Errata applied (docs/errata.md#eq-4-17): the first dwell term of m7 tests |γ_i| against α_i + δ (the text
prints |γ_b|), and m8's exponent uses α_w + δ (the text prints α_i + δ).
"""
from __future__ import annotations

import numpy as np


def sgn(x: float) -> float:
    """Signum: −1, 0 or 1."""
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


def oplus(*xs: float) -> float:
    """Max-plus sum a ⊕ b ⊕ ... = max(a, b, ...)."""
    return max(xs)


def mp_power(a: float, b: float) -> float:
    """Max-plus power a^⊗b = b·a (docs/errata.md#eq-4-17)."""
    return b * a


def m_s1(gammas: np.ndarray, betas) -> float:
    """m_s1 = ⊕_γ sgn(β − |γ|) ⊕ 0 ((4.3) of §4.3.2): 1 inside Ω1 ∪ Ω2, else 0."""
    return oplus(*(sgn(b - abs(g)) for g, b in zip(gammas, betas)), 0.0)


def m7(m7_prev: float, gamma_b: float, gamma_i: float, alpha_b: float, alpha_i: float,
       delta: float) -> float:
    """Arm switching variable (4.17) of §4.3.3 (with the erratum on the dwell term).

    m7 = m7(t⁻)^⊗[sgn(α_i + δ − |γ_i|) ⊕ sgn(α_b + δ − |γ_b|) ⊕ 0]
         ⊕ sgn(α_i − |γ_i|) ⊕ sgn(α_b − |γ_b|) ⊕ 0

    Returns 1 (joint level for the arm joints) or 0.
    """
    keep = oplus(sgn(alpha_i + delta - abs(gamma_i)), sgn(alpha_b + delta - abs(gamma_b)), 0.0)
    return oplus(mp_power(m7_prev, keep), sgn(alpha_i - abs(gamma_i)),
                 sgn(alpha_b - abs(gamma_b)), 0.0)


def m8(m8_prev: float, gamma_w: float, alpha_w: float, delta: float) -> float:
    """Wrist switching variable (4.17) of §4.3.3 (with the erratum: exponent uses α_w + δ).

    m8 = m8(t⁻)^⊗[sgn(α_w + δ − |γ_w|) ⊕ 0] ⊕ sgn(α_w − |γ_w|) ⊕ 0
    """
    keep = oplus(sgn(alpha_w + delta - abs(gamma_w)), 0.0)
    return oplus(mp_power(m8_prev, keep), sgn(alpha_w - abs(gamma_w)), 0.0)


def m_s2_diag(m7_value: float, m8_value: float) -> np.ndarray:
    """Diagonal of m_s2 = diag(m7 I3, (m7 ⊕ m8) I3), (4.18) of §4.3.3, shape (6,)."""
    mw = oplus(m7_value, m8_value)
    return np.array([m7_value] * 3 + [mw] * 3)


def step_switching(m_prev: tuple[float, float], gammas: np.ndarray, alphas, delta: float
                   ) -> tuple[float, float]:
    """One update of (m7, m8) from their previous values and Γ = (γ_b, γ_i, γ_w)."""
    gb, gi, gw = gammas
    ab, ai, aw = alphas
    return (m7(m_prev[0], gb, gi, ab, ai, delta), m8(m_prev[1], gw, aw, delta))
