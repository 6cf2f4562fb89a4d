"""The D step of the D-K iteration: rational fits of the D-scales and the D-scaled plant.

mu of the closed loop on a frequency grid (:func:`seaopt.robust.mu.mu_bounds`) gives optimal scalings
``d_i(omega)`` per uncertainty block (the last block's fixed to 1). Each is fitted by a stable,
minimum-phase rational function of the chosen order (:func:`fit_scaling`, log-magnitude least squares;
stability and minimum phase hold by construction and are re-checked), and the K step is run on
``diag(D, I) P diag(D^-1, I)`` (:func:`scaled_plant`). The iteration itself is
:func:`seaopt.robust.dk.dk_iteration`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import control as ct
import numpy as np
from scipy.optimize import least_squares

from ..errors import SeaoptError, ValidationError

__all__ = ["fit_scaling", "scaled_plant"]

_FIT_RESTARTS = 3  # initial pole/zero spreads tried by the D fit (the fit is not convex)


def _sections(x: np.ndarray, order: int) -> list[tuple[list[float], list[float]]]:
    """(num, den) factors from the log-parameters: biquads with positive coefficients, then a first order."""
    out, k = [], 1
    for _ in range(order // 2):
        a1, a0, b1, b0 = np.exp(x[k : k + 4])
        out.append(([1.0, a1, a0], [1.0, b1, b0]))
        k += 4
    if order % 2:
        z, p = np.exp(x[k : k + 2])
        out.append(([1.0, z], [1.0, p]))
    return out


def _log_mag(x: np.ndarray, order: int, s: np.ndarray) -> np.ndarray:
    val = np.full(s.shape, x[0])
    for num, den in _sections(x, order):
        val = val + np.log(np.abs(np.polyval(num, s))) - np.log(np.abs(np.polyval(den, s)))
    return val


def _initial(order: int, omega: np.ndarray, logd: np.ndarray, spread: float) -> np.ndarray:
    """Poles and zeros log-spaced over the grid, zeros shifted by ``spread`` decades: a flat start."""
    roots = np.geomspace(omega[0], omega[-1], order + 2)[1:-1]
    x = [float(np.mean(logd))]
    pairs = [(roots[i], roots[i + 1]) for i in range(0, order - 1, 2)]
    for r1, r2 in pairs:
        z1, z2 = r1 * 10**spread, r2 * 10**spread
        x += [math.log(z1 + z2), math.log(z1 * z2), math.log(r1 + r2), math.log(r1 * r2)]
    if order % 2:
        x += [math.log(roots[-1] * 10**spread), math.log(roots[-1])]
    return np.asarray(x)


def fit_scaling(omega: np.ndarray, d: np.ndarray, order: int,
                weight: np.ndarray | None = None) -> ct.StateSpace:
    """Stable, minimum-phase ``d(s)`` of McMillan degree ``order`` with ``|d(j omega)| ~ d``.

    ``d(s) = k prod_i (s^2 + a_1i s + a_0i) / (s^2 + b_1i s + b_0i)`` (times ``(s + z)/(s + p)`` for an
    odd order) with every coefficient positive, hence stable and minimum phase by construction; the
    weighted least-squares error of ``log |d|`` is minimised (scipy ``least_squares``) from a few flat
    starts and the best kept.

    Parameters
    ----------
    omega : numpy.ndarray
        Frequencies [rad/s, or normalised], ``(nf,)``, increasing, > 0.
    d : numpy.ndarray
        Positive magnitudes to fit, ``(nf,)``.
    order : int
        McMillan degree, 0 ... 12 (0: the constant ``exp(mean log d)``).
    weight : numpy.ndarray, optional
        Non-negative weights of the log errors (default 1).

    Returns
    -------
    control.StateSpace
        Biproper SISO ``d(s)``.

    Raises
    ------
    ValidationError
        For a bad order or non-positive data.

    Examples
    --------
    >>> w = np.logspace(-2, 2, 81)
    >>> d = np.abs((1j * w + 1.0) / (1j * w + 10.0))
    >>> fit = fit_scaling(w, d, 1)
    >>> bool(np.max(np.abs(np.log(np.abs(fit(1j * w)) / d))) < 1e-6)
    True
    """
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or not 0 <= order <= 12:
        raise ValidationError(f"`fit_order` must be an integer in [0, 12], got {order!r}")
    d = np.asarray(d, dtype=float)
    if d.shape != np.shape(omega) or not np.all(np.isfinite(d)) or np.any(d <= 0.0):
        raise ValidationError("`d` must be positive and finite, one value per frequency")
    w = np.ones_like(d) if weight is None else np.sqrt(np.asarray(weight, dtype=float))
    logd, s = np.log(d), 1j * np.asarray(omega, dtype=float)
    if order == 0:
        x = np.array([float(np.average(logd, weights=w**2))])
    else:
        best = None
        # roots within 4 decades of the grid: keeps exp() finite, and a fit cannot use roots it cannot see
        reach = 2.0 * (max(abs(math.log(omega[0])), abs(math.log(omega[-1]))) + 4.0 * math.log(10.0))
        lo = np.r_[logd.min() - reach, np.full(4 * (order // 2) + 2 * (order % 2), -reach)]
        for spread in (0.0, 0.5, -0.5)[:_FIT_RESTARTS]:
            x0 = np.clip(_initial(order, np.asarray(omega), logd, spread), lo + 1e-9, -lo - 1e-9)
            res = least_squares(lambda v: w * (_log_mag(v, order, s) - logd), x0, bounds=(lo, -lo),
                                method="trf", max_nfev=2000)
            if best is None or res.cost < best.cost:
                best = res
        assert best is not None  # _FIT_RESTARTS >= 1
        x = best.x
    num, den = np.array([math.exp(x[0])]), np.array([1.0])
    for n_i, d_i in _sections(x, order):
        num, den = np.polymul(num, n_i), np.polymul(den, d_i)
    sys = ct.ss(ct.tf(num, den))
    _check_min_phase(sys)
    return sys


def _check_min_phase(sys: ct.StateSpace) -> None:
    poles = np.linalg.eigvals(sys.A) if sys.nstates else np.zeros(0)
    zeros = np.linalg.eigvals(sys.A - sys.B @ np.linalg.solve(sys.D, sys.C)) if sys.nstates else np.zeros(0)
    if np.any(poles.real >= 0.0) or np.any(zeros.real >= 0.0):
        raise SeaoptError("the D-scale fit is not stable and minimum phase (rounding in the factors)")


def _inverse(sys: ct.StateSpace) -> ct.StateSpace:
    """Inverse of a biproper square system (stable because ``sys`` is minimum phase)."""
    Di = np.linalg.inv(sys.D)
    return ct.ss(sys.A - sys.B @ Di @ sys.C, sys.B @ Di, -Di @ sys.C, Di)


def scaled_plant(P: ct.StateSpace, scalings: Sequence[ct.StateSpace], blocks: Sequence[tuple[int, int]],
                 nmeas: int, ncon: int) -> ct.StateSpace:
    """``diag(d_i I, ..., I, I_nmeas) P diag(d_i^-1 I, ..., I, I_ncon)``: one scaling per block but the last.

    Block ``i = (rows, cols)`` (the :mod:`seaopt.robust.mu` convention) sees ``cols`` outputs ``z_i``
    and returns
    ``rows`` inputs ``w_i`` of ``P``, which therefore has ``sum(cols) + nmeas`` outputs and
    ``sum(rows) + ncon`` inputs.
    """
    left: list[ct.StateSpace] = []
    right: list[ct.StateSpace] = []
    for d_i, (rows, cols) in zip(scalings, blocks[:-1], strict=True):
        inv = _inverse(d_i)
        left += [d_i] * cols
        right += [inv] * rows
    rows_last, cols_last = blocks[-1]
    one = ct.ss([], [], [], [[1.0]])
    left += [one] * (cols_last + nmeas)
    right += [one] * (rows_last + ncon)
    Dl, Dr = ct.append(*left), ct.append(*right)
    return ct.ss(ct.series(Dr, P, Dl))
