"""Independent cross-check of the exact metrics through python-control.

Every goal of the problem is recomputed by its own python-control route
(:meth:`seaopt.goals.base.Goal.control`, built on :mod:`seaopt.goals.control`) and
compared within the goal's stated tolerance. Beside the goals, every scenario's
core quantities are always compared:

============================  =================================================
quantity                      python-control route
============================  =================================================
DC gain of ``H_ry``           Richardson extrapolation of ``Re H_ry(j eps)``
bandwidth (the objective's)   first gain crossover of ``sqrt(2) H_ry / H_ry(0)``
transparency crossover        dense log grid of the block-diagram ``H_qly``
stability                     eigenvalues of the interconnection's A matrix (with
                              a loop delay: of the loop with an order-8 Pade
                              block; only the verdict is compared)
============================  =================================================

A value agrees when ``|seaopt - control| <= rtol * max(|seaopt|, |control|) + atol``.

On a measured plant (:mod:`seaopt.loop.measured`) the two routes interpolate the same measured
points differently (seaopt by cubic splines of log-magnitude and phase over ``log w``,
python-control by a cubic spline of the real and imaginary parts over ``w``), so what the data
show agrees only to the interpolation's resolution: ``rtol`` is at least ``h^2`` for the bandwidth
and every goal seen on the data, with ``h`` the median gap between measured frequencies in ``log w``
(:func:`data_rtol`; a crossing in a sparser stretch may disagree more, and the check then says so).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .goals.base import Goal
from .goals.context import Scenario
from .goals.control import ControlScenario, first_dense_crossing
from .loop.controller import Design
from .loop.metrics import ScenarioMetrics
from .loop.model import Load
from .loop.responses import LoopSpec
from .loop.sampled import expected_origin_poles, split_origin

if TYPE_CHECKING:  # python-control loads where it is used
    from .loop.diagram import Diagrams

__all__ = ["Comparison", "CrossCheck", "cross_check", "merged", "data_rtol", "transparency_crossover",
           "TOLERANCES"]

#: core quantity -> (rtol, atol) of agreement between the two routes
TOLERANCES: dict[str, tuple[float, float]] = {
    "dc_gain": (1e-9, 1e-11),
    "bandwidth": (1e-6, 0.0),
    "w0db": (1e-5, 0.0),
    "spectral_abscissa": (1e-6, 1e-6),
    "stable": (0.0, 0.0),
}


@dataclass(frozen=True)
class Comparison:
    """One metric computed two ways."""

    metric: str
    I_l: float
    seaopt: float
    control: float
    discrepancy: float
    tolerance: float
    agrees: bool


@dataclass(frozen=True)
class CrossCheck:
    """Verdict of the python-control cross-check over every scenario.

    Attributes
    ----------
    agrees : bool
        Every comparison is within tolerance.
    max_discrepancy : float
        Largest ``discrepancy / tolerance`` ratio (<= 1 when all agree).
    comparisons : tuple of Comparison
        Every metric of every scenario.
    """

    agrees: bool
    max_discrepancy: float
    comparisons: tuple[Comparison, ...]

    @property
    def disagreements(self) -> tuple[Comparison, ...]:
        """The comparisons outside tolerance."""
        return tuple(c for c in self.comparisons if not c.agrees)


def compare(
    metric: str, I_l: float, ours: float, theirs: float, tolerance: tuple[float, float]
) -> Comparison:
    """``ours`` against ``theirs`` within ``(rtol, atol)``; infinities and nan agree only with themselves."""
    rtol, atol = tolerance
    if math.isinf(ours) or math.isinf(theirs) or math.isnan(ours) or math.isnan(theirs):
        same = (ours == theirs) or (math.isnan(ours) and math.isnan(theirs))
        return Comparison(metric, I_l, ours, theirs, 0.0 if same else math.inf, atol, same)
    tol = rtol * max(abs(ours), abs(theirs)) + atol
    gap = abs(ours - theirs)
    return Comparison(metric, I_l, ours, theirs, gap, tol, gap <= tol)


def data_rtol(spec: LoopSpec, load: Load) -> float:
    """The resolution of the measured plant at ``load`` as a relative tolerance (0 without data)."""
    if spec.measured is None:
        return 0.0
    return (math.log(10.0) * spec.measured.resolution(load.I_l)) ** 2


def _on_data(tolerance: tuple[float, float], rtol: float) -> tuple[float, float]:
    return max(tolerance[0], rtol), tolerance[1]


def _core(spec: LoopSpec, c: ControlScenario, m: ScenarioMetrics, w0: float) -> list[Comparison]:
    I_l = c.load.I_l
    seen = _on_data(TOLERANCES["bandwidth"], data_rtol(spec, c.load))
    out = [compare("dc_gain", I_l, m.dc_gain, c.dc(), TOLERANCES["dc_gain"]),
           compare("bandwidth", I_l, m.bandwidth, c.bandwidth(), seen),
           compare("w0db", I_l, m.w0db, w0, TOLERANCES["w0db"])]
    poles = np.linalg.eigvals(c.closed_loop().A)
    n_origin, rest = split_origin(poles)
    abscissa = float(np.max(rest.real)) if rest.size else -math.inf
    expected = expected_origin_poles(c.load, spec.filt.active)
    stable = abscissa < 0.0 and n_origin == expected
    if spec.delay == 0.0:  # with a delay seaopt reports the delay-free poles; Pade adds its own
        out.append(compare("spectral_abscissa", I_l, m.stability.spectral_abscissa, abscissa,
                           TOLERANCES["spectral_abscissa"]))
    out.append(compare("stable", I_l, float(m.stable), float(stable), TOLERANCES["stable"]))
    return out


def transparency_crossover(spec: LoopSpec, design: Design, load: Load, diagrams: Diagrams) -> float:
    """First crossing of ``|H_qly| = 1`` [rad/s] on the block diagram's transparency loop."""
    from .loop.systems import map_response_function

    qly = map_response_function(spec, "H_qly", design, load, diagrams)
    fast = map_response_function(spec, "H_qly", design, load, diagrams, modal=True)
    return first_dense_crossing(lambda w: np.abs(qly(w)), 1.0, locate=lambda w: np.abs(fast(w)))


def cross_check(
    spec: LoopSpec, design: Design, loads: tuple[Load, ...], metrics: tuple[ScenarioMetrics, ...],
    goals: tuple[Goal, ...] = (), diagrams: Diagrams | None = None,
) -> CrossCheck:
    """Recompute ``metrics`` (one per load) and every goal's metric through python-control and compare.

    ``diagrams`` keeps the open block diagrams between calls (:mod:`seaopt.loop.diagram`): a caller
    that checks many designs of one problem passes the same store, and each design then costs one
    LFT per diagram instead of a new interconnection.

    Examples
    --------
    >>> from seaopt.loop.model import TABLE1, Load, lumped_actuator
    >>> from seaopt.loop.controller import BUTTERWORTH2
    >>> from seaopt.loop.metrics import scenario_metrics
    >>> from seaopt.goals import PhaseMargin
    >>> from seaopt.references import PREVIOUS_DESIGN
    >>> act = lumped_actuator(TABLE1)
    >>> spec = LoopSpec(act, act, BUTTERWORTH2)
    >>> loads = (Load(I_l=0.04),)
    >>> m = tuple(scenario_metrics(spec, PREVIOUS_DESIGN, ld) for ld in loads)
    >>> cross_check(spec, PREVIOUS_DESIGN, loads, m, (PhaseMargin(45.0),)).agrees
    True
    """
    from .loop.diagram import Diagrams

    kept = Diagrams() if diagrams is None else diagrams
    comps: list[Comparison] = []
    shared: dict[str, object] = {}  # load-independent python-control values, computed once per design
    w0 = transparency_crossover(spec, design, loads[0], kept)  # any load: H_qly ignores it
    for load, m in zip(loads, metrics, strict=True):
        c = ControlScenario(spec, design, load, shared, kept)
        comps += _core(spec, c, m, w0)
        s = Scenario(spec, design, load, m)
        rtol = data_rtol(spec, load)
        comps += [compare(g.key, load.I_l, float(g.exact(s)), float(g.control(c)),
                          _on_data(g.agreement(c), rtol) if g.on_data else g.agreement(c)) for g in goals]
    ratio = max(
        (c.discrepancy / c.tolerance if c.tolerance > 0 else (0.0 if c.agrees else math.inf)) for c in comps
    )
    return CrossCheck(agrees=all(c.agrees for c in comps), max_discrepancy=ratio, comparisons=tuple(comps))


def merged(checks: list[tuple[str, CrossCheck]]) -> CrossCheck:
    """One verdict of several cross-checks; a non-empty label prefixes its comparisons' metrics."""
    comps = tuple(dataclasses.replace(c, metric=f"{label}: {c.metric}") if label else c
                  for label, check in checks for c in check.comparisons)
    return CrossCheck(agrees=all(check.agrees for _, check in checks),
                      max_discrepancy=max(check.max_discrepancy for _, check in checks), comparisons=comps)
