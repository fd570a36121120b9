"""The pure_pursuit law alone: on the circle it steers at the path's curvature."""
import math

import pytest

from mm_platform_ctrl.laws import PurePursuitLaw
from mm_platform_ctrl.params import PlatformControllerParams
from mm_platform_ctrl.platform_controller import make_path_tracker


def _on_circle():
    p = PlatformControllerParams(variant='pure_pursuit', path_type='circle')
    law = PurePursuitLaw(make_path_tracker(p), p)
    law.start(0.0, 0.0, 2.0 * math.pi)
    ref = law.reference(0.0, 0.0, 0.0, p.nominal_rate(), 0.0)
    return law, ref, p


def test_on_the_circle_it_commands_the_nominal_speed_and_curvature():
    """At (r, 0) heading along the tangent: v = v0 (tangent factor r), omega/v near 1/r
    (the chord to the 0.3 m lookahead point), zero path errors, u2 = 0."""
    law, ref, p = _on_circle()
    v, u2, ch = law.command((0.5, 0.0, math.pi / 2), ref)
    assert v == pytest.approx(0.2) and u2 == 0.0
    om = law.turn_rate(v, u2, v, 0.01)
    assert om / v == pytest.approx(1.0 / 0.5, rel=0.02)
    assert abs(ch['e_x_m']) < 1e-3 and abs(ch['e_y_m']) < 1e-3
    assert law.phi == pytest.approx(math.atan(om * p.wheelbase_m / v))


def test_turn_rate_keeps_the_curvature_at_the_rolling_speed():
    """omega is scaled to the speed that really rolls; 0 when the commanded speed is 0."""
    law, ref, _ = _on_circle()
    v, u2, _ = law.command((0.5, 0.0, math.pi / 2), ref)
    om = law.turn_rate(v, u2, v, 0.01)
    assert law.turn_rate(v, u2, 0.5 * v, 0.01) == pytest.approx(0.5 * om)
    assert law.turn_rate(0.0, u2, 0.1, 0.01) == 0.0
