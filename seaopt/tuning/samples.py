"""Where the tuning NLP samples its frequency constraints (:mod:`seaopt.tuning.nlp`).

The crossover bands (:func:`bands`) keep each crossover variable on the first (or last)
crossing; the minimum-bandwidth bands sample ``(0, omega_min]``; the nominal effort has
:data:`N_REFINE` movable frequencies. The band ratios and those frequencies are parameters of
the built NLP, so :mod:`seaopt.tuning.exchange` can move them (:class:`Samples`) without a rebuild.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["bands", "Samples", "BAND_MARGIN", "N_REFINE"]

#: parametric samples of the nominal effort bound, placed around an exact peak on refinement
N_REFINE = 9


def bands(points: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Band grids below a first crossing, above the last gain crossover, below the minimum bandwidth.

    Each is a multiple of the variable or level it is scaled by. One band sample per
    16 grid points (12 for the default 200), so refining the grid refines the bands
    too. The bands only keep the crossover variables on the first (or last) crossing;
    none is active at the solutions of the catalogue, and a dip between samples is
    caught by the exact check, which then moves samples onto it
    (:mod:`seaopt.tuning.exchange`). 12 samples gave the same optima as 40 on all 17
    catalogue problems without a single refinement, at a third of the constraints
    (IPOPT's cost grows with their number).
    """
    n = max(12, points // 16)
    return np.geomspace(1e-3, 0.99, n), np.geomspace(1.01, 100.0, n), np.geomspace(1e-3, 1.0, n)


#: relative margin of ``|H_ry|^2`` over half power that the bandwidth band rows require: where the
#: optimum holds a dip of ``|H_ry|`` at a band sample on half power, the exact first crossing (which
#: takes a touch of half power for a crossing) is then unambiguously beyond it
BAND_MARGIN = 1e-6


@dataclass(frozen=True)
class Samples:
    """Positions of the NLP's parametric samples (``None``: the defaults, i.e. no refinement).

    The exact check moves them where a sampled constraint failed between samples
    (:mod:`seaopt.tuning.exchange`); a re-solve with new samples needs no rebuild.

    Attributes
    ----------
    effort : ndarray or None
        :data:`N_REFINE` frequencies [rad/s] of the nominal-effort bound (default:
        spread over the grid).
    first : ndarray or None
        Ratios in (0, 1) of ``omega_b``: the first-crossing band of ``|H_ry|`` at the
        design load (default: ``bands(points)[0]``).
    minimum : ndarray or None
        Shape ``(n_scenarios, n)``: ratios in (0, 1] of ``omega_min``, each scenario's
        minimum-bandwidth band (default: ``bands(points)[2]`` for every scenario).
    """

    effort: np.ndarray | None = None
    first: np.ndarray | None = None
    minimum: np.ndarray | None = None
