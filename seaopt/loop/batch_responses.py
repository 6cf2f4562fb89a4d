"""Many designs at once: the maps of :mod:`seaopt.loop.responses`, evaluated with numpy broadcasting.

The same written-once formulas (:data:`~seaopt.loop.maps.MAP_FUNCTIONS`) on arrays of designs,
and the step responses of :func:`seaopt.loop.step.step_polynomials` from poles and residues
(:func:`batch_step`), for the gridded initial guess (:class:`seaopt.goals.batch.GuessBatch`).
"""

from __future__ import annotations

import math

import numpy as np

from .maps import Factors, map_formula
from .model import Load
from .responses import LoopSpec, array_factors, factor_polynomials, load_pair
from .step import step_polynomials

__all__ = ["batch_factors", "batch_response", "batch_step"]


def batch_factors(spec: LoopSpec, Kp: np.ndarray, Kd: np.ndarray, wc: np.ndarray, omega: np.ndarray,
                  load: Load | None = None) -> Factors:
    """:class:`Factors` of many designs at once, the frequency on a new last axis.

    ``Kp``, ``Kd`` and ``wc`` broadcast against each other (1-D of equal length, or e.g.
    ``(N1, 1)``, ``(N1, 1)`` and ``(1, N2)`` for a grid: each factor is then evaluated only on
    the tunables it depends on, ``Q`` once per ``w_c``).
    """
    params = [np.asarray(v, dtype=float) for v in (Kp, Kd, wc)]
    nd = max(v.ndim for v in params)
    col = [v.reshape(v.shape + (1,) * (nd - v.ndim + 1)) for v in params]
    polys = factor_polynomials(spec, col[0], col[1], col[2], load_pair(load))
    return array_factors(spec, polys, np.asarray(omega, dtype=float).reshape((1,) * nd + (-1,)), load)


def batch_response(
    spec: LoopSpec,
    name: str,
    Kp: np.ndarray,
    Kd: np.ndarray,
    wc: np.ndarray,
    omega: np.ndarray,
    load: Load | None = None,
    factors: Factors | None = None,
) -> np.ndarray:
    """One map for many designs at once, shape ``(n_designs, n_omega)``.

    ``Kp``, ``Kd`` and ``wc`` broadcast against each other (as in :func:`batch_factors`); the
    designs are their broadcast, flattened in C order. The same written-once formula is
    evaluated with numpy broadcasting (used by the gridded initial guess). ``factors``:
    :func:`batch_factors` of these designs, if the caller has them already.
    """
    fn = map_formula(name)
    f = batch_factors(spec, Kp, Kd, wc, omega, load) if factors is None else factors
    shape = np.broadcast_shapes(*(np.shape(v) for v in (Kp, Kd, wc)))
    n_omega = np.asarray(omega).size
    h = np.broadcast_to(np.asarray(fn(f), dtype=complex), (*shape, n_omega))
    return h.reshape(-1, n_omega)


def batch_step(spec: LoopSpec, name: str, Kp: np.ndarray, Kd: np.ndarray, wc: np.ndarray, load: Load,
               t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Step responses of many designs on one time grid, from their poles and residues (vectorised).

    ``y(t) = y_f + sum_i Res_{lambda_i} H(s) e^{s t} / s`` for simple poles; for the gridded guess,
    which only ranks designs. Returns ``(y, final)``, shapes ``(designs, t)`` and ``(designs,)``;
    rows of unstable designs are nan.
    """
    num, den = step_polynomials(spec, name, np.asarray(Kp, float), np.asarray(Kd, float),
                                np.asarray(wc, float), load.I_l, load.d_l)
    size = np.asarray(Kp).size
    d = np.stack([np.broadcast_to(np.asarray(c, float), (size,)) for c in den], axis=1)
    b = np.stack([np.broadcast_to(np.asarray(c, float), (size,)) for c in num], axis=1)
    b = np.concatenate([np.zeros((size, d.shape[1] - b.shape[1])), b], axis=1) / d[:, :1]
    d = d / d[:, :1]
    n = d.shape[1] - 1
    comp = np.zeros((size, n, n))
    comp[:, 0, :] = -d[:, 1:]
    comp[:, np.arange(1, n), np.arange(n - 1)] = 1.0
    lam = np.linalg.eigvals(comp)
    dd = d[:, :-1] * np.arange(n, 0, -1)[None, :]

    def horner(c: np.ndarray, s: np.ndarray) -> np.ndarray:
        acc = np.broadcast_to(c[:, :1], s.shape).astype(complex)
        for j in range(1, c.shape[1]):
            acc = acc * s + c[:, j:j + 1]
        return acc

    with np.errstate(all="ignore"):
        res = horner(b, lam) / (lam * horner(dd, lam))
        final = b[:, -1] / d[:, -1]
        y = final[:, None] + np.einsum("dm,dmt->dt", res, np.exp(lam[:, :, None] * t[None, None, :])).real
    y[~np.all(lam.real < 0.0, axis=1)] = math.nan
    return y, final
