"""Relative-degree design of the first input (2.33)-(2.41) and its Hurwitz conditions (2.38)-(2.39).

The reference projection gamma(x) = y_1(x) is the first output; the virtual time T(x) = v^-1(gamma(x))
has relative degree r, with xi_i = L_f^{i-1} T (2.36):

    xi_1' = xi_2, ..., xi_r' = b(x) + a_1(x) u_1 + ... + a_m(x) u_m,   a_1 != 0.

The feedback (2.37), with the erratum of docs/errata.md#eq-2-37 (the printed form has u_1 on both sides):

    u_1 = [-b - sum_{j>=2} a_j u_j + c_r + k_1 (xi_1 - t) + k_2 (xi_2 - 1) + sum_{i>=3} k_i xi_i] / a_1,

c_r = 1 when r = 1 (then xi_1' = 1 + k_1 (xi_1 - t)), else 0. The closed loop (2.40) is a chain of
integrators with characteristic polynomial s^r - k_r s^{r-1} - ... - k_1 (2.38, must be Hurwitz); after
t -> T(x) the first state is gone and s^{r-1} - k_r s^{r-2} - ... - k_2 must be Hurwitz (2.39). The
k's are therefore negative. Chapter 3's (3.2) is this law with r = 1, k_1 = -1.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .errors import NotHurwitz, SizeMismatch


def characteristic_polynomial(k: Sequence[float]) -> np.ndarray:
    """Coefficients (highest power first) of s^r - k_r s^{r-1} - ... - k_1, (2.38).

    Args:
        k: gains (k_1, ..., k_r), shape (r,).

    Returns:
        (r + 1,) coefficients [1, -k_r, ..., -k_1].
    """
    k = np.asarray(k, dtype=float)
    return np.concatenate(([1.0], -k[::-1]))


def is_hurwitz(coeffs: Sequence[float]) -> bool:
    """True when every root of the polynomial ``coeffs`` (highest power first) has Re < 0."""
    c = np.asarray(coeffs, dtype=float)
    if c.size <= 1:
        return True
    if c[0] == 0.0:
        return False
    return bool(np.all(np.real(np.roots(c)) < 0.0))


def check_relative_degree_gains(k: Sequence[float]) -> None:
    """Check (2.38) and, for r > 1, (2.39); raise :class:`NotHurwitz` saying which fails.

    Args:
        k: gains (k_1, ..., k_r) of (2.37), shape (r,), r >= 1.
    """
    k = np.asarray(k, dtype=float)
    if k.ndim != 1 or k.size < 1 or not np.all(np.isfinite(k)):
        raise NotHurwitz(f'gains must be a non-empty finite vector (k_1..k_r), got {k.tolist()}')
    p = characteristic_polynomial(k)
    if not is_hurwitz(p):
        raise NotHurwitz(
            f'(2.38): s^{k.size} - k_r s^(r-1) - ... - k_1 with k = {k.tolist()} has roots '
            f'{np.round(np.roots(p), 4).tolist()}, not all in Re < 0 (for r = 1: k_1 < 0)')
    if k.size > 1:
        p2 = characteristic_polynomial(k[1:])
        if not is_hurwitz(p2):
            raise NotHurwitz(
                f'(2.39): s^{k.size - 1} - k_r s^(r-2) - ... - k_2 with k = {k.tolist()} has roots '
                f'{np.round(np.roots(p2), 4).tolist()}, not all in Re < 0')


def gains_from_poles(poles: Sequence[complex]) -> np.ndarray:
    """Gains (k_1, ..., k_r) whose polynomial s^r - k_r s^{r-1} - ... - k_1 has roots ``poles``.

    Also the gains (a_1, a_2, a_3) of the companion matrix A in (3.10): its characteristic
    polynomial is s^3 - a_3 s^2 - a_2 s - a_1.

    Args:
        poles: closed-loop poles; complex ones must come in conjugate pairs.

    Raises:
        NotHurwitz: a pole has Re >= 0, or the set is not closed under conjugation.
    """
    poles = np.asarray(poles, dtype=complex)
    if poles.size == 0:
        raise NotHurwitz('need at least one pole')
    if np.any(poles.real >= 0.0):
        raise NotHurwitz(f'poles {poles.tolist()} must all have negative real part')
    c = np.poly(poles)
    if np.max(np.abs(c.imag)) > 1e-9 * max(1.0, np.max(np.abs(c.real))):
        raise NotHurwitz(f'poles {poles.tolist()} are not closed under complex conjugation')
    c = c.real
    return -c[1:][::-1].copy()


def relative_degree_u1(a: Sequence[float], b: float, xi: Sequence[float], t: float,
                       k: Sequence[float], u_rest: Sequence[float] = ()) -> float:
    """First input u_1 of (2.37) (corrected, docs/errata.md#eq-2-37).

    Args:
        a: (a_1, ..., a_m) of (2.36), a_1 != 0.
        b: b(x) of (2.36).
        xi: (xi_1, ..., xi_r), xi_1 = T(x) [s], xi_2 = T' [-], ...
        t: time [s] (the non-time law passes t = T(x)).
        k: gains (k_1, ..., k_r), checked with :func:`check_relative_degree_gains`.
        u_rest: (u_2, ..., u_m).

    Returns:
        u_1.
    """
    a = np.asarray(a, dtype=float)
    xi = np.asarray(xi, dtype=float)
    k = np.asarray(k, dtype=float)
    r = k.size
    if xi.size != r:
        raise SizeMismatch(f'xi has {xi.size} entries, the gains {r}')
    if a[0] == 0.0:
        raise ZeroDivisionError('a_1(x) = 0: the reference projection has no relative degree here')
    acc = -b - float(np.dot(a[1:], np.asarray(u_rest, dtype=float)))
    acc += 1.0 if r == 1 else 0.0          # c_r
    acc += k[0] * (xi[0] - t)
    if r >= 2:
        acc += k[1] * (xi[1] - 1.0)
    if r >= 3:
        acc += float(np.dot(k[2:], xi[2:]))
    return acc / a[0]
