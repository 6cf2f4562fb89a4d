"""Stability-margin goals: phase margin, delay margin and gain margin of the loop gain ``L``.

The phase and delay margins share one NLP variable per scenario, the *last* gain
crossover ``omega_g`` (:meth:`~seaopt.goals.context.RowBuilder.last_gain_crossover`):
``|L(j omega_g)| = 1`` and ``|L| <= 1`` on a band above it. At it, ``Re L >= -cos(PM)``
(the angular distance of a unit-circle point from -1) and ``pi + atan2(Im L, Re L) >=
omega_g DM`` (the lag a pure delay must add). Lower crossovers are not constrained in
the NLP; the exact check covers every crossover.

The gain margin ``|GM| >= g_dB`` says that the Nyquist curve does not meet the segment
``[-g, -1/g]`` of the negative real axis (``g = 10^(g_dB/20)``). Its NLP form keeps every
sample of ``L`` outside the thin ellipse whose major axis is that segment (exact on the
real axis, so exact at a sample on a phase crossover), on the problem's grid and on
movable samples that the exchange step puts on the phase crossovers the exact check
finds violated.

Figures (:meth:`~seaopt.goals.base.Goal.view`): the Nyquist curve of ``L`` with the forbidden
sector of the phase margin (the unit disk within ``PM`` of -1) or the forbidden segment of the
gain margin, and the lag at each gain crossover against the lag ``w DM`` a delay adds. The
marked crossovers are those of the exact metric (:func:`seaopt.loop.metrics.margins`), each
flagged by the goal's own comparison.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from ..loop.metrics import Crossover, MetricGrid, margins
from ..loop.responses import response_function
from .base import Goal, Sense
from .batch import GuessBatch
from .context import ExchangeContext, RowBuilder, Scenario
from .control import ControlScenario
from .sampling import N_REFINE, beside
from .view import Curve, GoalView, Points, Region, load_label

__all__ = ["PhaseMargin", "DelayMargin", "GainMargin", "ELLIPSE_ASPECT", "loop_crossings", "lag_deg"]

#: minor / major semi-axis of the gain-margin ellipse: thin, so it excludes little beyond the
#: segment, yet wide enough that a grid sample near a phase crossover falls inside it
ELLIPSE_ASPECT = 0.03
#: frequencies of the margin figures [rad/s] (as the disk margin's Nyquist view)
VIEW_OMEGA = np.geomspace(1e-1, 1e6, 2000)
_NYQUIST_AXES = ("Re L(jw) [-]", "Im L(jw) [-]")

Loop = Callable[[np.ndarray], np.ndarray]


def loop_crossings(spec: Any, design: Any, load: Any) -> tuple[Loop, tuple[Crossover, ...],
                                                                tuple[tuple[float, float], ...]]:
    """``L`` of one scenario with its gain and phase crossovers, as the exact metric finds them.

    Returns
    -------
    L : callable
        ``omega [rad/s] -> L(j omega)`` (:func:`seaopt.loop.responses.response_function`).
    crossovers : tuple of Crossover
        Gain crossovers with their phase [deg] and delay [s] margins.
    phase_crossovers : tuple of (float, float)
        ``(omega [rad/s], gain margin [dB])`` where ``L`` crosses the negative real axis.
    """
    h = response_function(spec, "L", design, load)
    cross, phases = margins(h, MetricGrid().omega())
    return h, cross, phases


def _nyquist_curve(h: Loop, load: Any) -> Curve:
    values = h(VIEW_OMEGA)
    return Curve(load_label(load), values.real, values.imag)


def _at(h: Loop, omega: list[float]) -> np.ndarray:
    """``L`` at the given frequencies [rad/s] (an empty array for none)."""
    return h(np.asarray(omega, dtype=float))


def lag_deg(values: np.ndarray) -> np.ndarray:
    """``(arg L + 180) mod 360`` [deg], the lag a delay may add before ``L`` reaches -180 deg.

    As :func:`seaopt.loop.metrics.margins` measures it at a crossover; the jumps where ``L``
    crosses the negative real axis are broken by a nan, so a figure draws no vertical line.
    """
    lag = np.degrees(np.mod(np.angle(values) + math.pi, 2.0 * math.pi))
    lag[1:][np.abs(np.diff(lag)) > 180.0] = math.nan
    return lag


@dataclass(frozen=True)
class PhaseMargin(Goal):
    """Minimum phase margin over every gain crossover [deg]."""

    key: ClassVar[str] = "phase_margin_deg"
    unit: ClassVar[str] = "deg"
    sense: ClassVar[Sense] = "min"
    label: ClassVar[str] = "phase margin"
    definition: ClassVar[str] = "min over gain crossovers (|L(jw)| = 1) of 180 deg - |arg L(jw)|"
    bounds: ClassVar[tuple[float, float]] = (0.0, 180.0)
    tolerance: ClassVar[tuple[float, float]] = (1e-6, 1e-6)

    def exact(self, s: Scenario) -> float:
        return s.metrics.phase_margin_deg

    def control(self, c: ControlScenario) -> float:
        return c.margins()[0]

    def sampled(self, b: GuessBatch, load: object) -> np.ndarray:
        return b.margins(load)[0]  # type: ignore[arg-type]

    def rows(self, b: RowBuilder) -> None:
        lwg, level = b.last_gain_crossover(), b.level(self)
        for i in range(b.n_scenarios):
            re, _ = b.value("L", ca.exp(lwg[i]), b.loads[i])
            b.add(f"{self.key}[{i}]", re + ca.cos(level * math.pi / 180.0), 0.0, math.inf)

    def view(self, spec: Any, design: Any, loads: tuple[Any, ...]) -> tuple[GoalView, ...]:
        curves, points = [], []
        for ld in loads:
            h, cross, _ = loop_crossings(spec, design, ld)
            at = _at(h, [c.omega for c in cross])  # on the unit circle, to the root-finder's tolerance
            curves.append(_nyquist_curve(h, ld))
            points.append(Points("gain crossovers (|L| = 1)", at.real, at.imag,
                                 np.array([c.pm_deg < self.level for c in cross], dtype=bool)))
        # the crossings of the unit circle within PM of -1, drawn as the wedge of the unit disk
        arc = np.radians(np.linspace(180.0 - self.level, 180.0 + self.level, 181))
        sector = Region(f"phase margin < {self.level:g} deg", np.r_[0.0, np.cos(arc), 0.0],
                        np.r_[0.0, np.sin(arc), 0.0])
        title = f"{self.label} >= {self.level:g} deg: L crosses |L| = 1 off the red sector"
        return (GoalView(f"goal_{self.key}", title, *_NYQUIST_AXES, tuple(curves), None, "min",
                         kind="nyquist", points=tuple(points), regions=(sector,), verdict="points"),)


@dataclass(frozen=True)
class DelayMargin(Goal):
    """Minimum delay margin over every gain crossover [s]."""

    key: ClassVar[str] = "delay_margin_s"
    unit: ClassVar[str] = "s"
    sense: ClassVar[Sense] = "min"
    label: ClassVar[str] = "delay margin"
    definition: ClassVar[str] = "min over gain crossovers of (arg L(jw) + 180 deg mod 360 deg) / w"
    bounds: ClassVar[tuple[float, float]] = (0.0, 10.0)
    tolerance: ClassVar[tuple[float, float]] = (1e-6, 1e-12)

    def exact(self, s: Scenario) -> float:
        return s.metrics.delay_margin_s

    def control(self, c: ControlScenario) -> float:
        return c.margins()[1]

    def sampled(self, b: GuessBatch, load: object) -> np.ndarray:
        return b.margins(load)[1]  # type: ignore[arg-type]

    def rows(self, b: RowBuilder) -> None:
        lwg, level = b.last_gain_crossover(), b.level(self)
        for i in range(b.n_scenarios):
            wg = ca.exp(lwg[i])
            re, im = b.value("L", wg, b.loads[i])
            b.add(f"{self.key}[{i}]", math.pi + ca.atan2(im, re) - wg * level, 0.0, math.inf)

    def view(self, spec: Any, design: Any, loads: tuple[Any, ...]) -> tuple[GoalView, ...]:
        curves, points = [], []
        for ld in loads:
            h, cross, _ = loop_crossings(spec, design, ld)
            curves.append(Curve(load_label(ld), VIEW_OMEGA, lag_deg(h(VIEW_OMEGA))))
            # the lag at a crossover is dm_s * omega: the metric's own value, not re-measured
            points.append(Points("gain crossovers (|L| = 1)", np.array([c.omega for c in cross]),
                                 np.degrees([c.dm_s * c.omega for c in cross]),
                                 np.array([c.dm_s < self.level for c in cross], dtype=bool)))
        # no lag reaches 360 deg: above 2 pi / DM every crossover breaks the goal, the line stops there
        top = min(float(VIEW_OMEGA[-1]), 2.0 * math.pi / self.level if self.level > 0.0 else math.inf)
        w = np.r_[VIEW_OMEGA[VIEW_OMEGA < top], top]
        limit = Curve(f"lag of a {1e3 * self.level:g} ms delay, w DM", w, np.degrees(w * self.level))
        title = f"{self.label} >= {1e3 * self.level:g} ms: lag at each gain crossover >= w DM"
        return (GoalView(f"goal_{self.key}", title, "frequency [rad/s]",
                         "lag before -180 deg, (arg L + 180) mod 360 [deg]", tuple(curves), limit, "min",
                         points=tuple(points), verdict="points"),)


@dataclass(frozen=True)
class GainMargin(Goal):
    """Minimum gain margin [dB]: ``|GM|`` of the phase crossover closest to 0 dB (inf without one)."""

    key: ClassVar[str] = "gain_margin_db"
    unit: ClassVar[str] = "dB"
    sense: ClassVar[Sense] = "min"
    label: ClassVar[str] = "gain margin |GM|"
    definition: ClassVar[str] = ("min over phase crossovers (Im L = 0, Re L < 0) of |20 log10 |L(jw)||; "
                                 "inf without one")
    bounds: ClassVar[tuple[float, float]] = (0.0, 60.0)
    tolerance: ClassVar[tuple[float, float]] = (1e-6, 1e-6)

    def exact(self, s: Scenario) -> float:
        return abs(s.metrics.gain_margin_db)

    def control(self, c: ControlScenario) -> float:
        return abs(c.margins()[2])

    def sampled(self, b: GuessBatch, load: object) -> np.ndarray:
        return np.abs(b.margins(load)[2])  # type: ignore[arg-type]

    def rows(self, b: RowBuilder) -> None:
        level = b.level(self)
        g = 10.0 ** (level / 20.0)
        centre, major = 0.5 * (g + 1.0 / g), ca.fmax(0.5 * (g - 1.0 / g), 1e-9)  # 0 dB: no segment
        minor = ELLIPSE_ASPECT * major
        default = np.tile(np.geomspace(b.grid[0], b.grid[-1], N_REFINE), (b.n_scenarios, 1))
        refine = b.sample(f"{self.key}:omega", default)
        for i in range(b.n_scenarios):
            for tag, omega in (("grid", b.grid), ("refine", refine[i, :])):
                w = ca.vec(omega).T
                re, im = b.map("L").map(w.numel())(w, b.Kp, b.Kd, b.wc, b.loads[i], b.d_l)
                outside = ((re + centre) / major) ** 2 + (im / minor) ** 2 - 1.0
                b.add(f"{self.key}:{tag}[{i}]", outside, 0.0, math.inf)

    def exchange(self, x: ExchangeContext) -> None:
        if self.key not in x.violated:
            return
        refine = np.array(x.samples[f"{self.key}:omega"], dtype=float)
        for i, m in enumerate(x.scenarios):
            bad = [w for w, gm in m.phase_crossovers if abs(gm) < self.level]
            if bad:  # the worst crossover in the middle, the samples beside it
                w = min(bad, key=lambda w: abs(dict(m.phase_crossovers)[w]))
                refine[i] = beside(refine[i], w, math.inf)
        x.move(f"{self.key}:omega", refine)

    def view(self, spec: Any, design: Any, loads: tuple[Any, ...]) -> tuple[GoalView, ...]:
        curves, points = [], []
        for ld in loads:
            h, _, phases = loop_crossings(spec, design, ld)
            at = _at(h, [w for w, _ in phases])
            curves.append(_nyquist_curve(h, ld))
            points.append(Points("phase crossovers (Re L < 0)", at.real, np.zeros(at.size),
                                 np.array([abs(gm) < self.level for _, gm in phases], dtype=bool)))
        g = 10.0 ** (self.level / 20.0)
        segment = Region(f"|GM| < {self.level:g} dB: [{-g:.3g}, {-1.0 / g:.3g}]",
                         np.array([-g, -1.0 / g]), np.zeros(2), closed=False)
        title = f"gain margin >= {self.level:g} dB: L crosses the real axis off the red segment"
        return (GoalView(f"goal_{self.key}", title, *_NYQUIST_AXES, tuple(curves), None, "min",
                         kind="nyquist", points=tuple(points), regions=(segment,), verdict="points"),)
