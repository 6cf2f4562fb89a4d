"""Accuracy and speed of the reference response: minimum bandwidth and minimum DC gain of ``H_ry``.

The bandwidth is relative to DC: the first ``omega`` with ``|H_ry(j omega)| =
|H_ry(0)| / sqrt(2)``, with ``H_ry(0)`` the exact limit. It says nothing of accuracy on
its own (a loop with DC gain 0.26 can have a "bandwidth" of 800 rad/s), which is what
:class:`DCGain` is for.

NLP form of the minimum bandwidth: at the design load, the bound ``omega_b >= level`` on
the objective's own first-crossing variable; at every other load ``|H_ry(j w)|^2 >=
|H_ry(0)|^2 / 2`` on a band of ``(0, level]`` (movable ratios of the level, so the exchange
step can put samples on a dip it found between them).

Figures: ``|H_ry(jw) / H_ry(0)|`` [dB] against the half-power line up to the required bandwidth,
with each load's exact bandwidth marked; ``|H_ry(jw)|`` at low frequency against the DC-gain
level, with the exact limit ``|H_ry(0)|`` marked at the left edge.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..loop.controller import Design
from ..loop.metrics import MetricGrid, bandwidth, power_excess
from ..loop.model import Load
from ..loop.refine import crossings
from ..loop.responses import LoopSpec, dc_value, response_function
from ..loop.sampled import db
from .base import Goal, Sense
from .batch import GuessBatch
from .context import ExchangeContext, RowBuilder, Scenario
from .control import ControlScenario
from .sampling import BAND_MARGIN, moved
from .view import Curve, GoalView, Points, load_label

__all__ = ["Bandwidth", "DCGain", "dip_bottom"]

#: frequencies of the bandwidth figure [rad/s]
VIEW_OMEGA = np.geomspace(1e-1, 1e6, 1400)
#: frequencies of the DC-gain figure [rad/s]: the low end, where |H_ry| settles on its DC limit
DC_OMEGA = np.geomspace(1e-3, 1e4, 800)
#: the half-power level relative to DC [dB] (-3.01 dB)
HALF_POWER_DB = float(db(1.0 / math.sqrt(2.0)))


def dip_bottom(spec: LoopSpec, design: Design, load: Load, below: float) -> float | None:
    """Bottom [rad/s] of the first dip of ``|H_ry|`` through half power, if it recovers below ``below``.

    The dip runs from the first crossing (down through ``|H_ry(0)| / sqrt(2)``) to the
    next (back up); both are root-found (:func:`seaopt.loop.refine.crossings`) and the
    bottom is a bounded search between them. ``None`` when ``|H_ry|`` does not come
    back above half power below ``below``: then no sample can be missing there.
    """
    from scipy.optimize import minimize_scalar

    half = 0.5 * abs(dc_value(spec, "H_ry", design, load)) ** 2
    excess = power_excess(response_function(spec, "H_ry", design, load), half)

    found = crossings(excess, MetricGrid(omega_min=min(1e-3, 1e-3 * below), omega_max=below).omega())
    if len(found) < 2:
        return None
    res = minimize_scalar(lambda x: float(excess(np.array([math.exp(x)]))[0]),
                          bounds=(math.log(found[0]), math.log(found[1])), method="bounded",
                          options={"xatol": 1e-12})
    return math.exp(float(res.x))


@dataclass(frozen=True)
class Bandwidth(Goal):
    """Minimum closed-loop bandwidth of ``H_ry`` relative to DC [rad/s]."""

    key: ClassVar[str] = "bandwidth_min"
    unit: ClassVar[str] = "rad/s"
    sense: ClassVar[Sense] = "min"
    label: ClassVar[str] = "bandwidth of H_ry"
    definition: ClassVar[str] = "first w with |H_ry(jw)| = |H_ry(0)| / sqrt(2), H_ry(0) the exact limit"
    bounds: ClassVar[tuple[float, float]] = (0.0, 1e6)
    tolerance: ClassVar[tuple[float, float]] = (1e-6, 0.0)

    def exact(self, s: Scenario) -> float:
        return s.metrics.bandwidth

    def control(self, c: ControlScenario) -> float:
        return c.bandwidth()

    def sampled(self, b: GuessBatch, load: Any) -> np.ndarray:
        return b.first_crossing("H_ry", load, b.dc("H_ry", load) / math.sqrt(2.0))

    def rows(self, b: RowBuilder) -> None:
        level = b.level(self)
        ratios = b.sample(f"{self.key}:band", np.tile(b.bands[2], (b.n_scenarios, 1)), upper=1.0)
        rows = []
        for i in range(b.n_scenarios):
            half = 0.5 * b.dc("H_ry", b.loads[i]) ** 2
            band = level * ratios[i, :]
            rows.append(b.add(f"{self.key}[{i}]", b.mag2("H_ry", band, b.loads[i]) / half - 1.0,
                              BAND_MARGIN, math.inf))

        def free_design_load(problem: Any, lbg: np.ndarray) -> None:
            # at the design load the bound on the objective's first crossing states the goal exactly
            for load, index in zip(problem.loads, rows, strict=True):
                if load == problem.objective.design_load:
                    lbg[index] = -math.inf

        def bound_first_crossing(problem: Any, lbx: np.ndarray, ubx: np.ndarray) -> None:
            if problem.objective.design_load in problem.loads:
                at = b.x_index("log_omega_b").start
                lbx[at] = max(lbx[at], math.log(max(problem.requirements.get(self.key).level, 1e-300)))

        if b.plant == 0:  # a variant's crossing is not the objective's
            b.on_rows(free_design_load)
        b.on_bounds(bound_first_crossing, self.key, "log_omega_b")

    def exchange(self, x: ExchangeContext) -> None:
        ratios = np.array(x.samples[f"{self.key}:band"], dtype=float)
        for i, (load, m) in enumerate(zip(x.loads, x.scenarios, strict=True)):
            freed = load == x.design_load and x.plant == 0  # the objective's crossing states it there
            if not freed and m.bandwidth < self.level:
                dip = dip_bottom(x.spec, x.design, load, self.level)
                if dip is not None:
                    ratios[i] = moved(ratios[i], dip / self.level, 1.0)
        x.move(f"{self.key}:band", ratios)

    def view(self, spec: Any, design: Any, loads: tuple[Any, ...]) -> tuple[GoalView, ...]:
        maps = _relative_maps(spec, design, loads)
        if not maps:
            return ()
        found = [bandwidth(h, dc, MetricGrid().omega()) for _, dc, h in maps]  # the exact metric
        # a decade above the bandwidths and the level: the roll-off beyond is no business of the goal
        top = 10.0 * max([self.level, *(w for w in found if math.isfinite(w))])
        omega = VIEW_OMEGA[VIEW_OMEGA <= max(top, 10.0 * VIEW_OMEGA[0])]
        curves = tuple(Curve(load_label(ld), omega, np.asarray(db(np.abs(h(omega) / dc))))
                       for ld, dc, h in maps)
        points = tuple(self._crossing(w_b) for w_b in found)
        w = np.r_[omega[omega < self.level], self.level] if self.level > 0.0 else omega[:0]
        limit = Curve(f"-3 dB up to {self.level:g} rad/s", w, np.full(w.size, HALF_POWER_DB))
        title = f"{self.label} >= {self.level:g} rad/s: |H_ry| above -3 dB of DC up to it"
        return (GoalView(f"goal_{self.key}", title, "frequency [rad/s]", "|H_ry(jw) / H_ry(0)| [dB]",
                         curves, limit if w.size else None, "min", points=points),)

    def _crossing(self, w_b: float) -> Points:
        """The exact bandwidth ``w_b`` [rad/s] as a point on the half-power line (none if nan)."""
        at = np.array([w_b] if math.isfinite(w_b) else [])
        return Points("bandwidth (first -3 dB crossing)", at, np.full(at.size, HALF_POWER_DB),
                      at < self.level)


def _relative_maps(spec: LoopSpec, design: Design, loads: tuple[Load, ...]) -> list[tuple[Load, float, Any]]:
    """``(load, H_ry(0), H_ry)`` of every load with a finite, nonzero DC value.

    Without one the bandwidth relative to DC does not exist (nan, violated): nothing to draw.
    """
    out = []
    for ld in loads:
        dc = dc_value(spec, "H_ry", design, ld)
        if math.isfinite(dc) and dc != 0.0:
            out.append((ld, dc, response_function(spec, "H_ry", design, ld)))
    return out


@dataclass(frozen=True)
class DCGain(Goal):
    """Minimum DC gain ``|H_ry(0)|`` of the reference response (static accuracy) [-]."""

    key: ClassVar[str] = "dc_gain_min"
    unit: ClassVar[str] = "-"
    sense: ClassVar[Sense] = "min"
    label: ClassVar[str] = "DC gain |H_ry(0)|"
    definition: ClassVar[str] = "|H_ry(0)|, the exact limit of the reference-to-torque map at s = 0"
    bounds: ClassVar[tuple[float, float]] = (0.0, 10.0)
    tolerance: ClassVar[tuple[float, float]] = (1e-9, 1e-11)

    def exact(self, s: Scenario) -> float:
        return abs(s.metrics.dc_gain)

    def control(self, c: ControlScenario) -> float:
        return abs(c.dc())

    def sampled(self, b: GuessBatch, load: Any) -> np.ndarray:
        return np.abs(b.dc("H_ry", load))

    def rows(self, b: RowBuilder) -> None:
        level = b.level(self)
        for i in range(b.n_scenarios):
            b.add(f"{self.key}[{i}]", b.dc("H_ry", b.loads[i]) ** 2 - level ** 2, 0.0, math.inf)

    def view(self, spec: Any, design: Any, loads: tuple[Any, ...]) -> tuple[GoalView, ...]:
        curves, points = [], []
        for ld in loads:
            curves.append(Curve(load_label(ld), DC_OMEGA,
                                np.abs(response_function(spec, "H_ry", design, ld)(DC_OMEGA))))
            dc = abs(dc_value(spec, "H_ry", design, ld))  # the exact limit: the goal's value
            # a log axis has no w = 0: the limit is marked at the axis' left edge
            points.append(Points("|H_ry(0)|, the DC limit", DC_OMEGA[:1], np.array([dc]),
                                 np.array([not dc >= self.level])))
        title = f"{self.label} >= {self.level:g}: the DC limit (left edge) above the level"
        return (GoalView(f"goal_{self.key}", title, "frequency [rad/s]", "|H_ry(jw)| [N m/N m]",
                         tuple(curves), Curve("level", DC_OMEGA, np.full(DC_OMEGA.size, self.level)), "min",
                         points=tuple(points), verdict="points"),)
