"""Coordination (5.6) of §5.3.2: the completed r rule, the measured trend, the base reference."""
import math

import numpy as np
import pytest

from mm_common import puma560 as PM
from mm_common.errors import InvalidParameter
from mm_coordinator.coordination import (Coordination, CoordinationParams, RCase, base_reference,
                                         base_heading_target, gamma_trend, r_rule)

PRM = CoordinationParams()
A1, A2 = PRM.alpha1, PRM.alpha2
HIGH = np.array([0.40, 0.50, 0.90])       # every |γ| clear of γ_min + band


def _with(k, value):
    g = HIGH.copy()
    g[k] = value
    return g


@pytest.mark.parametrize('gammas, trend, r_prev, r_expected, case', [
    (HIGH, np.zeros(3), 0.0, 0.0, RCase.HOLD),                            # dexterous, base still
    (HIGH, np.zeros(3), A1, 0.0, RCase.HOLD),                             # way back to 0
    (HIGH, np.zeros(3), A2, 0.0, RCase.HOLD),
    (_with(0, 0.20), [-0.01, 0, 0], 0.0, A2, RCase.RESCUE),               # γ_b low and falling
    (_with(1, -0.10), [0, -0.01, 0], A1, A2, RCase.RESCUE),               # γ_i (sign irrelevant)
    (_with(2, 0.10), [0, 0, -0.1], 0.0, A2, RCase.RESCUE),                # γ_w
    (_with(0, 0.20), [0.0, 0, 0], 0.0, A2, RCase.RESCUE),                 # low and stalled (s frozen)
    (_with(0, 0.20), [0.001, 0, 0], 0.0, A2, RCase.RESCUE),               # rise inside the dead band
    (_with(0, 0.20), [0.01, 0, 0], 0.0, 0.0, RCase.HOLD),                 # low, rising, r⁻ = 0
    (_with(0, 0.20), [0.01, 0, 0], A2, A1, RCase.ASSIST),                 # low, rising, r⁻ > 0
    (_with(0, 0.26), [-0.01, 0, 0], A2, A1, RCase.ASSIST),                # above γ_min, in the band
    (_with(0, 0.26), [-0.01, 0, 0], 0.0, 0.0, RCase.HOLD),                # in the band, r⁻ = 0
    (_with(0, 0.28), [0.0, 0, 0], A1, 0.0, RCase.HOLD),                   # cleared γ_min + band
    (_with(0, 0.25), [-0.01, 0, 0], 0.0, A2, RCase.RESCUE),               # |γ| = γ_min counts as low
])
def test_r_rule_cases(gammas, trend, r_prev, r_expected, case):
    """Each line of the completed r rule."""
    r, c = r_rule(np.asarray(gammas), np.asarray(trend, float), r_prev, PRM)
    assert r == r_expected and c == case


def test_r_cycle_goes_up_and_back_to_zero():
    """Approach (α2), recovery (α1 while inside the band), release (0): r returns to 0."""
    r, seen = 0.0, []
    for g, tr in ((0.35, -0.01), (0.24, -0.01), (0.22, 0.0), (0.24, 0.01), (0.27, 0.01), (0.29, 0.01),
                  (0.26, -0.01)):
        r, _ = r_rule(_with(0, g), np.array([tr, 0, 0]), r, PRM)
        seen.append(r)
    assert seen == [0.0, A2, A2, A1, A1, 0.0, 0.0]


def test_trend_is_the_rate_of_abs_gamma():
    """gamma_trend = d|γ|/dt along q + q̇ t by central differences, for all three conditions."""
    rng = np.random.default_rng(0)
    for _ in range(20):
        q, dq = rng.uniform(-2.5, 2.5, 6), rng.normal(size=6)
        eps = 1e-6
        fd = (np.abs(PM.singular_conditions(q + eps * dq))
              - np.abs(PM.singular_conditions(q - eps * dq))) / (2 * eps)
        np.testing.assert_allclose(gamma_trend(q, dq), fd, atol=1e-7)
    assert not gamma_trend(np.array([0.0, 0.8, 3.1, 0.0, 0.8, 0.0]), np.zeros(6)).any()                     # at rest: no trend


def test_base_reference_and_heading():
    """(5.6): r = 0 holds the measured pose; r moves a fraction r toward the EE reference and
    turns the base by r wrap(β − θ_b), β including the mount yaw."""
    base = (1.0, 2.0, 3.0)
    ee, ee_ref = (2.0, 2.0), (2.5, 1.0)
    np.testing.assert_allclose(base_reference(base, ee, ee_ref, 0.0), base)
    b = base_reference(base, ee, ee_ref, 0.5)
    assert b[0] == pytest.approx(1.25) and b[1] == pytest.approx(1.5)
    # β = 0 (EE straight ahead along x); wrap(0 − 3) = −3: half of it.
    assert b[2] == pytest.approx(3.0 - 1.5)
    assert base_heading_target(base, ee, mount_yaw_rad=0.4) == pytest.approx(-0.4)
    # Across ±π the shorter way: base at 3.0, EE bearing −3.0 -> step +0.283.
    b = base_reference((0, 0, 3.0), (math.cos(-3.0), math.sin(-3.0)), (0, 0), 1.0)
    assert b[2] == pytest.approx(3.0 + (2 * math.pi - 6.0))


def test_coordination_object_tracks_r():
    """Coordination.update: a configuration with q3 near the boundary moving toward it gets α2."""
    coord = Coordination()
    q = np.array([0.0, 0.5, 1.2, 0.0, 0.8, 0.0])          # γ_b = d4 c3 + a3 s3 ≈ 0.175
    dq = np.array([0.0, 0.0, 0.2, 0.0, 0.0, 0.0])         # d|γ_b|/dt < 0
    assert gamma_trend(q, dq)[0] < 0
    coord.update(q, dq, (0, 0, 0), (0.8, 0.2), (1.0, 0.2))
    assert coord.r == A2 and coord.case is RCase.RESCUE


def test_manipulability_maximum():
    """DET_JW_MAX is the maximum of a2 |γ_b γ_i| (|γ_w| <= 1): no dense grid point exceeds it and
    the grid's best is within 1e-4 of it (about 0.124 m^2); the text's 0.4 / 4.4 is 0.09 of it."""
    g2, g3 = np.meshgrid(np.linspace(-math.pi, math.pi, 1201), np.linspace(-math.pi, math.pi, 1201))
    from mm_common import puma560_params as P
    v = P.A2 * np.abs((P.D4 * np.cos(g3) + P.A3 * np.sin(g3))
                      * (P.A2 * np.cos(g2) + P.A3 * np.cos(g2 + g3) - P.D4 * np.sin(g2 + g3)))
    assert v.max() <= PM.DET_JW_MAX + 1e-12
    assert v.max() == pytest.approx(PM.DET_JW_MAX, abs=1e-4)
    assert PM.DET_JW_MAX == pytest.approx(0.124, abs=1e-3)
    assert PM.manipulability_ratio(np.array([0.4318, 0.3, 1.0])) <= 1.0
    assert 0.4 / 4.4 == pytest.approx(0.09, abs=0.002)


def test_params_validation():
    """α2 > α1 > 0, α2 <= 1, positive γ_min and bands; violations raise InvalidParameter."""
    with pytest.raises(InvalidParameter):
        CoordinationParams(alpha1=0.5, alpha2=0.4)
    with pytest.raises(InvalidParameter):
        CoordinationParams(alpha1=0.0)
    with pytest.raises(InvalidParameter):
        CoordinationParams(alpha2=1.5)
    with pytest.raises(InvalidParameter):
        CoordinationParams(gamma_min_b=0.0)
    with pytest.raises(InvalidParameter):
        CoordinationParams(gamma_min_w=0.96, band_w=0.05)
