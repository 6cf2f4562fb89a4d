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
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import casadi as ca
import numpy as np

from .base import Goal, Sense
from .context import ExchangeContext, GuessBatch, RowBuilder, Scenario
from .control import ControlScenario
from .sampling import N_REFINE, moved

__all__ = ["PhaseMargin", "DelayMargin", "GainMargin", "ELLIPSE_ASPECT"]

#: minor / major semi-axis of the gain-margin ellipse: thin, so it excludes little beyond the
#: segment, yet wide enough that a grid sample near a phase crossover falls inside it
ELLIPSE_ASPECT = 0.03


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
                refine[i] = moved(refine[i], w, math.inf)
        x.move(f"{self.key}:omega", refine)
