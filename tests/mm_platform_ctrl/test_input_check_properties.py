"""Properties (hypothesis) of the platform laws' input checks: any laser distance and measured
speed (NaN, ±inf, negative) give finite commands within the limits; the speed law's scale is in
[0, 1] and 0 for an unknown (NaN) distance; non-finite gains raise NotHurwitz."""
import itertools
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mm_platform_ctrl.errors import NotHurwitz
from mm_platform_ctrl.params import PlatformControllerParams
from mm_platform_ctrl.platform_controller import PlatformController
from mm_platform_ctrl.relative_degree import check_relative_degree_gains
from mm_platform_ctrl.speed_law import obstacle_speed_scale

FAST = settings(max_examples=40, deadline=None)
ANY = st.floats(allow_nan=True, allow_infinity=True)
P = PlatformControllerParams()
CONTROLLERS = {v: PlatformController(PlatformControllerParams(variant=v))
               for v in ('non_time', 'time_based', 'pure_pursuit')}
CLOCK = itertools.count(1)


@FAST
@given(st.sampled_from(sorted(CONTROLLERS)), st.floats(-0.3, 0.3), st.floats(-0.3, 0.3),
       st.floats(-math.pi, math.pi), ANY, st.one_of(st.none(), ANY))
def test_any_distance_and_measured_speed_give_finite_commands_within_limits(
        variant, dx, dy, dth, distance, speed):
    """Near the path with any laser distance and measured speed: v and omega finite, |v| <=
    max_linear_vel_mps, |omega| <= max_angular_vel_radps."""
    r = CONTROLLERS[variant].tick(next(CLOCK) * 0.01, (dx, dy, math.atan(1.0) + dth), distance,
                                  speed)
    assert math.isfinite(r.v_mps) and math.isfinite(r.omega_radps)
    assert abs(r.v_mps) <= P.max_linear_vel_mps and abs(r.omega_radps) <= P.max_angular_vel_radps


@FAST
@given(ANY, st.floats(0.0, 5.0), st.floats(0.0, 5.0))
def test_speed_scale_is_in_unit_interval_and_zero_when_unknown(d, a, b):
    """sigma(d) in [0, 1] for any d; NaN (unknown) gives 0."""
    stop, slow = min(a, b), max(a, b) + 1e-3
    sigma = obstacle_speed_scale(d, stop, slow)
    assert 0.0 <= sigma <= 1.0
    if math.isnan(d):
        assert sigma == 0.0


@FAST
@given(st.lists(st.floats(0.1, 10.0), min_size=1, max_size=4), st.data())
def test_non_finite_gains_raise_not_hurwitz(k, data):
    """A gain vector with a NaN or infinite entry raises NotHurwitz saying it must be finite."""
    k[data.draw(st.integers(0, len(k) - 1))] = data.draw(st.sampled_from([math.nan, math.inf,
                                                                          -math.inf]))
    with pytest.raises(NotHurwitz, match='finite'):
        check_relative_degree_gains(k)
