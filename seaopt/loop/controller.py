"""Feedforward + PD + disturbance-observer controller (formulation.md section 2).

    u_c  = lambda r + K_p (r - y_m) - K_d s y_m
    dhat = Q (P_n^-1 y_m - u)
    u    = u_c - dhat

``Q`` is a unit-DC-gain low-pass of cut-off ``omega_c``. Its polynomials are
written with ``+`` and ``*`` only, so ``omega_c`` may be a CasADi symbol.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from ..errors import ValidationError
from .model import Actuator, ParamRange
from .poly import Coeffs, real_coeffs

__all__ = [
    "Design",
    "DESIGN_RANGES",
    "KP_MAX",
    "KD_MAX",
    "WC_MIN",
    "WC_MAX",
    "QFilter",
    "BUTTERWORTH2",
    "NO_DOB",
    "relative_degree",
    "check_proper",
    "feedforward_gain",
]

FilterKind = Literal["butterworth", "binomial", "none"]

# The ranges of the tunables (docs/ranges.md): the published designs and bounds (K_p <= 20,
# K_d <= 0.2 s, w_c 105 ... 9100 rad/s) widened, cut where the exact metrics and python-control
# disagree on Table 1 with the other two tunables at the previous design (3, 0.019 s, 105.4 rad/s).

#: largest proportional gain [-]: the cross-check agrees up to 1e5, but the damping rule (K_d <= 1 s)
#: has no solution on Table 1 above K_p = 6500, and a bound of 1e4 makes its fit fail
KP_MAX = 1e3
#: largest derivative gain [s]: at 56 s the DC gain and the spectral abscissa disagree
KD_MAX = 10.0
#: smallest DOB cut-off [rad/s]: the bottom of the exact metrics' range (disagree at 3e-4)
WC_MIN = 1e-3
#: largest DOB cut-off [rad/s]: above, Q's poles near the top of the metrics' range 1e7 rad/s
#: (python-control's bandwidth is lost at 1.8e6)
WC_MAX = 1e6

#: allowed value of every :class:`Design` field
DESIGN_RANGES: dict[str, ParamRange] = {
    "Kp": ParamRange(0.0, KP_MAX, "-"),
    "Kd": ParamRange(0.0, KD_MAX, "s"),
    "wc": ParamRange(WC_MIN, WC_MAX, "rad/s"),
}


@dataclass(frozen=True, kw_only=True)
class Design:
    """Controller tunables, each in its range (:data:`DESIGN_RANGES`, docs/ranges.md).

    Parameters
    ----------
    Kp : float
        Proportional gain on the torque error [-], in [0, 1e3].
    Kd : float
        Derivative gain on the measured torque [s], in [0, 10].
    wc : float
        Cut-off frequency of the DOB filter ``Q`` [rad/s], in [1e-3, 1e6].

    Raises
    ------
    ValidationError
        If a value is not a finite real number in its range; the message names ``design.<field>``.
    """

    Kp: float
    Kd: float
    wc: float

    def __post_init__(self) -> None:
        for name, allowed in DESIGN_RANGES.items():
            allowed.check("design", name, getattr(self, name))

    def as_dict(self) -> dict[str, float]:
        """``{"Kp": ..., "Kd": ..., "wc": ...}``."""
        return {"Kp": self.Kp, "Kd": self.Kd, "wc": self.wc}


@dataclass(frozen=True, kw_only=True)
class QFilter:
    """Shape of the DOB low-pass ``Q(s)``, unit DC gain by construction.

    Parameters
    ----------
    kind : {"butterworth", "binomial", "none"}
        Butterworth ``1 / B_m(s / omega_c)``, binomial ``(omega_c / (s + omega_c))^m``,
        or ``"none"``: ``Q = 0``, the DOB switched off (PD only; requires ``order = 0``).
    order : int
        Filter order ``m`` in [1, 8] (its relative degree); 0 for ``"none"``.

    Examples
    --------
    >>> BUTTERWORTH2.den(100.0)
    [1.0, 141.4213562373095, 10000.0]
    """

    kind: FilterKind = "butterworth"
    order: int = 2

    def __post_init__(self) -> None:
        if self.kind not in ("butterworth", "binomial", "none"):
            raise ValidationError(
                f"`controller.filter` must be 'butterworth', 'binomial' or 'none', got {self.kind!r}"
            )
        if self.kind == "none":
            if self.order != 0:
                raise ValidationError(
                    f"`controller.filter_order` must be 0 with filter 'none', got {self.order!r}"
                )
            return
        if isinstance(self.order, bool) or not isinstance(self.order, int) or not 1 <= self.order <= 8:
            raise ValidationError(
                f"`controller.filter_order` must be an integer in [1, 8], got {self.order!r}"
            )

    def normalised(self) -> list[float]:
        """Denominator of ``Q`` at ``omega_c = 1``, highest power first, constant exactly 1."""
        return list(self._normalised)

    @functools.cached_property
    def _normalised(self) -> tuple[float, ...]:
        # computed once per filter: the evaluators ask for it at every frequency point
        m = self.order
        if self.kind == "none":
            return (1.0,)
        if self.kind == "binomial":
            c = [float(math.comb(m, k)) for k in range(m + 1)]
        else:
            k = np.arange(1, m + 1)
            poles = np.exp(1j * np.pi * (2 * k + m - 1) / (2 * m))
            c = list(np.real(np.poly(poles)))
        c[0], c[-1] = 1.0, 1.0
        return tuple(float(v) for v in c)

    def den(self, wc: Any) -> Coeffs:
        """Denominator of ``Q`` at cut-off ``wc``: ``sum_k c_k wc^k s^(m-k)``."""
        out: Coeffs = []
        power: Any = 1.0
        for c in self._normalised:
            out.append(c * power)
            power = power * wc
        return out

    def num(self, wc: Any) -> Coeffs:
        """Numerator of ``Q``: the denominator's constant term, so ``Q(0) = 1`` exactly."""
        return [0.0] if self.kind == "none" else [self.den(wc)[-1]]

    def complement_num(self, wc: Any) -> Coeffs:
        """Numerator of ``1 - Q`` over the same denominator; its constant term is exactly 0."""
        if self.kind == "none":
            return [1.0]
        d = self.den(wc)
        return d[:-1] + [0.0]

    @property
    def active(self) -> bool:
        """Whether there is a DOB at all (``kind != "none"``)."""
        return self.kind != "none"


BUTTERWORTH2 = QFilter(kind="butterworth", order=2)

#: The DOB switched off: PD + feedforward only (the report's "PD" comparison).
NO_DOB = QFilter(kind="none", order=0)


def relative_degree(num: Any, den: Any) -> int:
    """``deg(den) - deg(num)`` of a rational function with numeric coefficients."""
    return (len(real_coeffs(den)) - 1) - (len(real_coeffs(num)) - 1)


def check_proper(filt: QFilter, act: Actuator) -> None:
    """Reject a ``Q`` whose relative degree makes ``Q P_n^-1`` improper.

    Raises
    ------
    ValidationError
        If ``filt.order`` is below the relative degree of ``P_n``.
    """
    r = relative_degree(act.torque_num, act.den)
    if filt.active and filt.order < r:
        raise ValidationError(
            f"`controller.filter_order` must be >= {r} (the relative degree of P_n) so that Q P_n^-1 is "
            f"proper, got {filt.order}"
        )


def feedforward_gain(act: Actuator) -> float:
    """``lambda = 1 / P_n(0)``: unit nominal DC gain from reference to torque."""
    return float(act.den[-1]) / float(act.torque_num[-1])
