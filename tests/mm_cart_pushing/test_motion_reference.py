"""motion_reference.py: the speed law of s (ramp, end, breakaway, held back, retry, e-stop)."""
import numpy as np
import pytest

from mm_cart_pushing.errors import InvalidCartParameter
from mm_cart_pushing.motion_reference import (CartSpeedLaw, SpeedLawParams, breakaway_boost,
                                              resistance_feedforward)


def _to_hold(p):
    """Sim time from the first resisted tick of a resting cart to the hold: the boost's ramp to
    the ceiling, then hold_time_s at it."""
    return p.breakaway_margin_n / p.breakaway_ramp_nps + p.hold_time_s + 0.011


def _run(law, t0, t1, s, v1, f, dt=0.005):
    t = t0
    while t < t1 - 1e-9:
        t += dt
        law.update(t, s, v1, f)
    return law


def test_ramps_to_the_nominal_rate_under_the_acceleration_bound():
    """s_dot rises at accel_mps2 to nominal_rate_mps and stays there."""
    p = SpeedLawParams()
    law = CartSpeedLaw(p, s_end=5.0)
    _run(law, 0.0, 0.5, 0.0, 0.05, 0.0)
    assert law.s_dot == pytest.approx(p.accel_mps2 * 0.5, rel=0.02)
    _run(law, 0.5, 3.0, 0.1, 0.1, 10.0)
    assert law.s_dot == pytest.approx(p.nominal_rate_mps)


def test_held_back_ramps_to_zero_and_retries():
    """An external force resisting the push by more than hold_force_n while s does not advance:
    the boost ramps to the ceiling, and after hold_time_s there the cart is held (boost 0), s_dot
    reaches 0 within 0.5 s after that; after retry_after_s it rises again."""
    p = SpeedLawParams()
    law = CartSpeedLaw(p, s_end=5.0)
    _run(law, 0.0, 2.0, 0.5, 0.1, 10.0)          # cruising
    assert law.boost_n == 0.0
    _run(law, 2.0, 2.0 + p.breakaway_margin_n / p.breakaway_ramp_nps + 0.5 * p.hold_time_s,
         0.6, 0.0, 40.0)
    assert not law.held and law.boost_n == p.breakaway_margin_n
    _run(law, law._t, 2.0 + _to_hold(p), 0.6, 0.0, 40.0)
    assert law.held and law.boost_n == 0.0
    _run(law, law._t, law._t + 0.5, 0.6, 0.0, 40.0)
    assert law.s_dot == 0.0
    _run(law, law._t, 2.0 + p.hold_time_s + p.retry_after_s + 0.2, 0.6, 0.0, 0.0)
    assert not law.held and law.s_dot > 0.0


def test_a_retry_is_slow_and_is_held_again_as_soon_as_it_is_resisted():
    """After retry_after_s held, a resistance above hold_force_n without progress holds it again
    (after the boost's ramp and hold_time_s at the ceiling) while s_dot is still below a fifth of
    the nominal rate (the retry's first 0.24 s); the next
    retry, unresisted, rises only to retry_rate_mps until s has gained retry_free_m, then the
    retry ends and s_dot goes on to the nominal rate."""
    p = SpeedLawParams()
    law = CartSpeedLaw(p, s_end=5.0)
    _run(law, 0.0, 2.0, 0.5, 0.1, 10.0)
    _run(law, 2.0, 2.0 + _to_hold(p), 0.6, 0.0, 40.0)
    assert law.held
    _run(law, law._t, law._held_at + p.retry_after_s + 0.005, 0.6, 0.0, 0.0)
    assert law.retrying and not law.held
    _run(law, law._t, law._t + _to_hold(p), 0.6, 0.0, 1.5 * p.hold_force_n)
    assert law.held and law.s_dot < 0.2 * p.nominal_rate_mps
    _run(law, law._t, law._held_at + p.retry_after_s + 0.005, 0.6, 0.0, 0.0)
    assert law.retrying
    t, s, peak = law._t, 0.6, 0.0
    while law.retrying:
        t += 0.005
        s += law.s_dot * 0.005
        law.update(t, s, law.s_dot, 0.0)
        peak = max(peak, law.s_dot)
        assert t < law._held_at + p.retry_after_s + 2.0
    assert s >= 0.6 + p.retry_free_m and peak == pytest.approx(p.retry_rate_mps, abs=p.accel_mps2 * 0.005)
    _run(law, t, t + 2.0, s, 0.1, 0.0)
    assert law.s_dot == pytest.approx(p.nominal_rate_mps)


def test_a_resisted_cart_that_advances_is_not_held():
    """A large resistance (a heavy or sticky cart) while s keeps advancing at the nominal rate is
    not a hold: the test needs both."""
    p = SpeedLawParams()
    law = CartSpeedLaw(p, s_end=5.0)
    _run(law, 0.0, 2.0, 0.5, 0.1, 0.0)
    t, s = law._t, 0.5
    while t < 4.0:
        t += 0.005
        s += 0.1 * 0.005
        law.update(t, s, 0.1, 60.0)
        assert not law.held
    assert law.s_dot == pytest.approx(p.nominal_rate_mps)


def test_breakaway_boost_ramps_to_the_margin_and_back():
    """b rises at the ramp rate to the margin and falls at it to zero (pure law)."""
    b = 0.0
    for _ in range(10):
        b = breakaway_boost(b, 0.01, True, 25.0, 200.0)
    assert b == pytest.approx(20.0)
    b = breakaway_boost(b, 0.1, True, 25.0, 200.0)
    assert b == 25.0
    b = breakaway_boost(b, 0.1, False, 25.0, 200.0)
    assert b == pytest.approx(5.0)
    assert breakaway_boost(b, 0.1, False, 25.0, 200.0) == 0.0


def test_an_impact_above_the_ceiling_is_held_after_hold_time():
    """A measured push above the planned one by at least breakaway_margin_n (an impact on an
    obstacle) counts as pushed at the ceiling: held hold_time_s after it, before the boost's
    ramp would have reached the ceiling."""
    p = SpeedLawParams()
    law = CartSpeedLaw(p, s_end=5.0)
    _run(law, 0.0, 2.0, 0.5, 0.1, 10.0)
    t = law._t
    while t < 2.0 + p.hold_time_s + 0.011:
        t += 0.005
        law.update(t, 0.6, 0.0, 150.0, push_excess_n=p.breakaway_margin_n + 100.0)
    assert law.held
    assert p.hold_time_s + 0.011 < p.breakaway_margin_n / p.breakaway_ramp_nps + p.hold_time_s


def test_a_sticky_cart_gets_the_boost_and_is_not_held_when_it_breaks_away():
    """A resting cart resisted by more than breakaway_force_n (static friction above the model's)
    is not held while the boost ramps; when it moves (v1 >= hold_speed_mps) before the ceiling,
    the boost falls back to zero and the cart is never held. An unresisted resting cart, or a
    resisted one whose reference does not run yet, gets no boost."""
    p = SpeedLawParams()
    law = CartSpeedLaw(p, s_end=5.0)
    law.update(0.005, 0.0, 0.0, 3.0 * p.breakaway_force_n)
    assert law.boost_n == 0.0                    # s_dot still below a fifth of the nominal rate
    _run(law, 0.005, 0.5, 0.0, 0.0, 0.5 * p.breakaway_force_n)
    assert law.boost_n == 0.0 and law.s_dot > 0.2 * p.nominal_rate_mps
    t = law._t
    _run(law, t, t + 0.06, 0.0, 0.0, 2.0 * p.breakaway_force_n)   # sticky: resisted at rest
    assert 0.0 < law.boost_n < p.breakaway_margin_n and not law.held
    t, s = law._t, 0.0
    while t < 1.0:                               # it broke away: moving, still resisted
        t += 0.005
        s += law.s_dot * 0.005
        law.update(t, s, law.s_dot, 2.0 * p.hold_force_n)
        assert not law.held
    assert law.boost_n == 0.0


def test_estop_stops_the_reference_at_once_and_ramps_from_rest():
    """stop(): s_dot = s_ddot = 0, boost 0, no hold; the next updates ramp s_dot from rest."""
    p = SpeedLawParams()
    law = CartSpeedLaw(p, s_end=5.0)
    _run(law, 0.0, 2.0, 0.5, 0.0, 40.0)
    assert law.held or law.boost_n > 0.0 or law.s_dot > 0.0
    assert law.stop(2.005) == (0.0, 0.0)
    assert (law.s_dot, law.boost_n, law.held, law.retrying) == (0.0, 0.0, False, False)
    law.update(2.01, 0.5, 0.0, 0.0)
    assert law.s_dot == pytest.approx(p.accel_mps2 * 0.005)


def test_slows_to_zero_at_the_end():
    """s_dot <= sqrt(2 a (s_end - s)), rate-limited: zero at the end of the path."""
    law = CartSpeedLaw(SpeedLawParams(), s_end=1.0)
    _run(law, 0.0, 2.0, 0.5, 0.1, 10.0)
    _run(law, 2.0, 3.1, 1.0, 0.1, 10.0)           # decelerates at accel_mps2
    assert law.s_dot == 0.0


def test_bad_parameter_refused():
    """Non-positive values raise InvalidCartParameter."""
    with pytest.raises(InvalidCartParameter, match='hold_time_s'):
        SpeedLawParams(hold_time_s=0.0)


def test_rest_push_is_the_planned_push_on_a_resting_cart_at_the_nominal_rate():
    """rest_push_n (the impact test's reference push) is the PD's m_c k_d s_dot_nom plus the full
    modelled breakaway c_s m_c g (44.5 N for the default cart): the upper bound of the planner's
    f1 for a cart at rest on the path at the nominal rate, whose friction feed-forward takes the
    Stribeck limit at the lookahead speed (33.2 N in all)."""
    import math

    from mm_cart_pushing.cart_model import CartModelParams
    from mm_cart_pushing.cart_pusher import rest_push_n
    from mm_cart_pushing.force_planning import CartForcePlanner, ForcePlannerParams
    from mm_cart_pushing.motion_planning import reference_at, straight_path
    cart, fp, sl = CartModelParams(), ForcePlannerParams(), SpeedLawParams()
    path = straight_path((0.0, 0.0), (0.0, 1.0))
    plan = CartForcePlanner(cart, fp).plan(np.array([0.0, 0.0, math.pi / 2, 0.0, 0.0]),
                                           reference_at(path, 0.0, sl.nominal_rate_mps, 0.0))
    assert rest_push_n(cart, fp, sl) == pytest.approx(44.487, abs=1e-3)
    pd = cart.mass_kg * fp.kd_per_s * sl.nominal_rate_mps
    assert pd < plan.f1 < rest_push_n(cart, fp, sl)
    assert plan.f1 == pytest.approx(33.25, abs=0.05)


def test_resistance_feedforward_follows_the_resistance_within_the_margin():
    """The pure law: the filtered resistance r follows clip(-d, -limit, limit) through the
    first-order lag (1 - e^-1 of a step after tau), holds while frozen and decays at rest;
    c = min(r, room) with room = b_max - b; an assisting force (d > 0) gives c < 0 down to
    -limit; a noisy d of zero mean gives c of zero mean and the lagged noise's sigma."""
    tau, dt = 0.5, 0.005
    r = 0.0
    for _ in range(int(round(tau / dt))):
        r, c = resistance_feedforward(r, dt, 10.0, True, False, 25.0, 20.0, tau)
    assert c == r == pytest.approx(10.0 * (1.0 - np.exp(-1.0)), rel=1e-6)
    for _ in range(int(round(10 * tau / dt))):
        r, c = resistance_feedforward(r, dt, 10.0, True, False, 25.0, 20.0, tau)
    assert c == pytest.approx(10.0, abs=1e-3)
    # b + c <= b_max
    assert resistance_feedforward(r, dt, 10.0, True, False, 4.0, 20.0, tau)[1] == 4.0
    # b at the margin
    assert resistance_feedforward(r, dt, 10.0, True, False, -3.0, 20.0, tau)[1] == 0.0
    r2 = r
    for _ in range(int(round(tau / dt))):
        # at rest: decays
        r2, c2 = resistance_feedforward(r2, dt, 10.0, False, False, 25.0, 20.0, tau)
    assert c2 == pytest.approx(10.0 * np.exp(-1.0), rel=1e-3)
    r3 = 0.0
    for _ in range(100):
        # d > 0 assists
        r3, c3 = resistance_feedforward(r3, dt, -30.0, True, False, 25.0, 20.0, tau)
    assert c3 == r3 == pytest.approx(-20.0 * (1.0 - np.exp(-100 * dt / tau)))  # -d clipped at -20
    r4 = 0.0
    for _ in range(2000):
        # an obstacle's -d
        r4, c4 = resistance_feedforward(r4, dt, 200.0, True, False, 25.0, 20.0, tau)
    assert c4 == pytest.approx(20.0)                                     # the limit
    r6, c6 = resistance_feedforward(5.0, dt, 200.0, True, True, 25.0, 20.0, tau)
    assert r6 == c6 == 5.0                                  # frozen: an impact, a hold episode
    rng = np.random.default_rng(0)
    r5, cs = 0.0, []
    for d in rng.normal(0.0, 3.0, 20000):                                   # the EKF's noise
        r5, c5 = resistance_feedforward(r5, dt, d, True, False, 25.0, 20.0, tau)
        cs.append(c5)
    # the lagged noise's sigma is 3 sqrt(a / (2 - a)) = 0.21 N (a = 1 - exp(-dt / tau))
    assert abs(np.mean(cs[2000:])) < 0.05 and np.std(cs[2000:]) < 0.3


def _cruise_against(law, resistance_n, until_s=4.0):
    """Cruise from rest for ``until_s`` [s] at the law's own speed (the estimate moves with the
    reference) against a steady ``resistance_n``, 5 ms ticks; returns (t, s, ticks where the
    cart was held or boosted)."""
    t, s, flagged = 0.0, 0.0, 0
    while t < until_s:
        t += 0.005
        s += law.s_dot * 0.005
        law.update(t, s, max(law.s_dot, 0.0), resistance_n)
        flagged += bool(law.held or law.boost_n != 0.0)
    return t, s, flagged


def test_a_moving_resisted_cart_gets_the_feedforward_and_a_block_still_holds():
    """Cruising with a steady resistance of 9 N (rolling resistance above the model's): c tends
    to 9 N and the cart is not held. Then blocked at rest (-d = 60 N, s frozen): c decays while
    the boost ramps, b + c never exceeds the margin, the boost reaches the ceiling and the cart
    is held with both zero as without the feed-forward; the e-stop clears c."""
    p = SpeedLawParams()
    law = CartSpeedLaw(p, s_end=5.0)
    t, s, flagged = _cruise_against(law, 9.0)
    assert flagged == 0               # never held, never boosted
    assert law.resistance_ff_n == pytest.approx(9.0, abs=0.05)
    t0 = t
    while not law.held and t < t0 + 1.0:
        t += 0.005
        law.update(t, s, 0.0, 60.0)
        assert law.boost_n + law.resistance_ff_n <= p.breakaway_margin_n + 1e-9
    assert law.held and law.boost_n == 0.0 and law.resistance_ff_n == 0.0
    assert t - t0 == pytest.approx(_to_hold(p) - 0.011, abs=0.011)
    law.stop(t)
    assert law.resistance_ff_n == 0.0


def test_an_impact_does_not_raise_the_feedforward():
    """Cruising against 9 N, then an impact on an obstacle (the measured push beyond the plan by
    the margin, -d = 150 N, the estimate still moving): from the impact's tick on c stays at
    its value before it (the hold episode freezes it), and it is zero once the cart is held."""
    p = SpeedLawParams()
    law = CartSpeedLaw(p, s_end=5.0)
    t, s, _ = _cruise_against(law, 9.0)
    c0 = law.resistance_ff_n
    assert c0 == pytest.approx(9.0, abs=0.05)
    t0 = t
    while not law.held and t < t0 + 1.0:
        t += 0.005
        law.update(t, s, 0.1, 150.0, push_excess_n=p.breakaway_margin_n + 100.0)
        assert law.resistance_ff_n <= c0 + 1e-12
    assert law.held and law.resistance_ff_n == 0.0
    assert t - t0 == pytest.approx(p.hold_time_s, abs=0.011)
