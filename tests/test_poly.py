"""Polynomial helpers and the exact DC limits of :class:`seaopt.loop.poly.Leading`."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from seaopt.loop.poly import (
    Leading,
    polyadd,
    polymul,
    polyscale,
    polyval,
    real_coeffs,
    strip_leading,
    strip_origin,
)

# Coefficient lists, highest power first; lengths 1..5 so that padding is exercised.
POLYS = [
    [3.0],
    [1.0, -2.0],
    [2.5, 0.0, -1.0],
    [0.5, 1.5, -3.0, 7.0],
    [1e-3, 2.0, 0.0, 4e3, 5714.0],
]


@pytest.mark.parametrize("p", POLYS)
@pytest.mark.parametrize("q", POLYS)
def test_polymul_matches_numpy(p, q):
    # reference: numpy.polymul
    assert_allclose(polymul(p, q), np.polymul(p, q), rtol=1e-15, atol=0.0)


def test_polymul_of_several_factors_matches_chained_numpy():
    # reference: numpy.polymul applied pairwise
    expected = np.polymul(np.polymul(POLYS[1], POLYS[2]), POLYS[3])
    assert_allclose(polymul(POLYS[1], POLYS[2], POLYS[3]), expected, rtol=1e-15, atol=0.0)


def test_polymul_of_nothing_is_one():
    assert polymul() == [1.0]


@pytest.mark.parametrize("p", POLYS)
@pytest.mark.parametrize("q", POLYS)
def test_polyadd_matches_numpy(p, q):
    # reference: numpy.polyadd (pads the shorter polynomial at the high-power end)
    assert_allclose(polyadd(p, q), np.polyadd(p, q), rtol=1e-15, atol=0.0)


def test_polyadd_of_three_matches_numpy():
    expected = np.polyadd(np.polyadd(POLYS[0], POLYS[4]), POLYS[2])
    assert_allclose(polyadd(POLYS[0], POLYS[4], POLYS[2]), expected, rtol=1e-15, atol=0.0)


def test_polyscale():
    assert_allclose(polyscale(POLYS[3], -2.0), -2.0 * np.asarray(POLYS[3]), rtol=0.0, atol=0.0)


@pytest.mark.parametrize("p", POLYS)
def test_polyval_matches_numpy_on_complex_grid(p):
    # reference: numpy.polyval at s = j omega and at real points
    s = np.concatenate([1j * np.logspace(-2, 4, 25), np.linspace(-3.0, 3.0, 7)])
    assert_allclose(polyval(p, s), np.polyval(p, s), rtol=1e-13, atol=1e-300)


def test_polyval_on_scalar():
    # 0.5 s^3 + 1.5 s^2 - 3 s + 7 at s = 2: 4 + 6 - 6 + 7 = 11 (by hand)
    assert_allclose(polyval(POLYS[3], 2.0), 11.0, rtol=1e-15, atol=0.0)


def test_real_coeffs_strips_leading_exact_zeros():
    assert_allclose(real_coeffs([0.0, -0.0, 1.0, 0.0, 2.0]), [1.0, 0.0, 2.0], rtol=0.0, atol=0.0)
    assert_allclose(real_coeffs([0.0, 0.0]), [0.0], rtol=0.0, atol=0.0)


def test_strip_leading_keeps_symbolic_coefficients_and_drops_exact_zeros():
    import casadi as ca

    k = ca.SX.sym("k")
    assert strip_leading([0.0, -0.0, 2.0, 0.0]) == [2.0, 0.0]
    assert strip_leading([0.0, 0.0]) == [0.0]  # the zero polynomial keeps one coefficient
    assert [str(c) for c in strip_leading([ca.SX(0), k, 1.0])] == ["k", "1.0"]
    assert len(strip_leading([k - k, k])) == 1  # structurally zero (CasADi simplifies k - k)


def test_strip_origin_divides_by_s():
    assert strip_origin([1.0, 2.0, 0.0]) == [1.0, 2.0]


@pytest.mark.parametrize("p", [[1.0, 2.0], [1.0, 0.0, 1e-300], [5.0]])
def test_strip_origin_rejects_nonzero_constant(p):
    with pytest.raises(ValueError, match="no root at the origin"):
        strip_origin(p)


# (num, den, limit at s -> 0); all derived by hand in this table.
LIMITS = [
    ([1.0, 0.0], [1.0, 0.0], 1.0),  # s / s
    ([1.0, 0.0, 0.0], [1.0, 0.0], 0.0),  # s^2 / s
    ([1.0, 0.0], [1.0, 0.0, 0.0], math.inf),  # s / s^2
    ([-1.0, 0.0], [1.0, 0.0, 0.0], -math.inf),  # -s / s^2
    ([1.0, 0.0], [-2.0, 0.0, 0.0], -math.inf),  # s / (-2 s^2)
    ([3.0, 2.0, 0.0], [1.0, 4.0, 0.0], 0.5),  # (3 s + 2) s / ((s + 4) s)
    ([1.0, 2.0], [1.0, 4.0], 0.5),  # no singularity
    ([1.0, 0.0, 0.0, 0.0], [2.0, 7.0, 0.0, 0.0], 0.0),  # s^3 / (s^2 (2 s + 7))
    ([1.0, 6.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], math.inf),  # s^2 (s + 6) / s^3
]


@pytest.mark.parametrize(("num", "den", "limit"), LIMITS)
def test_limit_at_origin(num, den, limit):
    value = Leading.ratio(num, den).limit()
    if math.isinf(limit):
        assert value == limit
    else:
        assert_allclose(value, limit, rtol=1e-15, atol=0.0)


def test_limit_through_arithmetic_keeps_exact_zeros():
    # (1 - Q) / (s P) with Q = 1 / (s + 1) written as 1 - Q = s / (s + 1), P = 1 / (s + 2) -> 2
    one_minus_q = Leading.ratio([1.0, 0.0], [1.0, 1.0])
    p = Leading.ratio([1.0], [1.0, 2.0])
    s = Leading.ratio([1.0, 0.0], [1.0])
    assert_allclose((one_minus_q / (s * p)).limit(), 2.0, rtol=1e-15, atol=0.0)
    # s / (1 - Q) = s (s + 1) / s -> 1, the DOB integrator cancelled exactly
    assert_allclose((s / one_minus_q).limit(), 1.0, rtol=1e-15, atol=0.0)
    # sums of different orders keep the lower one
    assert (s + p).order == 0 and (s + p).limit() == 0.5


def test_cancelling_leading_terms_raise():
    # 1 - 1/(s + 1): the constants cancel, so the limit needs the next order; never guess it
    with pytest.raises(ArithmeticError):
        (1.0 - Leading.ratio([1.0], [1.0, 1.0])).limit()


def test_limit_of_zero_function_is_zero():
    assert Leading.ratio([0.0], [1.0, 1.0]).limit() == 0.0
    assert (Leading.ratio([0.0], [1.0]) * Leading.ratio([1.0], [1.0, 0.0])).limit() == 0.0


def test_limit_with_zero_denominator_raises():
    with pytest.raises(ZeroDivisionError):
        Leading.ratio([1.0], [0.0, 0.0]).limit()


def test_leading_terms_of_casadi_symbols():
    import casadi as ca

    x = ca.SX.sym("x")
    lead = Leading.ratio([x, 0.0 * x], [1.0, 2.0])  # x s / (s + 2): structural zero at s^0
    assert lead.order == 1
    lead = Leading.ratio([1.0, x], [1.0, 2.0])
    assert lead.order == 0 and str(lead.limit()) == "(x/2)"
