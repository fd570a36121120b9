"""Cart paths of §6.3.1 parameterised by s: derivatives, (6.6), projection, freezing."""
import math

import numpy as np
import pytest

from mm_cart_pushing.errors import InvalidCartPath
from mm_cart_pushing.motion_planning import (CartPathProjector, LineSegment, PivotSegment,
                                             SegmentPath, SinePath, corner_path, reference_at,
                                             straight_path, wrap_angle)

PATHS = {
    'straight': straight_path((1.0, 1.675), (1.0, 2.675)),
    'corner': corner_path((1.0, 1.0)),
    'sine': SinePath(0.2, 1.8, 0.0, 0.0, 3.0),
}


def _interior_s(path, n=25):
    s = np.linspace(path.s_start, path.s_end, n + 2)[1:-1]
    if isinstance(path, SegmentPath):       # keep away from the junctions (derivatives jump there)
        s = [v for v in s if np.min(np.abs(path.starts - v)) > 1e-3]
    return s


@pytest.mark.parametrize('name', list(PATHS))
def test_s_derivatives_match_finite_differences(name):
    """dp, ddp, dddp and dtheta, ddtheta are the s-derivatives of p and theta."""
    path, h = PATHS[name], 1e-5
    for s in _interior_s(path):
        q, qp, qm = path.sample(s), path.sample(s + h), path.sample(s - h)
        assert q.dp == pytest.approx((qp.p - qm.p) / (2 * h), abs=1e-6)
        assert q.ddp == pytest.approx((qp.dp - qm.dp) / (2 * h), abs=1e-5)
        assert q.dddp == pytest.approx((qp.ddp - qm.ddp) / (2 * h), abs=1e-4)
        assert q.dtheta == pytest.approx(wrap_angle(qp.theta - qm.theta) / (2 * h), abs=1e-6)
        assert q.ddtheta == pytest.approx((qp.dtheta - qm.dtheta) / (2 * h), abs=1e-4)


@pytest.mark.parametrize('name', list(PATHS))
def test_paths_satisfy_the_nonholonomic_constraint(name):
    """Wherever the axle midpoint moves, it moves along the heading: dp x e1 = 0 (6.6), dp . e1 > 0."""
    path = PATHS[name]
    for s in _interior_s(path):
        q = path.sample(s)
        if np.linalg.norm(q.dp) < 1e-12:
            assert q.pivot
            continue
        assert q.dp[0] * math.sin(q.theta) - q.dp[1] * math.cos(q.theta) == pytest.approx(0, abs=1e-12)
        assert q.dp[0] * math.cos(q.theta) + q.dp[1] * math.sin(q.theta) > 0


@pytest.mark.parametrize('name', list(PATHS))
def test_projection_inverts_the_path(name):
    """project(sample(s)) = s along the path (the reference projection gamma(x_d(s)) = s)."""
    path = PATHS[name]
    s_prev = path.s_start
    for s in _interior_s(path, 60):
        q = path.sample(s)
        got = path.project(np.r_[q.p, q.theta], s_prev)
        assert got == pytest.approx(s, abs=1e-9)
        s_prev = got


def test_corner_is_line_pivot_line():
    """Fig. 6.10: 0.4 m along +y, a clockwise pivot about the axle to +x, 0.4 m along +x; the
    pivot's s is the handle's arc length L pi/2."""
    path = PATHS['corner']
    assert path.s_end == pytest.approx(0.8 + 0.89 * math.pi / 2)
    q = path.sample(0.4 + 0.5 * 0.89 * math.pi / 2)
    assert q.pivot and q.p == pytest.approx((1.0, 1.4)) and q.theta == pytest.approx(math.pi / 4)
    end = path.sample(path.s_end)
    assert end.p == pytest.approx((1.4, 1.4)) and end.theta == pytest.approx(0.0)


def test_projector_freezes_when_held_back_and_resumes():
    """s follows the estimated cart; it does not move while the cart is held (or pushed back), and
    it resumes from there (§6.4.1, Fig. 6.9)."""
    path = PATHS['straight']
    proj = CartPathProjector(path)
    for y in (1.7, 1.9, 2.1):
        proj.update((1.0, y, math.pi / 2))
    assert proj.s == pytest.approx(2.1 - 1.675)
    for y in (2.1, 2.08, 2.05):                          # blocked, then pushed back
        assert proj.update((1.0, y, math.pi / 2)) == pytest.approx(2.1 - 1.675)
    assert proj.update((1.0, 2.3, math.pi / 2)) == pytest.approx(2.3 - 1.675)


def test_projector_hands_over_segments_only_when_reached():
    """On the corner, s enters the pivot only once the cart has reached the corner, and leaves it
    only once the heading has turned."""
    path = PATHS['corner']
    proj = CartPathProjector(path)
    assert proj.update((1.0, 1.3, math.pi / 2)) == pytest.approx(0.3)
    assert proj.update((1.2, 1.4, math.pi / 2)) == pytest.approx(0.4)   # a point on line 2: not yet
    assert proj.update((1.0, 1.41, math.pi / 4)) == pytest.approx(0.4 + 0.89 * math.pi / 4)
    assert proj.update((1.1, 1.4, 0.0)) == pytest.approx(0.4 + 0.89 * math.pi / 2 + 0.1)


def test_reference_at_is_the_chain_rule():
    """x' = x_s s', x'' = x_ss s'^2 + x_s s'', x''' = x_sss s'^3 + 3 x_ss s' s''."""
    path = PATHS['sine']
    s, sd, sdd = 1.1, 0.05, 0.01
    r, q = reference_at(path, s, sd, sdd), path.sample(s)
    assert r.v == pytest.approx(q.dp * sd)
    assert r.a == pytest.approx(q.ddp * sd ** 2 + q.dp * sdd)
    assert r.j == pytest.approx(q.dddp * sd ** 3 + 3 * q.ddp * sd * sdd)
    assert r.omega == pytest.approx(q.dtheta * sd)


def test_bad_paths_refused():
    """Degenerate or disconnected segments raise InvalidCartPath."""
    with pytest.raises(InvalidCartPath, match='no length'):
        LineSegment((0.0, 0.0), (0.0, 0.0))
    with pytest.raises(InvalidCartPath, match='zero'):
        PivotSegment((0.0, 0.0), 1.0, 1.0, 0.89)
    with pytest.raises(InvalidCartPath, match='does not start'):
        SegmentPath([LineSegment((0, 0), (1, 0)), LineSegment((2, 0), (3, 0))])
    with pytest.raises(InvalidCartPath, match='y_end_m'):
        SinePath(y_start_m=1.0, y_end_m=0.5)
