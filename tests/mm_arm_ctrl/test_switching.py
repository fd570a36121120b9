"""Max-plus switching m_s1, m7, m8, m_s2 ((4.3) of §4.3.2, (4.17)–(4.18) of §4.3.3, errata)."""
import numpy as np
import pytest

from mm_arm_ctrl.switching import m7, m8, m_s1, m_s2_diag, mp_power, oplus, sgn, step_switching

A, D = 0.08, 0.04      # α_i = α_b, δ
AW = 0.03


def test_max_plus_operations():
    """a ⊕ b = max, a^⊗b = b·a (docs/errata.md#eq-4-17), sgn as usual."""
    assert oplus(-1.0, 0.0, 0.5) == 0.5
    assert mp_power(1.0, 0.0) == 0.0 and mp_power(1.0, 1.0) == 1.0 and mp_power(0.0, 1.0) == 0.0
    assert (sgn(-2.0), sgn(0.0), sgn(3.0)) == (-1.0, 0.0, 1.0)


# (previous m7, |γ_i|, |γ_b|) -> m7: the truth table with the dwell band α < |γ| < α + δ.
@pytest.mark.parametrize('prev,gi,gb,expected', [
    (0, 0.5, 0.5, 0),     # far: off
    (1, 0.5, 0.5, 0),     # far: cleared (the power with exponent 0)
    (0, 0.07, 0.5, 1),    # interior in Ω2: on
    (0, 0.5, 0.07, 1),    # boundary in Ω2: on
    (0, 0.10, 0.5, 0),    # in the dwell band, was off: stays off
    (1, 0.10, 0.5, 1),    # in the dwell band, was on: stays on
    (1, 0.5, 0.10, 1),    # boundary dwell band keeps it on
    (1, 0.12, 0.5, 0),    # at α + δ exactly: released
    (1, 0.13, 0.13, 0),   # beyond α + δ: released
    (0, 0.08, 0.5, 0),    # at α exactly: not in Ω2 (strict)
])
def test_m7_truth_table(prev, gi, gb, expected):
    """m7 of (4.17) with the erratum (the first dwell term tests |γ_i| against α_i + δ)."""
    for si in (1, -1):
        assert m7(prev, si * gi, gb, A, A, D) == expected


@pytest.mark.parametrize('prev,gw,expected', [
    (0, 0.5, 0), (1, 0.5, 0), (0, 0.02, 1), (0, 0.05, 0), (1, 0.05, 1), (1, 0.069, 1),
    (1, 0.07, 0), (1, 0.08, 0),
])
def test_m8_truth_table(prev, gw, expected):
    """m8 of (4.17) with the erratum (exponent uses α_w + δ = 0.07, not α_i + δ = 0.12)."""
    assert m8(prev, gw, AW, D) == expected
    assert m8(prev, -gw, AW, D) == expected


def test_m_s1():
    """m_s1 = 1 when any |γ| < β (sgn(0) = 0 at |γ| = β), else 0."""
    betas = (0.25, 0.15, 0.15)
    assert m_s1(np.array([0.3, 0.2, 0.2]), betas) == 0.0
    assert m_s1(np.array([0.3, 0.1, 0.2]), betas) == 1.0
    assert m_s1(np.array([0.3, 0.2, -0.01]), betas) == 1.0


def test_m_s2_blocks():
    """m_s2 = diag(m7 I3, (m7 ⊕ m8) I3) of (4.18)."""
    assert m_s2_diag(0, 0).tolist() == [0] * 6
    assert m_s2_diag(1, 0).tolist() == [1] * 6
    assert m_s2_diag(0, 1).tolist() == [0, 0, 0, 1, 1, 1]


def test_hysteresis_sweep_switches_once_each_way():
    """A γ_i sweep 0.3 -> -0.3 -> 0.3 switches in at |γ_i| < α and out at |γ_i| >= α + δ, once
    each per passage (no chattering even with noise inside the band)."""
    rng = np.random.default_rng(0)
    g = np.concatenate([np.linspace(0.3, -0.3, 600), np.linspace(-0.3, 0.3, 600)])
    g = g + rng.normal(0, 0.005, g.size)
    m = (0.0, 0.0)
    seq = []
    for gi in g:
        m = step_switching(m, np.array([0.5, gi, 0.5]), (A, A, AW), D)
        seq.append(m[0])
    seq = np.array(seq)
    changes = np.nonzero(np.diff(seq))[0] + 1
    assert len(changes) == 4          # in/out on the way down, in/out on the way up
    for i in changes:
        if seq[i] == 1:
            assert abs(g[i]) < A
        else:
            assert abs(g[i]) >= A + D
