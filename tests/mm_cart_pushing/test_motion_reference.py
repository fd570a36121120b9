"""motion_reference.py: the speed law of s (ramp, end, held back, retry)."""
import pytest

from mm_cart_pushing.errors import InvalidCartParameter
from mm_cart_pushing.motion_reference import CartSpeedLaw, SpeedLawParams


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
    """An external force resisting the push by more than hold_force_n while s does not advance,
    for hold_time_s: held, s_dot reaches 0 within 0.5 s after that; after retry_after_s it rises
    again."""
    p = SpeedLawParams()
    law = CartSpeedLaw(p, s_end=5.0)
    _run(law, 0.0, 2.0, 0.5, 0.1, 10.0)          # cruising
    _run(law, 2.0, 2.0 + p.hold_time_s + 0.01, 0.6, 0.0, 40.0)
    assert law.held
    _run(law, law._t, law._t + 0.5, 0.6, 0.0, 40.0)
    assert law.s_dot == 0.0
    _run(law, law._t, 2.0 + p.hold_time_s + p.retry_after_s + 0.2, 0.6, 0.0, 0.0)
    assert not law.held and law.s_dot > 0.0


def test_a_retry_is_slow_and_is_held_again_as_soon_as_it_is_resisted():
    """After retry_after_s held, a resistance above hold_force_n without progress holds it again
    while s_dot is still below a fifth of the nominal rate (the retry's first 0.11 s); the next
    retry, unresisted, rises only to retry_rate_mps until s has gained retry_free_m, then the
    retry ends and s_dot goes on to the nominal rate."""
    p = SpeedLawParams()
    law = CartSpeedLaw(p, s_end=5.0)
    _run(law, 0.0, 2.0, 0.5, 0.1, 10.0)
    _run(law, 2.0, 2.0 + p.hold_time_s + 0.01, 0.6, 0.0, 40.0)
    assert law.held
    _run(law, law._t, law._held_at + p.retry_after_s + 0.005, 0.6, 0.0, 0.0)
    assert law.retrying and not law.held
    _run(law, law._t, law._t + p.hold_time_s + 0.01, 0.6, 0.0, 1.5 * p.hold_force_n)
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
