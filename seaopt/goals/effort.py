"""Control-effort goals: the H-infinity norm of ``H_ru``, of the nominal or of the loaded loop.

Nominal effort (``effort_map = "nominal"``, the report's intent): the nominal loop has
``P = P_n``, so the DOB drops out. In mode ``"rule"`` without a loop delay the norm is a
function of ``K_p`` alone, and where it is monotone along the rule the goal becomes the
exact box bound ``K_p <= K_p^max(level)`` (:class:`~seaopt.goals.effort_rule.EffortRule`):
no rows, and a proof of infeasibility when even the lower bound of ``K_p`` exceeds it.
Otherwise ``|H_ru^n(j w)|^2 <= 10^(level/10)`` on the grid, on movable samples the
exchange step puts around the exact peak, and at ``w -> inf`` (``(lambda + K_p)^2``).

Loaded effort (``effort_map = "loaded"``): the same bound on each loaded loop's ``H_ru``, with
the rows of a peak (:func:`~seaopt.goals.peaks.peak_rows`: grid, movable samples, the DC limit,
where load friction often puts the peak) and the limit at infinity.
A free load makes it unbounded at DC, so it is rejected up front unless ``d_l > 0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..errors import ValidationError
from ..loop.controller import Design
from ..loop.metrics import MetricGrid
from ..loop.refine import peak
from ..loop.responses import LoopSpec, dc_value, response_function
from ..loop.sampled import db
from .base import Goal, Sense
from .batch import GuessBatch
from .context import ExchangeContext, RowBuilder, Scenario
from .control import ControlScenario
from .effort_rule import EffortRule
from .peaks import exchange_peaks, peak_rows
from .sampling import N_REFINE
from .view import Curve, GoalView

__all__ = ["NominalEffort", "LoadedEffort", "effort_peak", "EFFORT_MAPS"]

EFFORT_MAPS = ("nominal", "loaded")


def effort_peak(spec: LoopSpec, design: Design) -> float:
    """Frequency [rad/s] of the exact peak of the nominal effort map ``H_ru^n``."""
    omega = MetricGrid().omega()
    dc = dc_value(spec, "H_ru", design, None)
    _, where = peak(response_function(spec, "H_ru", design, None), omega, dc, at_infinity=True)
    return where if 0.0 < where < math.inf else float(omega[-1])


@dataclass(frozen=True)
class NominalEffort(Goal):
    """Maximum ``||H_ru||_inf`` of the nominal loop (plant = its model, no load) [dB]."""

    key: ClassVar[str] = "effort_max_db"
    unit: ClassVar[str] = "dB"
    sense: ClassVar[Sense] = "max"
    label: ClassVar[str] = "effort ||H_ru||_inf"
    definition: ClassVar[str] = ("sup_w |H_ru(jw)| of the nominal loop (effort_map = \"nominal\", default) "
                                 "or of every loaded loop (\"loaded\", needs d_l > 0)")
    bounds: ClassVar[tuple[float, float]] = (-200.0, 200.0)
    tolerance: ClassVar[tuple[float, float]] = (0.0, 2e-5)  # scipy's norm bisects to 1e-6 relative
    per_scenario: ClassVar[bool] = False
    effort_map: ClassVar[str] = "nominal"

    def options(self) -> dict[str, Any]:
        return {"effort_map": self.effort_map}

    def structure(self) -> tuple[Any, ...]:
        return (self.key, self.effort_map)

    def exact(self, s: Scenario) -> float:
        return s.metrics.effort_nominal_db

    def control(self, c: ControlScenario) -> float:
        return float(db(c.hinf("u", "r", nominal=True)))

    def sampled(self, b: GuessBatch, load: Any) -> np.ndarray:
        h = np.abs(b.response("H_ru", None)).max(axis=1)
        return np.asarray(db(np.maximum(h, b.spec.lam + b.Kp)))

    def rows(self, b: RowBuilder) -> None:
        level = b.level(self)
        if b.fit is not None and b.spec.delay == 0.0 and not self.soft:  # the exact bound is hard
            rule = EffortRule(b.spec, b.fit, b.fit.lo, b.fit.hi)  # type: ignore[attr-defined]
            if rule.monotone:
                self._bound(b, rule)
                return
        bound = 10.0 ** (level / 10.0)
        b.add(f"{self.key}:grid", b.mag2("H_ru", b.grid, 1.0, nominal=True) / bound - 1.0, -math.inf, 0.0)
        refine = b.sample(f"{self.key}:omega", np.geomspace(b.grid[0], b.grid[-1], N_REFINE))
        b.add(f"{self.key}:refine", b.mag2("H_ru", refine, 1.0, nominal=True) / bound - 1.0, -math.inf, 0.0)
        b.add(f"{self.key}:inf", (b.spec.lam + b.Kp) ** 2 / bound - 1.0, -math.inf, 0.0)  # |H_ru^n(j inf)|

    def _bound(self, b: RowBuilder, rule: EffortRule) -> None:
        """The exact box bound ``K_p <= K_p^max(level)``, cached per level."""
        b.state[f"{self.key}:rule"] = rule
        cache: dict[float, float] = {}

        def kp_max(problem: Any) -> float:
            level = problem.requirements.get(self.key).level
            if level not in cache:
                cache[level] = rule.kp_max(level)
            return cache[level]

        def bound(problem: Any, lbx: np.ndarray, ubx: np.ndarray) -> None:
            at = b.x_index("Kp").start
            ubx[at] = max(min(ubx[at], kp_max(problem)), lbx[at])  # empty: the certificate says so

        def certificate(problem: Any) -> str | None:
            k, lo = kp_max(problem), problem.bounds.Kp[0]
            if k >= lo:
                return None
            return (f"the exact nominal effort exceeds `requirements.{self.key}` = "
                    f"{problem.requirements.get(self.key).level:g} dB for every K_p >= {lo:g} "
                    "(it grows monotonically along the damping rule)")

        b.state[f"{self.key}:kp_max"] = kp_max
        b.on_bounds(bound, self.key, "Kp")
        b.on_certificate(certificate)

    def view(self, spec: Any, design: Any, loads: tuple[Any, ...]) -> tuple[GoalView, ...]:
        w = np.geomspace(1e-1, 1e6, 1400)
        h = np.abs(response_function(spec, "H_ru", design, None)(w))
        curves = (Curve("nominal loop", w, np.asarray(db(h))),)
        return (GoalView(f"goal_{self.key}", f"{self.label} (limit {self.level:g} dB)", "frequency [rad/s]",
                         "|H_ru^n(jw)| [dB]", curves, Curve("limit", w, np.full(w.size, self.level)), "max"),)

    def exchange(self, x: ExchangeContext) -> None:
        if self.key in x.violated and f"{self.key}:rule" not in x.state:
            # the nominal effort peaks between grid points: sample around the exact peak
            x.move(f"{self.key}:omega", effort_peak(x.spec, x.design) * np.geomspace(0.97, 1.03, N_REFINE))


@dataclass(frozen=True)
class LoadedEffort(NominalEffort):
    """Maximum ``||H_ru||_inf`` of every loaded loop [dB] (``effort_map = "loaded"``)."""

    per_scenario: ClassVar[bool] = True
    effort_map: ClassVar[str] = "loaded"

    def validate(self, loads: tuple[Any, ...]) -> None:
        if any(ld.d_l == 0.0 for ld in loads):
            raise ValidationError(
                "`requirements.effort_map = \"loaded\"` needs load friction `loads.d_l` > 0 N m s/rad: "
                "with a free load the loaded effort is unbounded at DC, so the bound can never hold")

    def exact(self, s: Scenario) -> float:
        return s.metrics.effort_loaded_db

    def control(self, c: ControlScenario) -> float:
        return float(db(c.hinf("u", "r")))

    def sampled(self, b: GuessBatch, load: Any) -> np.ndarray:
        return np.asarray(db(np.abs(b.response("H_ru", load)).max(axis=1)))

    def rows(self, b: RowBuilder) -> None:
        bound = 10.0 ** (b.level(self) / 10.0)
        peak_rows(b, self.key, "H_ru", bound)  # with d_l > 0 the loaded peak is often at DC
        b.add(f"{self.key}:inf", (b.spec.lam + b.Kp) ** 2 / bound - 1.0, -math.inf, 0.0)  # |H_ru(j inf)|

    def exchange(self, x: ExchangeContext) -> None:
        if self.key in x.violated:
            exchange_peaks(x, self.key, "H_ru", tuple(m.effort_loaded_db > self.level for m in x.scenarios))
