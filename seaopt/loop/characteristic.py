"""The closed-loop characteristic polynomial: the poles of the minimal loop, in any arithmetic.

:func:`characteristic_coefficients` works on floats, numpy arrays and CasADi symbols (the pole
goals' NLP rows, :mod:`seaopt.goals.poles`); :func:`characteristic_polynomial` is its float form
with the leading exact zeros stripped (stability, :func:`seaopt.loop.metrics.stability`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .controller import Design
from .model import Load, loaded_plant
from .poly import polyadd, polymul
from .responses import LoopSpec
from .sampled import expected_origin_poles

__all__ = ["characteristic_polynomial", "characteristic_coefficients", "coefficient_rows", "companion_roots",
           "routh_hurwitz", "batch_stable"]

#: a pivot of the Routh array decides only above this multiple of the magnitude it was computed from
#: (its rounding error is ~1e-16 of that, times the growth of the rows before it)
ROUTH_CLEARANCE = 1e-8


def characteristic_polynomial(spec: LoopSpec, design: Design, load: Load | None) -> np.ndarray:
    """Closed-loop characteristic polynomial, highest power first.

    ``chi = D * den(Q) * den(P) * num(P_n)``; with ``P = N_p / D_p``,
    ``P_n = N_n / D_n``, ``Q = N_q / D_q`` and ``C = c(s)``:

        chi = (D_q - N_q) D_p N_n + N_p (N_q D_n + c D_q N_n)

    It ignores ``spec.delay`` (a delay has no characteristic polynomial; see
    :func:`seaopt.loop.metrics.stability`). Its roots are the poles of the minimal loop
    (plant with the factor ``s``
    cancelled, controller of order ``deg D_q + deg N_n``). A test holds
    ``chi(jw)`` to ``D(jw) D_q D_p N_n`` from :func:`seaopt.loop.maps.return_difference`.
    """
    pair = None if load is None else (load.I_l, load.d_l)
    chi = characteristic_coefficients(spec, design.Kp, design.Kd, design.wc, pair)
    arr = np.asarray(chi, dtype=float)
    nz = np.flatnonzero(arr)
    return arr[nz[0]:]


def characteristic_coefficients(
    spec: LoopSpec, Kp: Any, Kd: Any, wc: Any, load: tuple[Any, Any] | None
) -> list[Any]:
    """The coefficients of :func:`characteristic_polynomial` in any arithmetic, highest power first.

    ``Kp, Kd, wc`` and ``load = (I_l, d_l)`` (``None``: the nominal loop) may be floats, numpy
    arrays (one design per entry, broadcast) or CasADi symbols: the formula uses only ``+`` and
    ``*`` (:mod:`seaopt.loop.poly`). Nothing is stripped: leading coefficients that are exact
    zeros (e.g. ``d_gl = 0``) and the exact zero constant term of a free load with a DOB (its
    structural origin pole) are left in place for the caller.
    """
    nom, filt = spec.nominal, spec.filt
    if load is None:
        Np, Dp = list(nom.torque_num), list(nom.den)
    else:
        Np, Dp = loaded_plant(spec.actuator, load[0], load[1])
    Nn, Dn = list(nom.torque_num), list(nom.den)
    c = [Kd, Kp]
    if not filt.active:  # PD only: no DOB states, chi = D_p + N_p c
        return polyadd(Dp, polymul(Np, c))
    Nq, Dq, Sq = filt.num(wc), filt.den(wc), filt.complement_num(wc)
    return polyadd(polymul(Sq, Dp, Nn), polymul(Np, polyadd(polymul(Nq, Dn), polymul(c, Dq, Nn))))


def coefficient_rows(spec: LoopSpec, Kp: np.ndarray, Kd: np.ndarray, wc: np.ndarray,
                     load: Load | None) -> np.ndarray:
    """``chi`` of many designs, one row each (highest power first), structural leading zeros stripped.

    One broadcast call of :func:`characteristic_coefficients`; a leading coefficient that is 0
    for every design (a plant coefficient that is 0) is dropped.
    """
    n = np.asarray(Kp).size
    pair = None if load is None else (load.I_l, load.d_l)
    cols = characteristic_coefficients(spec, np.asarray(Kp, float), np.asarray(Kd, float),
                                       np.asarray(wc, float), pair)
    c = np.stack([np.broadcast_to(np.asarray(v, dtype=float), (n,)) for v in cols], axis=1)
    while c.shape[1] > 1 and not np.any(c[:, 0]):
        c = c[:, 1:]
    return c


def companion_roots(c: np.ndarray) -> np.ndarray:
    """Roots of every row of ``c`` (nonzero leading coefficients), shape ``(rows, degree)``.

    The eigenvalues of the stacked companion matrices: one LAPACK call for all rows.
    """
    deg = c.shape[1] - 1
    comp = np.zeros((c.shape[0], deg, deg))
    comp[:, 0, :] = -c[:, 1:] / c[:, :1]
    comp[:, np.arange(1, deg), np.arange(deg - 1)] = 1.0
    return np.linalg.eigvals(comp).astype(complex)


def routh_hurwitz(c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Routh's test of every row of ``c`` (highest power first): ``(hurwitz, decided)``, per row.

    A polynomial with ``c[0] > 0`` has every root in ``Re < 0`` exactly when the first column of
    its Routh array is positive. Each pivot is a difference of products; it *decides* only when it
    is clear of zero by :data:`ROUTH_CLEARANCE` of the magnitudes it was formed from, so that
    rounding cannot have changed its sign. ``hurwitz`` is meaningful where ``decided`` is true;
    elsewhere (a pivot within rounding of zero, a vanishing leading coefficient) the caller needs
    the roots. A quarter of the cost of the eigenvalues on the guess's 100 rows of 7th degree.
    """
    rows, cols = c.shape
    lead = c[:, :1]
    with np.errstate(divide="ignore", invalid="ignore"):
        c = c / lead
    width = cols // 2 + 1
    top, bottom = np.zeros((rows, width)), np.zeros((rows, width))
    top[:, : (cols + 1) // 2], bottom[:, : cols // 2] = c[:, 0::2], c[:, 1::2]
    top_mag, bottom_mag = np.abs(top), np.abs(bottom)
    hurwitz = np.all(c > 0.0, axis=1)  # necessary: every coefficient positive
    decided = np.isfinite(c).all(axis=1) & (lead[:, 0] != 0.0)
    # an undecided row may divide by a zero pivot; its values are never read
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for _ in range(cols - 2):  # the pivot of row 1, 2, ... of the array, and the row below it
            pivot = bottom[:, 0]
            decided &= np.abs(pivot) > ROUTH_CLEARANCE * bottom_mag[:, 0]
            hurwitz &= pivot > 0.0
            ratio = top[:, :1] / pivot[:, None]
            nxt = np.zeros((rows, width))
            nxt_mag = np.zeros((rows, width))
            nxt[:, :-1] = top[:, 1:] - ratio * bottom[:, 1:]
            nxt_mag[:, :-1] = top_mag[:, 1:] + np.abs(ratio) * bottom_mag[:, 1:]
            top, bottom, top_mag, bottom_mag = bottom, nxt, bottom_mag, nxt_mag
        pivot = bottom[:, 0]
        decided &= np.abs(pivot) > ROUTH_CLEARANCE * bottom_mag[:, 0]
        hurwitz &= pivot > 0.0
    # a coefficient <= 0 settles it whatever the pivots: the polynomial is not Hurwitz
    decided |= np.isfinite(c).all(axis=1) & (lead[:, 0] != 0.0) & ~np.all(c > 0.0, axis=1)
    return hurwitz & decided, decided


def batch_stable(spec: LoopSpec, Kp: np.ndarray, Kd: np.ndarray, wc: np.ndarray,
                 load: Load | None) -> np.ndarray:
    """The delay-free stability verdict of many designs at once, one boolean per design.

    The verdict of :func:`seaopt.loop.metrics.stability` without a delay: every root of ``chi``
    has ``Re < 0`` once the origin poles the load explains
    (:func:`seaopt.loop.sampled.expected_origin_poles`) are taken out, and exactly those sit at
    the origin. Exact zeros are counted on the coefficients, not found by an eigenvalue routine; the
    other roots decide by :func:`routh_hurwitz` where its first column is clear of zero, and as the
    eigenvalues of the stacked companion matrices (one LAPACK call) where it is not.
    """
    c = coefficient_rows(spec, Kp, Kd, wc, load)
    n = c.shape[0]
    expected = expected_origin_poles(load, spec.filt.active)
    zero = c == 0.0
    trailing = np.argmin(zero[:, ::-1], axis=1)  # exact zeros at the end: roots at the origin
    trailing = np.where(zero.all(axis=1), c.shape[1], trailing)
    explained = trailing == expected
    c = c[:, : c.shape[1] - expected]
    if c.shape[1] == 1:  # no roots left
        return explained
    abscissa = np.full(n, np.inf)
    lead = explained & (c[:, 0] != 0.0)
    hurwitz, decided = routh_hurwitz(c)
    abscissa[lead & decided] = np.where(hurwitz[lead & decided], -np.inf, np.inf)
    undecided = lead & ~decided
    if np.any(undecided):
        abscissa[undecided] = np.max(companion_roots(c[undecided]).real, axis=1)
    for i in np.flatnonzero(explained & ~lead):  # a leading coefficient that vanishes here only
        roots = np.roots(c[i])
        abscissa[i] = float(np.max(roots.real)) if roots.size else -np.inf
    return explained & (abscissa < 0.0)
