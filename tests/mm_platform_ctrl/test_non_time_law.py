"""The non_time law alone: s = gamma(x) whatever the clock, T = v^-1(gamma) (2.4)."""
import math

import pytest

from mm_platform_ctrl.laws import NonTimeLaw
from mm_platform_ctrl.params import PlatformControllerParams
from mm_platform_ctrl.platform_controller import make_path_tracker


def _law(path_type='sine'):
    p = PlatformControllerParams(path_type=path_type)
    return NonTimeLaw(make_path_tracker(p), p), p


def test_reference_is_the_projection_not_the_clock():
    """s = gamma and T = (gamma - s_0)/v0 at any t and dt: a blocked base (same gamma) freezes
    s."""
    law, p = _law()
    law.start(5.0, 0.5, 8.0)
    refs = [law.reference(t, dt, 1.3, 0.2, 0.0)
            for t, dt in ((5.0, 0.0), (6.0, 0.01), (60.0, 9.0))]
    assert {r.s for r in refs} == {1.3}
    assert len({r.virtual_time_s for r in refs}) == 1
    assert refs[0].virtual_time_s == pytest.approx((1.3 - 0.5) / p.nominal_rate())
    assert refs[0].ds == 0.2


def test_command_is_the_curve_law_at_the_virtual_time():
    """On the sine path, at (x, sin x) heading along the tangent, the command is the nominal
    speed along the tangent, u1 = v0 / cos(theta), and the errors vanish."""
    law, p = _law()
    law.start(0.0, 0.0, 8.0)
    x = 0.7
    th = math.atan(math.cos(x))
    ref = law.reference(0.0, 0.0, x, 0.2, 0.0)
    v, u2, ch = law.command((x, math.sin(x), th), ref)
    assert v == pytest.approx(0.2 / math.cos(th))
    assert ch['e_y_m'] == pytest.approx(0.0, abs=1e-12) and ch['e_x_m'] == 0.0
    assert math.isfinite(u2) and law.phi != 0.0          # started at the law's demand
