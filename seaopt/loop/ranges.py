"""Allowed values of seaopt's physical parameters, and the checks that name the offending field.

- :class:`ParamRange` - a closed interval ``[lo, hi]`` with its unit (and, optionally, 0 besides);
  its :meth:`~ParamRange.check` raises a :class:`~seaopt.errors.ValidationError` naming the field
  and the range;
- :data:`PLANT_RANGES`, :data:`LOAD_RANGES`, :data:`LOAD_TIME_CONSTANT_MAX` - the ranges of
  :class:`seaopt.loop.model.SEAParams` and :class:`seaopt.loop.model.Load` (docs/ranges.md: the
  published actuators widened by three decades, cut where the exact metrics and python-control
  disagree);
- :func:`check_positive`, :func:`check_nonnegative` - the same kind of message for a quantity
  without a range of its own (a sample time, a duration);
- :func:`short` - a range end as the messages print it; :data:`ROUNDING` - the relative slack
  on a range's ends.

Values are in SI units; each range carries its unit. :mod:`seaopt.loop.model` re-exports every
name here, so ``from seaopt.loop.model import PLANT_RANGES`` keeps working.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ValidationError

__all__ = [
    "ROUNDING",
    "short",
    "check_positive",
    "check_nonnegative",
    "ParamRange",
    "PLANT_RANGES",
    "LOAD_RANGES",
    "LOAD_TIME_CONSTANT_MAX",
]

#: relative slack [-] on the ends of a :class:`ParamRange`: a value that is an end up to rounding
#: (``exp(log(1e6))``, say, from a solver working in ``log w_c``) is that end
ROUNDING = 1e-12


def short(x: float) -> str:
    """``x`` as the range messages print it: powers of ten beyond 1e+-3 as ``1e8``, else ``%g``.

    Examples
    --------
    >>> [short(v) for v in (1e8, 1e5, 1e-3, 1e-5, 0.01, 20.0, 1500.0, 0.0)]
    ['1e8', '1e5', '1e-3', '1e-5', '0.01', '20', '1500', '0']
    """
    mantissa, _, exponent = f"{x:e}".partition("e")
    if abs(float(mantissa)) == 1.0 and abs(int(exponent)) >= 3:
        return f"{'-' if x < 0 else ''}1e{int(exponent)}"
    mantissa, _, exponent = f"{x:g}".partition("e")
    return f"{mantissa}e{int(exponent)}" if exponent else mantissa


def _check_finite(owner: str, name: str, value: float, allowed: str = "") -> None:
    where = f" ({allowed})" if allowed else ""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
        raise ValidationError(f"`{owner}.{name}` must be a real number{where}, got {value!r}")
    if not math.isfinite(value):
        raise ValidationError(f"`{owner}.{name}` must be finite{where}, got {value!r}")


def check_positive(owner: str, name: str, value: float, unit: str) -> None:
    """Raise :class:`ValidationError` unless ``value`` is finite and > 0."""
    _check_finite(owner, name, value)
    if value <= 0.0:
        raise ValidationError(f"`{owner}.{name}` must be positive ({unit}), got {value!r}")


def check_nonnegative(owner: str, name: str, value: float, unit: str) -> None:
    """Raise :class:`ValidationError` unless ``value`` is finite and >= 0."""
    _check_finite(owner, name, value)
    if value < 0.0:
        raise ValidationError(f"`{owner}.{name}` must be >= 0 ({unit}), got {value!r}")


@dataclass(frozen=True)
class ParamRange:
    """Allowed values of one parameter: the closed interval ``[lo, hi]`` in ``unit``, and 0 if ``zero``.

    The ranges of seaopt's parameters and the measurements behind them are in docs/ranges.md.

    Attributes
    ----------
    lo, hi : float
        Smallest and largest allowed value (``lo = 0``: 0 is in the interval).
    unit : str
        Unit of the values (``"-"``: dimensionless).
    zero : bool
        0 is allowed besides ``[lo, hi]`` with ``lo > 0``: the term can be switched off, but a
        tiny positive value is refused (it makes the polynomials near-degenerate).

    Examples
    --------
    >>> str(ParamRange(1e-2, 1e6, "N m s/rad", zero=True))
    '0 or in [0.01, 1e6] N m s/rad'
    >>> ParamRange(1.0, 1e8, "N m/rad").check("plant", "k_g", 1e300)
    Traceback (most recent call last):
    ...
    seaopt.errors.ValidationError: `plant.k_g` must be in [1, 1e8] N m/rad, got 1e+300
    """

    lo: float
    hi: float
    unit: str
    zero: bool = False

    def __str__(self) -> str:
        interval = f"[{short(self.lo)}, {short(self.hi)}]" + ("" if self.unit == "-" else f" {self.unit}")
        return f"0 or in {interval}" if self.zero else f"in {interval}"

    def contains(self, value: float) -> bool:
        """Whether the finite number ``value`` is allowed (ends up to rounding)."""
        if value == 0.0 and (self.zero or self.lo == 0.0):
            return True
        return self.lo * (1.0 - ROUNDING) <= value <= self.hi * (1.0 + ROUNDING)

    def check(self, owner: str, name: str, value: Any, why: str = "") -> None:
        """Raise :class:`ValidationError` naming ```owner.name``` and this range unless ``value`` is in it.

        ``why``, if given, is appended to the message in parentheses (where the range comes from).
        """
        because = f" ({why})" if why else ""
        _check_finite(owner, name, value, str(self))
        if value < 0.0 or (value == 0.0 and not self.contains(0.0)):
            sign = ">= 0" if self.contains(0.0) else "positive"
            raise ValidationError(f"`{owner}.{name}` must be {sign} ({self}), got {value!r}{because}")
        if not self.contains(value):
            raise ValidationError(f"`{owner}.{name}` must be {self}, got {value!r}{because}")


#: Allowed value of every :class:`SEAParams` field (docs/ranges.md): the span of the published
#: actuators (those behind problems/catalogue, lumped) widened by three decades each way and rounded
#: out to powers of ten, then cut where the exact metrics and python-control disagree.
PLANT_RANGES: dict[str, ParamRange] = {
    "n": ParamRange(1e-2, 1e6, "-"),  # informational; published 50 ... 160
    "k_tau": ParamRange(1e-5, 1e2, "N m/A"),  # informational; published 0.0236 ... 0.078
    "I_m": ParamRange(1e-5, 1e3, "kg m^2"),  # published 0.0295 ... 2.21; at 1e4 the DC gains disagree
    "d_m": ParamRange(0.0, 1e4, "N m s/rad"),  # published 0.86 ... 8.8; agree up to 1e8
    "d_mg": ParamRange(1e-2, 1e6, "N m s/rad", zero=True),  # published 80 ... 300; (0, 1e-5] disagree
    "d_gl": ParamRange(1e-2, 1e4, "N m s/rad", zero=True),  # published 0; (0, 1e-4] disagree
    "k_g": ParamRange(1.0, 1e8, "N m/rad"),  # published 6700 ... 32000; agree 0.056 ... 1e11
    "k_b": ParamRange(1.0, 1e6, "N m/rad"),  # published 5714 ... 21000; at 1e7 the DC gains disagree
    "d_cm": ParamRange(0.0, 1e4, "N m"),  # simulation only; published 3.54
}

#: Allowed values of the :class:`Load` fields (docs/ranges.md); with ``d_l > 0`` see also
#: :data:`LOAD_TIME_CONSTANT_MAX`.
LOAD_RANGES: dict[str, ParamRange] = {
    "I_l": ParamRange(1e-5, 1e5, "kg m^2"),  # catalogue 0.004 ... 75; below 3e-6 the margins disagree
    "d_l": ParamRange(0.0, 1e4, "N m s/rad"),  # agree up to 1e9
}

#: Longest friction time constant ``(I_l + I_m) / d_l`` [s] of a load with ``d_l > 0``: a slower
#: load mode lies below the 1e-3 rad/s where the exact metrics start, its DC limit (held load)
#: and the response in range (free load) then disagree
LOAD_TIME_CONSTANT_MAX = 1e3
