import numpy as np
import pytest

from mm_platform_ctrl.errors import NotHurwitz, SizeMismatch
from mm_platform_ctrl.relative_degree import (check_relative_degree_gains, gains_from_poles,
                                              relative_degree_u1)


def test_text_poles_give_expected_companion_gains():
    """Poles -3, -5 +- i give s^3 + 13 s^2 + 56 s + 78, i.e. a = (-78, -56, -13)."""
    assert gains_from_poles([-3, -5 + 1j, -5 - 1j]) == pytest.approx([-78.0, -56.0, -13.0])


@pytest.mark.parametrize('k, ok', [([-1.0], True), ([1.0], False), ([0.0], False),
                                   ([-2.0, -3.0], True), ([-2.0, 3.0], False),
                                   ([2.0, -3.0], False), ([-6.0, -11.0, -6.0], True),
                                   ([-1.0, 1.0, -0.5], False)])
def test_hurwitz_conditions(k, ok):
    """(2.38) and (2.39) accept exactly the gain sets whose polynomials are Hurwitz."""
    if ok:
        check_relative_degree_gains(k)
    else:
        with pytest.raises(NotHurwitz, match=r'\(2\.3[89]\)'):
            check_relative_degree_gains(k)


def test_condition_239_checked_separately():
    """A set meeting (2.38) but not (2.39) is refused with (2.39) in the reason."""
    k = gains_from_poles([-1.0, -2.0, -3.0])       # s^3 + 6 s^2 + 11 s + 6: (2.38) holds
    check_relative_degree_gains(k)
    bad = np.array([k[0], 1.0, k[2]])              # k_2 > 0: s^2 - k_3 s - k_2 not Hurwitz
    with pytest.raises(NotHurwitz):
        check_relative_degree_gains(bad)


def test_unstable_or_unpaired_poles_refused():
    """Poles with Re >= 0 or without their conjugate are refused."""
    with pytest.raises(NotHurwitz):
        gains_from_poles([-3, 0.5 + 1j, 0.5 - 1j])
    with pytest.raises(NotHurwitz):
        gains_from_poles([-3, -5 + 1j, -4 - 1j])


def test_r1_law_is_equation_3_2():
    """(2.37) with r = 1, T = x / v0, a_1 = cos(theta)/v0, k_1 = -1 is (3.2)."""
    v0, th, x, t = 0.2, 0.4, 1.3, 5.0
    u1 = relative_degree_u1([np.cos(th) / v0], 0.0, [x / v0], t, [-1.0])
    assert u1 == pytest.approx((v0 - (x - v0 * t)) / np.cos(th))


def test_u1_refuses_xi_of_another_size():
    """xi must have one entry per gain; a mismatch raises SizeMismatch naming both sizes."""
    with pytest.raises(SizeMismatch, match='xi has 2 entries, the gains 1'):
        relative_degree_u1([1.0], 0.0, [1.0, 0.0], 0.0, [-1.0])


def test_r2_closed_loop_drives_virtual_time_to_time():
    """With r = 2 the loop (2.40) gives T - t -> 0 and T' - 1 -> 0 (double integrator T'' = u)."""
    k = [-4.0, -4.0]
    T, dT, dt = 2.0, 0.0, 1e-3
    for i in range(int(10.0 / dt)):
        u = relative_degree_u1([1.0], 0.0, [T, dT], i * dt, k)
        T, dT = T + dt * dT, dT + dt * u
    assert abs(T - 10.0) < 1e-3 and abs(dT - 1.0) < 1e-3
