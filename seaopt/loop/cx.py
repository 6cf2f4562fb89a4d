"""Complex numbers as ``(re, im)`` pairs of CasADi expressions.

CasADi has no complex type; this tiny value class carries real and imaginary
parts through the closed-loop formulas of :mod:`seaopt.loop.responses`, so the
formulas are written once for numpy and for CasADi.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["Cx"]


@dataclass(frozen=True)
class Cx:
    """A complex value ``re + 1j * im`` with real parts of any arithmetic type."""

    re: Any
    im: Any

    @staticmethod
    def lift(x: Any) -> Cx:
        """``x`` as a :class:`Cx` (real scalars get a zero imaginary part)."""
        return x if isinstance(x, Cx) else Cx(x, 0.0 * x)

    def __add__(self, other: Any) -> Cx:
        o = Cx.lift(other)
        return Cx(self.re + o.re, self.im + o.im)

    __radd__ = __add__

    def __sub__(self, other: Any) -> Cx:
        o = Cx.lift(other)
        return Cx(self.re - o.re, self.im - o.im)

    def __rsub__(self, other: Any) -> Cx:
        return Cx.lift(other) - self

    def __neg__(self) -> Cx:
        return Cx(-self.re, -self.im)

    def __mul__(self, other: Any) -> Cx:
        if not isinstance(other, Cx):
            return Cx(self.re * other, self.im * other)
        return Cx(self.re * other.re - self.im * other.im, self.re * other.im + self.im * other.re)

    __rmul__ = __mul__

    def __truediv__(self, other: Any) -> Cx:
        if not isinstance(other, Cx):
            return Cx(self.re / other, self.im / other)
        den = other.re * other.re + other.im * other.im
        return Cx(
            (self.re * other.re + self.im * other.im) / den,
            (self.im * other.re - self.re * other.im) / den,
        )

    def __rtruediv__(self, other: Any) -> Cx:
        return Cx.lift(other) / self

    def abs2(self) -> Any:
        """Squared magnitude ``re^2 + im^2`` (smooth, unlike ``abs``)."""
        return self.re * self.re + self.im * self.im
