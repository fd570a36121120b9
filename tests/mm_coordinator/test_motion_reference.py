"""EE motion reference s: projection (2.2), the speed law (2.3)–(2.4), freeze and resume."""
import math

import numpy as np
import pytest

from mm_common.errors import InvalidParameter
from mm_coordinator.motion_reference import (MotionReference, MotionReferenceParams,
                                             project_onto_segment, trapezoid_speed_law)

GOALS = np.array([[1.0, 0.0, 1.0], [1.5, 0.0, 1.0], [1.5, 0.4, 1.2]])


def test_projection_inverts_the_reference():
    """γ(y_d(σ)) = σ on each segment, (2.2); off-path points project to their foot, clamped."""
    ref = MotionReference(GOALS)
    for k in range(2):
        for sigma in np.linspace(0.0, ref.lengths[k], 7):
            y = ref.sample(k, sigma).p
            assert project_onto_segment(y, ref.goals[k], ref.tangents[k], ref.lengths[k]) == \
                pytest.approx(sigma, abs=1e-12)
    assert project_onto_segment([1.2, 0.3, 0.9], GOALS[0], ref.tangents[0], 0.5) == pytest.approx(0.2)
    assert project_onto_segment([0.5, 0.0, 1.0], GOALS[0], ref.tangents[0], 0.5) == 0.0
    assert project_onto_segment([9.0, 0.0, 1.0], GOALS[0], ref.tangents[0], 0.5) == 0.5


def test_speed_law_is_the_trapezoid_composed_with_its_inverse():
    """ṡ_d(σ) = v̇(v⁻¹(σ)): integrating ṡ = ṡ_d(s) from 0 gives the trapezoid, with its v and a."""
    L, v, a = 0.5, 0.1, 0.2
    assert trapezoid_speed_law(0.0, L, v, a) == (0.0, a)              # starts from rest
    assert trapezoid_speed_law(L, L, v, a) == (0.0, 0.0)
    assert trapezoid_speed_law(0.25, L, v, a) == (v, 0.0)
    s, ds, t, dt = 0.0, 0.0, 0.0, 1e-3
    while s < L - 1e-6 and t < 20.0:
        sd, sdd = trapezoid_speed_law(s, L, v, a)
        assert sd <= v + 1e-12 and abs(sdd) <= a
        ds = ds + sdd * dt
        s += ds * dt
        t += dt
    T_nominal = 2 * v / a + (L - v * v / a) / v                      # 5.5 s
    assert t == pytest.approx(T_nominal, abs=0.05)
    assert trapezoid_speed_law(0.01, 0.02, 0.1, 0.2)[0] == pytest.approx(math.sqrt(0.2 * 0.02))


def test_s_freezes_while_the_ee_is_held_and_resumes_without_replanning():
    """A held EE keeps s, ṡ_d, s̈_d and y_d constant; released, it continues from the same s."""
    ref = MotionReference(GOALS, params=MotionReferenceParams(speed_mps=0.1, accel_mps2=0.2))
    y = GOALS[0] + np.array([0.2, 0.003, 0.0])        # 0.2 m along, slightly off the path
    held = [ref.update(y) for _ in range(100)]
    assert len({h.s for h in held}) == 1 and held[0].s == pytest.approx(0.2)
    assert all(h.ds == held[0].ds and h.dds == held[0].dds for h in held)
    np.testing.assert_allclose(held[-1].p, GOALS[0] + [0.2, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(held[-1].twist[:3], [0.1, 0.0, 0.0], atol=1e-12)
    after = ref.update(y + [0.01, 0.0, 0.0])
    assert after.s == pytest.approx(0.21) and after.segment == 0


def test_goals_advance_only_on_arrival_and_s_accumulates():
    """The segment advances when the EE is within arrive_tol_m of its goal; s is the total arc length."""
    ref = MotionReference(GOALS, params=MotionReferenceParams(arrive_tol_m=0.005))
    near = ref.update(GOALS[1] - [0.01, 0.0, 0.0])
    assert near.segment == 0 and near.s == pytest.approx(0.49)
    at = ref.update(GOALS[1] + [0.0, 0.001, 0.0])
    assert at.segment == 1 and at.s == pytest.approx(0.5 + 0.001 * 0.4 / math.hypot(0.4, 0.2))
    assert at.dds > 0.0                                    # the next segment starts
    back = ref.update(GOALS[0])                            # never goes back a segment
    assert back.segment == 1 and back.s == pytest.approx(0.5)
    end = ref.update(GOALS[2])
    assert end.done and end.ds == 0.0 and end.s == pytest.approx(ref.total_length)


def test_orientation_along_the_geodesic():
    """R_d moves from R_k to R_{k+1} in proportion to σ; ω_d = w ṡ_d / L."""
    R0 = np.eye(3)
    R1 = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])    # 90° about z
    ref = MotionReference(GOALS[:2], [R0, R1])
    mid = ref.sample(0, 0.25)
    c = math.cos(math.pi / 4)
    np.testing.assert_allclose(mid.R[:2, :2], [[c, -c], [c, c]], atol=1e-12)
    np.testing.assert_allclose(mid.twist[3:], [0, 0, (math.pi / 2) * mid.ds / 0.5], atol=1e-12)


def test_invalid_tasks_raise():
    """Too few goals, repeated goals, bad rotations or non-positive speeds raise InvalidParameter."""
    with pytest.raises(InvalidParameter):
        MotionReference([[0, 0, 0]])
    with pytest.raises(InvalidParameter):
        MotionReference([[0, 0, 0], [0, 0, 0]])
    with pytest.raises(InvalidParameter):
        MotionReference(GOALS, np.eye(2))
    with pytest.raises(InvalidParameter):
        MotionReferenceParams(speed_mps=0.0)


def test_pass_through_mode_runs_one_law_over_the_task():
    """With stop_at_goals false the speed law spans the whole task: no stop at the middle goal."""
    ref = MotionReference(GOALS, params=MotionReferenceParams(stop_at_goals=False, arrive_tol_m=0.01))
    s = ref.update(GOALS[1] - [0.005, 0.0, 0.0])
    assert s.segment == 1 and s.ds == pytest.approx(0.1)
