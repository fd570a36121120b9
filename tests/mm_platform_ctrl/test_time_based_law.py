"""The time_based law alone: s(t) integrated over the measured periods, held at the end."""
import pytest

from mm_platform_ctrl.laws import TimeBasedLaw
from mm_platform_ctrl.params import PlatformControllerParams
from mm_platform_ctrl.platform_controller import make_path_tracker


def test_s_integrates_over_the_given_periods_and_holds_at_the_end():
    """s_k = s_{k-1} + ds dt_k (jittered dt), independent of gamma; at s_end, s stays and
    ds = dds = 0; T = t - t0."""
    p = PlatformControllerParams(variant='time_based')
    law = TimeBasedLaw(make_path_tracker(p), p)
    law.start(2.0, 0.0, 0.05)
    s, t = 0.0, 2.0
    for dt in (0.0, 0.01, 0.013, 0.007, 0.01):
        t += dt
        ref = law.reference(t, dt, 99.0, 0.2, 0.1)
        s += 0.2 * dt
        assert ref.s == pytest.approx(s) and ref.virtual_time_s == pytest.approx(t - 2.0)
        assert (ref.ds, ref.dds) == (0.2, 0.1)
    ref = law.reference(t + 1.0, 1.0, 0.0, 0.2, 0.1)
    assert (ref.s, ref.ds, ref.dds) == (0.05, 0.0, 0.0)
