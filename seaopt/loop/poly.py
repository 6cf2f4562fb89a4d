"""Polynomial helpers that work on plain floats and on CasADi symbols alike.

Coefficients are Python lists, highest power first (numpy's convention). The
functions use only ``+`` and ``*`` so that one definition of a polynomial
serves the numpy, CasADi and rational evaluators.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["polymul", "polyadd", "polyscale", "polyval", "strip_origin", "strip_leading", "real_coeffs",
           "Leading", "Rational"]

Coeffs = list[Any]


def polymul(*polys: Sequence[Any]) -> Coeffs:
    """Product of polynomials given as coefficient sequences (highest first)."""
    out: Coeffs = [1.0]
    for p in polys:
        prod: Coeffs = [0.0] * (len(out) + len(p) - 1)
        for i, a in enumerate(out):
            for j, b in enumerate(p):
                prod[i + j] = prod[i + j] + a * b
        out = prod
    return out


def polyadd(*polys: Sequence[Any]) -> Coeffs:
    """Sum of polynomials given as coefficient sequences (highest first)."""
    n = max(len(p) for p in polys)
    out: Coeffs = [0.0] * n
    for p in polys:
        offset = n - len(p)
        for i, c in enumerate(p):
            out[offset + i] = out[offset + i] + c
    return out


def polyscale(p: Sequence[Any], k: Any) -> Coeffs:
    """Polynomial ``k * p``."""
    return [k * c for c in p]


def polyval(p: Sequence[Any], s: Any) -> Any:
    """Evaluate ``p`` at ``s`` by Horner's rule (``s`` may be an array or a symbol pair)."""
    acc: Any = p[0]
    for c in p[1:]:
        acc = acc * s + c
    return acc


def strip_origin(p: Sequence[Any]) -> Coeffs:
    """Divide ``p`` by ``s``; its constant coefficient must be exactly zero.

    Raises
    ------
    ValueError
        If the constant coefficient is a number other than zero.
    """
    last = p[-1]
    if isinstance(last, (int, float, np.floating)) and last != 0.0:
        raise ValueError(f"polynomial has no root at the origin (constant term {last!r})")
    return list(p[:-1])


def strip_leading(p: Sequence[Any]) -> Coeffs:
    """``p`` without its leading exact zeros (numbers equal to 0, structurally zero CasADi expressions)."""
    k = 0
    while k < len(p) - 1 and _is_zero(p[k]):
        k += 1
    return list(p[k:])


def real_coeffs(p: Sequence[Any]) -> np.ndarray:
    """Coefficients as a float array with leading exact zeros removed."""
    arr = np.asarray([float(c) for c in p], dtype=float)
    nz = np.flatnonzero(arr)
    return arr[nz[0]:] if nz.size else np.zeros(1)


def _is_zero(c: Any) -> bool:
    """Exact zero: a number equal to 0, or a CasADi expression that is structurally zero."""
    if isinstance(c, (int, float, np.floating)):
        return c == 0.0
    is_zero = getattr(c, "is_zero", None)
    return bool(is_zero()) if callable(is_zero) else False


class Leading:
    """Leading term ``coef * s^order`` of a function at ``s = 0`` (a Laurent leading term).

    The closed-loop formulas are evaluated on these values to get exact DC
    limits: a free load makes the plant, ``1 - Q`` and ``D`` vanish like
    ``s``, and the orders cancel where the values would give 0/0. Works on
    floats and on CasADi symbols (structural zeros decide the order).

    Sums of terms of equal order whose coefficients cancel exactly would need
    the next order; the formulas of :mod:`seaopt.loop.responses` are arranged so
    that this never happens, and a numeric cancellation raises.
    """

    __slots__ = ("coef", "order")

    def __init__(self, coef: Any, order: float) -> None:
        self.coef = coef
        self.order = order

    @staticmethod
    def of_polynomial(p: Sequence[Any]) -> Leading:
        """Leading term of a polynomial (coefficients highest power first).

        The zero polynomial has order ``inf`` (it vanishes faster than any power).
        """
        for k, c in enumerate(reversed(list(p))):
            if not _is_zero(c):
                return Leading(c, k)
        return Leading(0.0, math.inf)

    @staticmethod
    def ratio(num: Sequence[Any], den: Sequence[Any]) -> Leading:
        """Leading term of ``num / den``."""
        return Leading.of_polynomial(num) / Leading.of_polynomial(den)

    @staticmethod
    def lift(x: Any) -> Leading:
        """``x`` as a :class:`Leading` (a nonzero constant has order 0)."""
        return x if isinstance(x, Leading) else Leading(x, 0)

    def __add__(self, other: Any) -> Leading:
        o = Leading.lift(other)
        if self.order != o.order:
            return self if self.order < o.order else o
        coef = self.coef + o.coef
        if _is_zero(coef):
            raise ArithmeticError("leading terms cancel at s = 0; the limit needs a higher order")
        return Leading(coef, self.order)

    __radd__ = __add__

    def __neg__(self) -> Leading:
        return Leading(-self.coef, self.order)

    def __sub__(self, other: Any) -> Leading:
        return self + (-Leading.lift(other))

    def __rsub__(self, other: Any) -> Leading:
        return Leading.lift(other) - self

    def __mul__(self, other: Any) -> Leading:
        o = Leading.lift(other)
        if math.isinf(self.order) or math.isinf(o.order):
            return Leading(0.0, math.inf)
        return Leading(self.coef * o.coef, self.order + o.order)

    __rmul__ = __mul__

    def __truediv__(self, other: Any) -> Leading:
        o = Leading.lift(other)
        if math.isinf(o.order):
            raise ZeroDivisionError("division by an identically zero function")
        if math.isinf(self.order):
            return self
        return Leading(self.coef / o.coef, self.order - o.order)

    def __rtruediv__(self, other: Any) -> Leading:
        return Leading.lift(other) / self

    def limit(self) -> Any:
        """``lim_{s -> 0}``: 0 for positive order, the coefficient at order 0, signed inf below."""
        if self.order > 0:
            return 0.0
        if self.order == 0:
            return self.coef
        return float(np.copysign(np.inf, float(self.coef)))


class Rational:
    """A ratio of polynomials ``num / den`` (coefficients highest power first), exact arithmetic.

    Evaluating a map of :mod:`seaopt.loop.responses` on these values gives its numerator and
    denominator without writing them out by hand. Common factors are not cancelled, so degrees
    grow with every sum; signs on the ``j w`` axis are unaffected (a common factor ``F`` adds
    ``|F(j w)|^2 >= 0``).
    """

    __slots__ = ("num", "den")

    def __init__(self, num: Sequence[Any], den: Sequence[Any] = (1.0,)) -> None:
        self.num, self.den = list(num), list(den)

    @staticmethod
    def ratio(num: Sequence[Any], den: Sequence[Any]) -> Rational:
        """``num / den`` as a :class:`Rational`."""
        return Rational(num, den)

    @staticmethod
    def lift(x: Any) -> Rational:
        """``x`` as a :class:`Rational` (a constant has denominator 1)."""
        return x if isinstance(x, Rational) else Rational([x])

    def __add__(self, other: Any) -> Rational:
        o = Rational.lift(other)
        if self.den == o.den:
            return Rational(polyadd(self.num, o.num), self.den)
        return Rational(polyadd(polymul(self.num, o.den), polymul(o.num, self.den)), polymul(self.den, o.den))

    __radd__ = __add__

    def __neg__(self) -> Rational:
        return Rational(polyscale(self.num, -1.0), self.den)

    def __sub__(self, other: Any) -> Rational:
        return self + (-Rational.lift(other))

    def __rsub__(self, other: Any) -> Rational:
        return Rational.lift(other) - self

    def __mul__(self, other: Any) -> Rational:
        o = Rational.lift(other)
        return Rational(polymul(self.num, o.num), polymul(self.den, o.den))

    __rmul__ = __mul__

    def __truediv__(self, other: Any) -> Rational:
        o = Rational.lift(other)
        return Rational(polymul(self.num, o.den), polymul(self.den, o.num))

    def __rtruediv__(self, other: Any) -> Rational:
        return Rational.lift(other) / self
