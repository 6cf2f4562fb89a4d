"""The DOB's mixed-sensitivity problem (docs/formulation.md section 6): weights and its exact peak.

``Q`` is the fixed-shape filter (default 2nd-order Butterworth) of cut-off ``omega_c``; the stack is
``W_T Q`` over ``W_S (1 - Q)`` with

    ``W_T = 47.37 s^2 / ((s + 1885)(s + 251.3))``,  ``W_S = w_s^2 / (s^2 + 2 zeta w_s s + w_s^2)``,

``w_s = 2 pi 15 rad/s``, ``zeta = 1/sqrt(2)`` (:data:`REPORT_WEIGHTS`). Its per-frequency norm is
``max(|W_T Q|, |W_S (1 - Q)|)`` (reading ``"max"``, the diag of docs/formulation.md, which reproduces the
reference) or the 2-norm of the column (reading ``"column"``); :mod:`seaopt.robust.hinf` explains
the choice. Both branches vanish at DC and at infinity, so the supremum over frequency is an interior
maximum, found here on a dense grid and refined (:func:`mixed_sensitivity_peak`).

The design that minimises it over ``omega_c`` is :func:`seaopt.robust.hinf.hinf_dob_design`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..errors import ValidationError
from ..loop.controller import BUTTERWORTH2, QFilter
from ..loop.metrics import MetricGrid
from ..loop.poly import Coeffs, polymul, polyval
from .norms import local_peaks

__all__ = [
    "Reading",
    "OMEGA_SCALE",
    "MixedSensitivityWeights",
    "REPORT_WEIGHTS",
    "branch_responses",
    "branch_peaks",
    "stack_peaks",
    "mixed_sensitivity_peak",
    "check_positive_finite",
    "check_reading",
]

Reading = Literal["max", "column"]

#: normalised frequency unit of the python-control systems [rad/s] (conditioning; norms are invariant)
OMEGA_SCALE = 100.0


def check_positive_finite(name: str, value: float, unit: str) -> None:
    """Raise :class:`~seaopt.errors.ValidationError` unless ``value`` is a finite number > 0 [``unit``]."""
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
        raise ValidationError(f"`{name}` must be positive and finite ({unit}), got {value!r}")


def check_reading(reading: str) -> None:
    """Raise :class:`~seaopt.errors.ValidationError` unless ``reading`` is ``"max"`` or ``"column"``."""
    if reading not in ("max", "column"):
        raise ValidationError(f"`reading` must be 'max' or 'column', got {reading!r}")


@dataclass(frozen=True, kw_only=True)
class MixedSensitivityWeights:
    """Weights ``W_T = k s^2 / ((s + p_1)(s + p_2))`` and ``W_S = w_s^2 / (s^2 + 2 zeta w_s s + w_s^2)``.

    Parameters
    ----------
    wt_gain : float
        High-frequency gain ``k`` of ``W_T`` [-].
    wt_poles : tuple of float
        Pole magnitudes ``p_1, p_2`` of ``W_T`` [rad/s].
    ws_omega : float
        Natural frequency ``w_s`` of ``W_S`` [rad/s].
    ws_zeta : float
        Damping ratio of ``W_S`` [-].

    Examples
    --------
    >>> REPORT_WEIGHTS.wt_den()
    [1.0, 2136.3, 473700.5]
    """

    wt_gain: float = 47.37
    wt_poles: tuple[float, float] = (1885.0, 251.3)
    ws_omega: float = 2.0 * math.pi * 15.0
    ws_zeta: float = 1.0 / math.sqrt(2.0)

    def __post_init__(self) -> None:
        check_positive_finite("weights.wt_gain", self.wt_gain, "-")
        for p in self.wt_poles:
            check_positive_finite("weights.wt_poles", p, "rad/s")
        check_positive_finite("weights.ws_omega", self.ws_omega, "rad/s")
        check_positive_finite("weights.ws_zeta", self.ws_zeta, "-")

    def wt_num(self) -> Coeffs:
        """Numerator of ``W_T`` (highest power first)."""
        return [self.wt_gain, 0.0, 0.0]

    def wt_den(self) -> Coeffs:
        """Denominator of ``W_T``."""
        return polymul([1.0, self.wt_poles[0]], [1.0, self.wt_poles[1]])

    def ws_num(self) -> Coeffs:
        """Numerator of ``W_S``."""
        return [self.ws_omega**2]

    def ws_den(self) -> Coeffs:
        """Denominator of ``W_S``."""
        return [1.0, 2.0 * self.ws_zeta * self.ws_omega, self.ws_omega**2]


#: docs/formulation.md section 6
REPORT_WEIGHTS = MixedSensitivityWeights()


def branch_responses(
    wc: float, filt: QFilter, omega: np.ndarray, weights: MixedSensitivityWeights = REPORT_WEIGHTS
) -> tuple[np.ndarray, np.ndarray]:
    """``W_T Q(j omega)`` and ``W_S (1 - Q)(j omega)``, each of shape ``(n_omega,)``.

    Parameters
    ----------
    wc : float
        Cut-off of ``Q`` [rad/s].
    filt : QFilter
        Shape of ``Q``.
    omega : ndarray
        Frequencies [rad/s].
    weights : MixedSensitivityWeights
        ``W_T`` and ``W_S``.
    """
    s = 1j * np.asarray(omega, dtype=float)
    den = polyval(filt.den(wc), s)
    wt = polyval(weights.wt_num(), s) / polyval(weights.wt_den(), s)
    ws = polyval(weights.ws_num(), s) / polyval(weights.ws_den(), s)
    return wt * polyval(filt.num(wc), s) / den, ws * polyval(filt.complement_num(wc), s) / den


def branch_peaks(wc: float, filt: QFilter, weights: MixedSensitivityWeights,
                 omega: np.ndarray) -> tuple[list[tuple[float, float]], list[tuple[float, float]]]:
    """Refined local maxima ``(value, omega)`` of ``|W_T Q|`` and of ``|W_S (1 - Q)|``, largest first.

    ``wc`` and ``omega`` in rad/s; the maxima are :func:`~seaopt.robust.norms.local_peaks` on ``omega``.
    """
    def branch(k: int) -> Callable[[np.ndarray], np.ndarray]:
        return lambda w: np.abs(branch_responses(wc, filt, w, weights)[k])

    return local_peaks(branch(0), omega), local_peaks(branch(1), omega)


def stack_peaks(wc: float, filt: QFilter, weights: MixedSensitivityWeights, reading: Reading,
                omega: np.ndarray) -> list[tuple[float, float]]:
    """Refined local maxima ``(value, omega)`` of the stack (of each branch for "max"), largest first."""
    if reading == "column":
        return local_peaks(lambda w: np.hypot(*map(np.abs, branch_responses(wc, filt, w, weights))), omega)
    peaks_t, peaks_s = branch_peaks(wc, filt, weights, omega)
    return sorted(peaks_t + peaks_s, reverse=True)


def mixed_sensitivity_peak(
    wc: float, filt: QFilter = BUTTERWORTH2, *, weights: MixedSensitivityWeights = REPORT_WEIGHTS,
    reading: Reading = "max", grid: MetricGrid | None = None,
) -> tuple[float, float]:
    """Exact peak of the mixed-sensitivity stack over frequency: ``(peak, omega_peak)``.

    Dense log grid, then a bounded scalar search around the largest grid maxima.

    Parameters
    ----------
    wc : float
        Cut-off of ``Q`` [rad/s].
    filt : QFilter
        Shape of ``Q``.
    weights : MixedSensitivityWeights
        ``W_T`` and ``W_S``.
    reading : {"max", "column"}
        Per-frequency norm: ``max(|W_T Q|, |W_S (1-Q)|)`` (diag, reproduces the reference) or the 2-norm.
    grid : MetricGrid, optional
        Bracketing grid (default :class:`~seaopt.loop.metrics.MetricGrid`, 1e-3 ... 1e7 rad/s).

    Returns
    -------
    peak : float
        ``sup_omega`` of the stack's norm [-].
    omega_peak : float
        Where it is attained [rad/s].

    Examples
    --------
    >>> peak, omega = mixed_sensitivity_peak(105.4)
    >>> round(peak, 4), round(omega, 1)
    (0.8567, 162.3)
    """
    check_positive_finite("wc", wc, "rad/s")
    check_reading(reading)
    return stack_peaks(wc, filt, weights, reading, (grid or MetricGrid()).omega())[0]
