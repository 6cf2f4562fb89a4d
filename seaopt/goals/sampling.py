"""Where the tuning NLP samples its frequency constraints, and the movable samples.

The crossover bands (:func:`bands`) keep each crossover variable on the first (or last)
crossing; the minimum-bandwidth bands sample ``(0, omega_min]``; sampled H-infinity bounds
have :data:`N_REFINE` movable frequencies. Every movable sample is a named parameter of the
built NLP, so the exchange step (:mod:`seaopt.tuning.exchange`) can move it
(:class:`Samples`) without a rebuild.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

__all__ = ["bands", "Samples", "BAND_MARGIN", "N_REFINE", "SPREAD", "moved", "beside"]

#: movable samples of a sampled H-infinity bound, placed around an exact peak on refinement
N_REFINE = 9

#: relative spacing of the samples placed around an exact dip or peak
SPREAD = 0.005


def bands(points: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Band grids below a first crossing, above the last gain crossover, below the minimum bandwidth.

    Each is a multiple of the variable or level it is scaled by. One band sample per
    16 grid points (12 for the default 200), so refining the grid refines the bands
    too. The bands only keep the crossover variables on the first (or last) crossing;
    none is active at the solutions of the catalogue, and a dip between samples is
    caught by the exact check, which then moves samples onto it. 12 samples gave the
    same optima as 40 on all 17 catalogue problems without a single refinement, at a
    third of the constraints (IPOPT's cost grows with their number).
    """
    n = max(12, points // 16)
    return np.geomspace(1e-3, 0.99, n), np.geomspace(1.01, 100.0, n), np.geomspace(1e-3, 1.0, n)


#: relative margin of ``|H_ry|^2`` over half power that the bandwidth band rows require: where the
#: optimum holds a dip of ``|H_ry|`` at a band sample on half power, the exact first crossing (which
#: takes a touch of half power for a crossing) is then unambiguously beyond it
BAND_MARGIN = 1e-6


def _cluster(values: np.ndarray, at: float, upper: float) -> np.ndarray:
    """``at`` and its neighbours ``SPREAD`` away, within ``[min(values), upper]``."""
    return np.clip(at * np.array([1.0 - SPREAD, 1.0, 1.0 + SPREAD]), values.min(), upper)


def moved(values: np.ndarray, at: float, upper: float) -> np.ndarray:
    """``values`` with the three nearest to ``at`` (in log) replaced by ``at`` and its neighbours."""
    new = _cluster(values, at, upper)
    keep = np.argsort(np.abs(np.log(values / at)))[new.size:]
    return np.sort(np.concatenate([values[keep], new]))


def beside(values: np.ndarray, at: float, upper: float) -> np.ndarray:
    """:func:`moved`, except that samples already within ``4 SPREAD`` of ``at`` (in log) stay.

    A worst point that drifts as the design moves (a phase crossover 342.9 -> 339.6 rad/s)
    would otherwise take the samples from where it was, and the solves could alternate between
    two designs, each violating where the other's samples went. Then the three nearest samples
    outside that cluster make way instead.
    """
    distance = np.abs(np.log(values / at))
    near = distance < 4.0 * SPREAD
    new = _cluster(values, at, upper)
    if not near.any() or np.count_nonzero(~near) < new.size:
        return moved(values, at, upper)
    order = np.argsort(np.where(near, np.inf, distance))  # the cluster last: it is not replaced
    return np.sort(np.concatenate([values[order[new.size:]], new]))


@dataclass(frozen=True)
class Samples:
    """Positions of an NLP's movable samples, by name (a missing name: its default).

    The exact check moves them where a sampled constraint failed between samples; a
    re-solve with new samples needs no rebuild. Names and shapes are those the goals
    registered (:meth:`seaopt.tuning.nlp.TuningNLP.default_samples` lists them).
    """

    values: Mapping[str, np.ndarray] = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.values[name]

    def get(self, name: str) -> np.ndarray | None:
        """The positions of ``name``, or ``None`` when not given."""
        return self.values.get(name)

    def replace(self, name: str, value: np.ndarray) -> Samples:
        """A copy with ``name`` at ``value``."""
        return Samples({**self.values, name: np.asarray(value, dtype=float)})
