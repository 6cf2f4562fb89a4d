"""Pole-placement metrics of the closed loop: least damping ratio and least decay rate.

Exact route: the roots of :func:`seaopt.loop.characteristic.characteristic_polynomial` (the poles
of the minimal loop, as :func:`seaopt.loop.metrics.stability` uses them). The free load's
*structural* origin pole is left out, exactly as the stability check explains it
(:func:`seaopt.loop.sampled.expected_origin_poles`): with ``d_l = 0`` and a DOB the
characteristic polynomial has an exact zero constant term, the DOB integrator cancelling the
free load's zero; the mode is a free body coasting under zero torque, unobservable from the
torque and no controller's to move. Any *further* pole at the origin is a pole like any other,
with damping 0 and decay rate 0.

The NLP form (:func:`decay_rows`, :func:`damping_rows`) states the requirement as the
stability of a polynomial ``f`` built from the characteristic polynomial ``p``:

- decay rate ``a``: every root of ``p`` has ``Re s < -a`` iff ``f(s) = p(s - a)`` has every
  root in the open left half-plane;
- damping ``zeta``: a root ``s = -rho e^{j alpha}`` has damping ``cos alpha``; with
  ``theta = asin(zeta)``, ``|alpha| < acos(zeta)`` iff ``e^{j theta} s`` and ``e^{-j theta} s``
  both lie in the open left half-plane, and since the roots of the real ``p`` come in conjugate
  pairs, every root has damping ``> zeta`` iff the complex ``f(s) = p(e^{-j theta} s)`` (roots
  ``e^{j theta} s_i``) has every root in the open left half-plane.

and that as the positive definiteness of ``f``'s Hermite matrix ``H`` (:func:`hermite_matrix`,
Hermite's theorem; entries quadratic in the coefficients): every pivot of an ``L D L^H``
factorisation at least :data:`HERMITE_MARGIN` > 0. Pivots divide later ones, so the basis and
order are chosen such that only one row vanishes where a root of ``f`` reaches the imaginary
axis and none has a pole nearby (:func:`robust_pivots`, :func:`real_pivots`). The plain orders
fail: the natural one at a real root crossing ``s = 0``, the reversed one next to the boundary
of a fast pair, and the Routh array of the real ``f(s) conj(f)(s)`` too (its Hurwitz
determinants vanish together on the sector's edge; the Routh entries have a pole just beyond).

Before that, ``p`` is time-scaled, ``s = omega_0 sigma`` with ``omega_0 = (a_N / a_0)^(1/N)``
(the geometric mean of the root magnitudes), and made monic, so the coefficients are O(1)
although those of ``chi`` span twenty decades; ``omega_0`` is a smooth positive function of the
design, since every coefficient of ``chi`` is a sum of products of positive plant numbers,
``K_p``, ``K_d``, ``w_c`` and the load.

All polynomial helpers use ``+``, ``-``, ``*``, ``/`` and ``**`` only, so they run on floats, numpy
arrays and CasADi symbols alike (coefficients highest power first, as in :mod:`.poly`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .characteristic import (
    characteristic_coefficients,
    characteristic_polynomial,
    coefficient_rows,
    companion_roots,
)
from .controller import Design
from .model import Load
from .poly import Coeffs, polyadd, polymul
from .responses import LoopSpec
from .sampled import expected_origin_poles, split_origin

__all__ = [
    "HERMITE_MARGIN",
    "minimal_poles",
    "control_poles",
    "least_damping",
    "least_decay",
    "batch_poles",
    "reduced_coefficients",
    "scaled_monic",
    "taylor_shift",
    "hermite_matrix",
    "ldl_pivots",
    "robust_pivots",
    "real_pivots",
    "decay_rows",
    "damping_rows",
]

#: least value of every Hermite pivot in the NLP (of the time-scaled, monic polynomial): strictly
#: positive, so the rows imply the strict requirement (the level itself is backed off in the NLP too)
HERMITE_MARGIN = 1e-9


# ----------------------------------------------------------------------------- exact metrics
def minimal_poles(spec: LoopSpec, design: Design, load: Load | None) -> np.ndarray:
    """Closed-loop poles without the structural origin pole (roots of the characteristic polynomial).

    ``chi`` has exact zero constant terms for poles at the origin; the one a free load with a
    DOB always has is removed (as :func:`seaopt.loop.metrics.stability` explains it), any
    other stays in, as an exact 0.
    """
    chi = characteristic_polynomial(spec, design, load)
    at_origin = int(np.flatnonzero(chi[::-1])[0])
    drop = min(at_origin, expected_origin_poles(load, spec.filt.active))
    return np.roots(chi[: len(chi) - drop]).astype(complex)


def control_poles(spec: LoopSpec, load: Load | None, poles: np.ndarray) -> np.ndarray:
    """Eigenvalues of an interconnection without the structural origin pole.

    An eigenvalue routine resolves the exact cancellation at the origin only to rounding
    (:func:`seaopt.loop.sampled.split_origin`): the expected number of near-origin poles is
    dropped, any further one is put exactly at 0.
    """
    n, rest = split_origin(poles)
    extra = max(n - expected_origin_poles(load, spec.filt.active), 0)
    return np.concatenate([rest, np.zeros(extra, dtype=complex)])


def least_damping(poles: np.ndarray) -> float:
    """``min -Re p / |p|`` over ``poles`` [-] (a pole at 0 counts 0; inf for none)."""
    p = np.asarray(poles, dtype=complex).ravel()
    if p.size == 0:
        return math.inf
    mag = np.abs(p)
    zeta = np.where(mag > 0.0, -p.real / np.where(mag > 0.0, mag, 1.0), 0.0)
    return float(np.min(zeta))


def least_decay(poles: np.ndarray) -> float:
    """``min -Re p`` over ``poles`` [1/s] (inf for none)."""
    p = np.asarray(poles, dtype=complex).ravel()
    return float(np.min(-p.real)) if p.size else math.inf


def batch_poles(spec: LoopSpec, Kp: np.ndarray, Kd: np.ndarray, wc: np.ndarray,
                load: Load | None) -> np.ndarray:
    """Poles of many designs at once, shape ``(designs, degree)``, as :func:`minimal_poles`.

    The coefficients come from :func:`~seaopt.loop.characteristic.coefficient_rows`; the roots
    from :func:`~seaopt.loop.characteristic.companion_roots`.
    """
    c = coefficient_rows(spec, Kp, Kd, wc, load)
    n = c.shape[0]
    if expected_origin_poles(load, spec.filt.active) and not np.any(c[:, -1]):
        c = c[:, :-1]  # the structural origin pole
    if c.shape[1] == 1:
        return np.zeros((n, 0), dtype=complex)
    if np.all(c[:, 0] != 0.0):
        return companion_roots(c)
    rows = [np.roots(r) for r in c]  # a leading coefficient that vanishes for some designs only
    width = max(r.size for r in rows)
    return np.array([np.concatenate([r, np.full(width - r.size, np.nan)]) for r in rows], dtype=complex)


# ----------------------------------------------------------------------------- NLP conditions
def _is_zero(c: Any) -> bool:
    if isinstance(c, (int, float, np.floating)):
        return c == 0.0
    is_zero = getattr(c, "is_zero", None)
    return bool(is_zero()) if callable(is_zero) else False


def reduced_coefficients(spec: LoopSpec, Kp: Any, Kd: Any, wc: Any, I_l: Any,
                         d_l: float) -> tuple[Coeffs, int]:
    """``chi`` without structural leading zeros and roots at 0; the count of the latter not explained.

    ``d_l`` is structural (a number): it decides whether there is an origin pole to remove. A
    further structural root at ``s = 0`` (e.g. no DOB, a free load and ``d_m = 0``) is in the loop
    at every design, with damping and decay rate 0: the caller states that as a row of its own.

    Raises
    ------
    ValueError
        If the constant term of a loop with a structural origin pole is not exactly zero.
    """
    chi = list(characteristic_coefficients(spec, Kp, Kd, wc, (I_l, d_l)))
    while len(chi) > 1 and _is_zero(chi[0]):
        chi = chi[1:]
    if expected_origin_poles(Load(I_l=1.0, d_l=d_l), spec.filt.active):
        if not _is_zero(chi[-1]):
            raise ValueError("the characteristic polynomial of a free load with a DOB must vanish at s = 0")
        chi = chi[:-1]
    extra = 0
    while len(chi) > 1 and _is_zero(chi[-1]):
        chi, extra = chi[:-1], extra + 1
    return chi, extra


def scaled_monic(p: Sequence[Any]) -> tuple[Coeffs, Any]:
    """``p(omega_0 sigma) / (a_0 omega_0^N)`` with ``omega_0 = (a_N / a_0)^(1/N)``, and ``omega_0``.

    ``a_0`` and ``a_N`` (leading and constant coefficients) must be positive; the result is
    monic with constant term 1.
    """
    n = len(p) - 1
    if n == 0:
        return [1.0], 1.0
    omega0 = (p[-1] / p[0]) ** (1.0 / n)
    out: Coeffs = [1.0]
    scale: Any = 1.0
    for c in p[1:]:
        scale = scale * omega0
        out.append(c / (p[0] * scale))
    return out, omega0


def taylor_shift(p: Sequence[Any], a: Any) -> Coeffs:
    """Coefficients of ``p(s - a)`` (Horner's rule on polynomials)."""
    acc: Coeffs = [p[0]]
    for c in p[1:]:
        acc = polyadd(polymul(acc, [1.0, -a]), [c])
    return acc


def hermite_matrix(re: Sequence[Any], im: Sequence[Any]) -> tuple[list[list[Any]], list[list[Any]]]:
    """Real and imaginary parts of the Hermite matrix of ``f = re + j im`` (coefficients highest first).

    ``H`` (``n x n``, Hermitian) is the matrix of the form
    ``(f(x) conj(f(y)) - f#(x) conj(f#(y))) / (x + conj(y)) = sum_kl H_kl x^k conj(y)^l`` with
    ``f#(s) = conj(f(-conj(s)))``, whose roots are those of ``f`` mirrored in the imaginary axis;
    the division is exact, so the entries are quadratic in the coefficients (no division).
    Hermite's theorem: ``f`` has every root in the open left half-plane iff ``H`` is positive
    definite. E.g. ``f = s + a``: ``H = [2 Re a]``.
    """
    a, b = list(reversed(list(re))), list(reversed(list(im)))  # a[k] + j b[k]: coefficient of s^k
    n = len(a) - 1

    def numerator(k: int, m: int) -> tuple[Any, Any]:
        # f_k conj(f_m) - (-1)^(k+m) conj(f_k) f_m
        if (k + m) % 2:
            return 2.0 * (a[k] * a[m] + b[k] * b[m]), 0.0
        return 0.0, 2.0 * (b[k] * a[m] - a[k] * b[m])

    Hr: list[list[Any]] = [[0.0] * n for _ in range(n)]
    Hi: list[list[Any]] = [[0.0] * n for _ in range(n)]
    for k in range(n):  # numerator_{k, m+1} = H_{k-1, m+1} + H_{k, m}
        for m in range(n):
            nr, ni = numerator(k, m + 1)
            if k > 0 and m + 1 < n:
                nr, ni = nr - Hr[k - 1][m + 1], ni - Hi[k - 1][m + 1]
            Hr[k][m], Hi[k][m] = nr, ni
    return Hr, Hi


def ldl_pivots(Hr: Sequence[Sequence[Any]], Hi: Sequence[Sequence[Any]]) -> Coeffs:
    """Pivots ``d_k`` of ``H = L D L^H`` (``L`` unit lower triangular): all positive iff ``H`` > 0.

    ``d_k`` divides only the later columns, so the pivots are smooth wherever the leading principal
    submatrices before the last are nonsingular (see :func:`robust_pivots`).
    """
    n = len(Hr)
    Lr: list[list[Any]] = [[0.0] * n for _ in range(n)]
    Li: list[list[Any]] = [[0.0] * n for _ in range(n)]
    d: Coeffs = []
    for k in range(n):
        dk = Hr[k][k]
        for j in range(k):
            dk = dk - (Lr[k][j] * Lr[k][j] + Li[k][j] * Li[k][j]) * d[j]
        d.append(dk)
        for i in range(k + 1, n):
            sr, si = Hr[i][k], Hi[i][k]
            for j in range(k):  # L_ij conj(L_kj) d_j
                sr = sr - (Lr[i][j] * Lr[k][j] + Li[i][j] * Li[k][j]) * d[j]
                si = si - (Li[i][j] * Lr[k][j] - Lr[i][j] * Li[k][j]) * d[j]
            Lr[i][k], Li[i][k] = sr / dk, si / dk
    return d


def _congruence(H: Sequence[Sequence[Any]], c: Sequence[float]) -> list[list[Any]]:
    """``S^-T H S^-1`` where ``S`` is the identity with its last row replaced by ``c`` (``c[-1] = 1``).

    In the basis ``w = S m`` of the monomials ``m = (1, t, ..., t^(n-1))`` the last coordinate is
    the polynomial ``sum_k c_k t^k``. Real ``S``: a congruence, so definiteness is unchanged.
    """
    n = len(H)
    r = [-ck for ck in c[:-1]] + [1.0]  # last row of S^-1 (the others: the identity's)
    G = [[H[i][j] + H[i][n - 1] * r[j] if j < n - 1 else H[i][j] for j in range(n)] for i in range(n)]
    return [[G[i][j] + r[i] * G[n - 1][j] if i < n - 1 else G[i][j] for j in range(n)] for i in range(n)]


def robust_pivots(Hr: Sequence[Sequence[Any]], Hi: Sequence[Sequence[Any]]) -> Coeffs:
    """Pivots, all positive iff the complex Hermite matrix ``Hr + j Hi`` is > 0, smooth at the boundary.

    On the boundary (a root ``j w`` of ``f`` on the imaginary axis) ``H`` is singular with the
    kernel ``m(-j w) = (1, -j w, (-j w)^2, ...)``; the leading principal submatrices before the
    last stay nonsingular iff the kernel's last coordinate is not 0, and far from singular iff
    it is not small. Neither end of ``m`` serves (``t^(n-1)`` vanishes at ``w = 0``, ``1`` is
    small beside ``t^(n-1)`` at a fast root), so the pivots are taken in the basis whose last
    polynomial has no root on the imaginary axis, ``(1 + t)^(n-1)``: ``|1 + j w|^(n-1) >=
    max(1, |w|)^(n-1)``. Then only the last pivot vanishes there.
    """
    n = len(Hr)
    c = [float(math.comb(n - 1, k)) for k in range(n)]
    return ldl_pivots(_congruence(Hr, c), _congruence(Hi, c))


def real_pivots(H: Sequence[Sequence[Any]], constant: Any) -> Coeffs:
    """As :func:`robust_pivots` for the Hermite matrix ``H`` of a real ``f`` with ``f(0) = constant``.

    ``H`` is a checkerboard (``H_kl = 0`` for odd ``k + l``): its even and odd index blocks are
    factored on their own, each in the basis whose last polynomial in ``u = t^2 = -w^2 <= 0``
    is ``(1 - u)^(m-1)``. A pair ``+-j w`` crossing the axis makes both blocks singular, since
    ``det H_even = kappa f(0) det H_odd`` (``kappa`` = 1 or 2), so the even block's last pivot is
    replaced by ``f(0)`` (equivalent given the others): a pair crossing zeroes the odd block's last
    pivot alone, a real root crossing at ``s = 0`` the row ``f(0)`` alone.
    """
    n = len(H)
    out: Coeffs = []
    for first in (0, 1):
        idx = list(range(first, n, 2))
        m = len(idx)
        if m == 0:
            continue
        c = [float(math.comb(m - 1, k) * (-1) ** k) for k in range(m)]
        pivots = ldl_pivots(_congruence([[H[i][j] for j in idx] for i in idx], c), [[0.0] * m] * m)
        out += [*pivots[:-1], constant] if first == 0 else pivots
    return out


def decay_rows(p: Sequence[Any], rate: Any) -> Coeffs:
    """Pivots (:func:`real_pivots`) of the scaled ``p(s - rate)``: all > 0 iff every ``Re s < -rate``."""
    scaled, omega0 = scaled_monic(p)
    q = taylor_shift(scaled, rate / omega0)
    return real_pivots(hermite_matrix(q, [0.0] * len(q))[0], q[-1])


def damping_rows(p: Sequence[Any], cos: Callable[[int], Any], sin: Callable[[int], Any]) -> Coeffs:
    """Pivots (:func:`robust_pivots`) of the scaled ``p(e^{-j theta} s)``: > 0 iff every damping > sin theta.

    ``cos(k)`` and ``sin(k)`` give ``cos(k theta)`` and ``sin(k theta)``.
    """
    scaled, _ = scaled_monic(p)
    n = len(scaled) - 1
    re = [c * cos(n - i) for i, c in enumerate(scaled)]  # b_k e^{-j k theta}, k = n - i
    im = [-c * sin(n - i) for i, c in enumerate(scaled)]
    return robust_pivots(*hermite_matrix(re, im))
