"""Many designs at once: the maps of :mod:`seaopt.loop.responses`, evaluated with numpy broadcasting.

The same written-once formulas (:data:`~seaopt.loop.responses.MAP_FUNCTIONS`) on arrays of designs,
for the gridded initial guess (:class:`seaopt.goals.batch.GuessBatch`).
"""

from __future__ import annotations

import numpy as np

from .model import Load
from .responses import Factors, LoopSpec, array_factors, factor_polynomials, load_pair, map_formula

__all__ = ["batch_factors", "batch_response"]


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
