"""Damping rule ``K_d(K_p)`` of the nominal PD loop (formulation.md section 5).

``K_d`` is chosen so that the least-damped complex pole pair of
``a(s) + (k_b + d_gl s) alpha5(s) (K_p + K_d s) = 0`` (the nominal plant
under PD control, no DOB) has damping ratio ``zeta`` (0.875 in the report).

Branch choice: for a given ``K_p`` the least damping is scanned upwards from
``K_d = 0`` and the *smallest* ``K_d`` at which it reaches ``zeta`` is taken,
then refined by Brent's method. The smallest derivative gain is the one that
amplifies measurement noise least; with Table 1 it is also the only crossing
in ``0 <= K_d <= 0.3`` for every ``K_p`` in ``[0, 20]``. A point where the
least-damped pair changes identity (the damping jumps across ``zeta``) is not a
solution and raises :class:`~seaopt.errors.SeaoptError`.

The report replaces the exact rule by an 8th-degree polynomial fit over the
``K_p`` range (its Fig. 5); :class:`DampingFit` is that fit, in a Chebyshev
basis on the ``K_p`` interval so that it is well conditioned, evaluable on
CasADi symbols, and carries its own maximum fit error.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import SeaoptError, ValidationError
from .model import Actuator, check_nonnegative, check_positive
from .poly import polyadd, polymul

__all__ = ["least_damping", "kd_for_damping", "DampingFit", "fit_damping_rule"]

#: Damping ratio used by the report and by default.
ZETA_DEFAULT = 0.875


def least_damping(nominal: Actuator, Kp: float, Kd: Any) -> Any:
    """Least damping ratio over the complex pole pairs of the nominal PD loop.

    ``Kd`` may be an array (the poles are then found in one batched eigenvalue
    call). Returns 1.0 where every pole is real (no oscillatory pair) and a
    value <= 0 where a pair is on or right of the imaginary axis.
    """
    kd = np.atleast_1d(np.asarray(Kd, dtype=float))
    out = _least_damping(nominal, np.full(kd.shape, float(Kp)), kd)
    return float(out[0]) if np.ndim(Kd) == 0 else out


def _least_damping(nominal: Actuator, kp: np.ndarray, kd: np.ndarray) -> np.ndarray:
    """:func:`least_damping` elementwise over arrays ``kp``, ``kd`` of one shape (one batched eig)."""
    num = list(nominal.torque_num)
    const = np.asarray(polyadd(list(nominal.den), [0.0]), dtype=float)
    per_kp = np.asarray(polyadd([0.0] * len(nominal.den), polymul(num, [0.0, 1.0])), dtype=float)
    per_kd = np.asarray(polyadd([0.0] * len(nominal.den), polymul(num, [1.0, 0.0])), dtype=float)
    chi = const + kp.reshape(-1, 1) * per_kp + kd.reshape(-1, 1) * per_kd
    n = chi.shape[1] - 1
    companion = np.zeros((chi.shape[0], n, n))
    companion[:, 0, :] = -chi[:, 1:] / chi[:, :1]
    companion[:, np.arange(1, n), np.arange(n - 1)] = 1.0
    roots = np.linalg.eigvals(companion)
    oscillatory = roots.imag > 1e-9 * np.abs(roots)
    ratio = np.where(oscillatory, -roots.real / np.where(oscillatory, np.abs(roots), 1.0), 1.0)
    return ratio.min(axis=1).reshape(kp.shape)


def kd_for_damping(
    nominal: Actuator,
    Kp: float,
    zeta: float = ZETA_DEFAULT,
    kd_max: float = 1.0,
    scan_points: int = 501,
) -> float:
    """Smallest ``K_d`` in ``[0, kd_max]`` giving least damping ``zeta`` (exact, root-found).

    Parameters
    ----------
    nominal : Actuator
        Nominal actuator model (``P_n``).
    Kp : float
        Proportional gain [-], >= 0.
    zeta : float
        Target damping ratio, in (0, 1).
    kd_max : float
        Upper end of the scan [s].
    scan_points : int
        Points of the bracketing scan over ``[0, kd_max]``.

    Returns
    -------
    float
        ``K_d`` [s].

    Raises
    ------
    SeaoptError
        If no ``K_d`` in the range attains ``zeta``.

    Examples
    --------
    >>> from seaopt.loop.model import TABLE1, lumped_actuator
    >>> round(kd_for_damping(lumped_actuator(TABLE1), 3.0), 4)
    0.0197
    """
    return float(_kd_for_damping(nominal, np.array([Kp], dtype=float), zeta, kd_max, scan_points)[0])


def _kd_for_damping(
    nominal: Actuator, kps: np.ndarray, zeta: float, kd_max: float = 1.0, scan_points: int = 501
) -> np.ndarray:
    """:func:`kd_for_damping` for every ``K_p`` in ``kps``: a batched scan, then a batched bisection."""
    for k in kps:
        check_nonnegative("damping", "Kp", float(k), "-")
    check_positive("damping", "kd_max", kd_max, "s")
    if not 0.0 < zeta < 1.0:
        raise ValidationError(f"`controller.damping_ratio` must be in (0, 1), got {zeta!r}")
    grid = np.linspace(0.0, kd_max, scan_points)
    todo = _least_damping(nominal, kps, np.zeros(kps.shape)) < zeta  # else K_d = 0 damps enough
    a, b = _first_upcrossing(nominal, kps, grid, zeta, todo)
    # bisection of every bracket at once (one batched eigenvalue call per halving) to 1e-14 s
    while np.any(todo & (b - a > 1e-14)):
        mid = 0.5 * (a + b)
        below = _least_damping(nominal, kps, mid) < zeta
        a, b = np.where(below, mid, a), np.where(below, b, mid)
    kd = np.zeros(kps.shape)
    kd[todo] = b[todo]
    miss = todo & (np.abs(_least_damping(nominal, kps, kd) - zeta) > 1e-6)
    if np.any(miss):
        k = int(np.flatnonzero(miss)[0])
        raise SeaoptError(
            f"damping jumps across {zeta} at K_p = {kps[k]}, K_d = {kd[k]:.6g} s (the least-damped "
            "pair changes there); no K_d attains it on this branch"
        )
    return kd


def _first_upcrossing(
    nominal: Actuator, kps: np.ndarray, grid: np.ndarray, zeta: float, todo: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Bracket ``[a, b]`` of the first grid interval where the damping rises through ``zeta``.

    The grid is scanned in chunks and a ``K_p`` leaves the scan at its first crossing: the result is
    that of a scan of the whole grid, but the crossings lie near ``K_d = 0`` and the rest of the
    grid (most of the eigenvalue work) is rarely needed.
    """
    a, b = np.zeros(kps.shape), np.zeros(kps.shape)
    left = np.flatnonzero(todo)
    best = np.full(kps.shape, -np.inf)
    chunk = 32
    for start in range(0, grid.size - 1, chunk):
        if left.size == 0:
            break
        kd = grid[start : start + chunk + 1]  # one point of overlap with the next chunk
        kp_grid, kd_grid = np.meshgrid(kps[left], kd, indexing="ij")
        scan = _least_damping(nominal, kp_grid, kd_grid) - zeta
        best[left] = np.maximum(best[left], scan.max(axis=1))
        up = (scan[:, :-1] < 0.0) & (scan[:, 1:] >= 0.0)
        found = up.any(axis=1)
        first = np.argmax(up, axis=1)
        hit = left[found]
        a[hit], b[hit] = kd[first[found]], kd[first[found] + 1]
        left = left[~found]
    if left.size:
        k = int(left[0])
        raise SeaoptError(
            f"no K_d in [0, {grid[-1]}] s gives damping {zeta} at K_p = {kps[k]} (max damping "
            f"{best[k] + zeta:.3f})"
        )
    return a, b


@dataclass(frozen=True)
class DampingFit:
    """Polynomial fit of ``K_d(K_p)`` (the report's Fig. 5), Chebyshev basis on ``[lo, hi]``.

    Attributes
    ----------
    coef : tuple of float
        Chebyshev coefficients in ``t = (2 K_p - lo - hi) / (hi - lo)``.
    lo, hi : float
        ``K_p`` interval of the fit.
    max_error : float
        Largest ``|fit - exact|`` [s] on a check grid of 3x the fitting points.
    zeta : float
        Damping ratio the fit was made for.
    """

    coef: tuple[float, ...]
    lo: float
    hi: float
    max_error: float
    zeta: float

    @property
    def degree(self) -> int:
        """Polynomial degree."""
        return len(self.coef) - 1

    def __call__(self, Kp: Any) -> Any:
        """``K_d`` at ``Kp`` by Clenshaw's recurrence (numbers, arrays or CasADi symbols)."""
        t = (2.0 * Kp - (self.lo + self.hi)) / (self.hi - self.lo)
        b1: Any = 0.0
        b2: Any = 0.0
        for c in self.coef[:0:-1]:
            b1, b2 = 2.0 * t * b1 - b2 + c, b1
        return t * b1 - b2 + self.coef[0]


def fit_damping_rule(
    nominal: Actuator,
    lo: float = 0.0,
    hi: float = 20.0,
    degree: int = 8,
    zeta: float = ZETA_DEFAULT,
    points: int = 41,
) -> DampingFit:
    """Least-squares fit of the exact ``K_d(K_p)`` over ``[lo, hi]`` (report: degree 8)."""
    if not hi > lo:
        raise ValidationError(f"`bounds.Kp` must have lower < upper, got [{lo!r}, {hi!r}]")
    if degree < 0 or points <= degree:
        raise ValidationError(f"`controller.damping_fit_degree` must be in [0, {points - 1}], got {degree}")
    kp = np.linspace(lo, hi, points)
    kd = _kd_for_damping(nominal, kp, zeta)
    cheb = np.polynomial.Chebyshev.fit(kp, kd, degree, domain=[lo, hi])
    fit = DampingFit(tuple(float(c) for c in cheb.coef), float(lo), float(hi), 0.0, zeta)
    check = np.linspace(lo, hi, 3 * points)
    exact = _kd_for_damping(nominal, check, zeta)
    err = float(np.max(np.abs(fit(check) - exact)))
    return DampingFit(fit.coef, fit.lo, fit.hi, err, zeta)
