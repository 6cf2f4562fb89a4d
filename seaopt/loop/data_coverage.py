"""How much of a scenario's frequency-response metrics the measured responses show.

On a measured plant (:mod:`seaopt.loop.measured`) a crossing inside the measured band is
interpolated between measured points; one outside it comes from the fitted model, rescaled at the
band's end. :func:`coverage` says which is which, with the band and its resolution.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from .measured import MeasuredPlant
from .metrics import ScenarioMetrics

__all__ = ["DataCoverage", "coverage"]


@dataclass(frozen=True)
class DataCoverage:
    """The measured band of one scenario and the metrics it does not show.

    Attributes
    ----------
    I_l : float
        The scenario's load inertia [kg m^2].
    name : str
        The measurement (its file).
    band : (float, float)
        Lowest and highest measured frequency [rad/s].
    points_per_decade : (float, float)
        Resolution: measured points per decade at the median gap and at the widest.
    outside : tuple of str
        Crossings of the scenario outside the band (from the fitted model), e.g. ``"bandwidth"``.
    """

    I_l: float
    name: str
    band: tuple[float, float]
    points_per_decade: tuple[float, float]
    outside: tuple[str, ...]


def coverage(measured: MeasuredPlant, m: ScenarioMetrics) -> DataCoverage:
    """Which of ``m``'s crossings (gain and phase crossovers, bandwidth) lie outside the measured band."""
    lo, hi = measured.band(m.I_l)
    named = [("bandwidth", m.bandwidth)]
    named += [(f"gain crossover {c.omega:.4g} rad/s", c.omega) for c in m.crossovers]
    outside = [n for n, w in named if math.isfinite(w) and not lo <= w <= hi]
    beyond = [w for w, _ in m.phase_crossovers if not lo <= w <= hi]
    if beyond:  # a delay's phase crossovers repeat without end: say how many and from where
        outside.append(f"{len(beyond)} phase crossover(s) from {min(beyond):.4g} rad/s")
    per_decade = (1.0 / measured.resolution(m.I_l), 1.0 / measured.resolution(m.I_l, widest=True))
    name = Path(measured.measurement(m.I_l).name).name
    return DataCoverage(m.I_l, name, (lo, hi), per_decade, tuple(outside))
