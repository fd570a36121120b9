"""coordinator_node.resume_speed_scale: after a re-arm the reference's speed ramps up from rest."""
import pytest

from mm_coordinator.coordinator_node import resume_speed_scale


def test_ramp_from_rest_at_the_acceleration_then_the_law_itself():
    a, ds = 0.2, 0.2
    assert resume_speed_scale(ds, 0.0, a) == 0.0               # at rest at the re-arm
    assert resume_speed_scale(ds, 0.5, a) == pytest.approx(0.5)   # ṡ = a τ = 0.1 of 0.2
    assert resume_speed_scale(ds, 1.0, a) == 1.0               # a τ reached the law's ṡ_d
    assert resume_speed_scale(ds, 5.0, a) == 1.0
    # the scaled speed is never above a τ nor above the law's ṡ_d
    for tau in (0.0, 0.1, 0.3, 0.7, 2.0):
        k = resume_speed_scale(ds, tau, a)
        assert 0.0 <= k <= 1.0 and k * ds <= a * tau + 1e-12


def test_no_scale_when_the_law_stands_still_or_time_is_negative():
    assert resume_speed_scale(0.0, 0.0, 0.2) == 1.0
    assert resume_speed_scale(0.1, -1.0, 0.2) == 0.0
