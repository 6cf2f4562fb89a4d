"""Peak goals: ``sup_w |H(jw)|`` of the reference, disturbance and noise maps.

NLP form: ``|H(j w_k)|^2 <= 10^(level/10)`` on the problem's grid at every load, on
movable samples per load, and at ``w = 0`` (the exact symbolic DC limit). A peak between
grid points is caught by the exact check (a
bounded search around the grid maximum, the DC limit and the limit at infinity); the
exchange step then puts the movable samples around the exact peak and the NLP re-solves
without a rebuild.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..loop.metrics import MetricGrid
from ..loop.refine import peak
from ..loop.responses import dc_value, response_function
from ..loop.sampled import db
from .base import Goal, Sense
from .batch import GuessBatch
from .context import ExchangeContext, RowBuilder, Scenario
from .control import ControlScenario, map_peak
from .sampling import N_REFINE, moved
from .view import Curve, GoalView, load_label

__all__ = ["PeakGoal", "PeakRy", "PeakDy", "PeakNy", "peak_rows", "exchange_peaks"]


@dataclass(frozen=True)
class PeakGoal(Goal):
    """Maximum peak of one closed-loop map over frequency [dB] (subclasses name the map)."""

    unit: ClassVar[str] = "dB"
    sense: ClassVar[Sense] = "max"
    bounds: ClassVar[tuple[float, float]] = (-200.0, 200.0)
    # the python-control peak is a dense-grid maximum refined by a bounded search (xatol 1e-12)
    tolerance: ClassVar[tuple[float, float]] = (0.0, 1e-6)
    map_name: ClassVar[str]
    metric_field: ClassVar[str]

    def exact(self, s: Scenario) -> float:
        return float(getattr(s.metrics, self.metric_field))

    def control(self, c: ControlScenario) -> float:
        return float(db(map_peak(c.spec, c.design, c.load, self.map_name, c.diagrams)))

    def sampled(self, b: GuessBatch, load: Any) -> np.ndarray:
        return np.asarray(db(np.abs(b.response(self.map_name, load)).max(axis=1)))

    def rows(self, b: RowBuilder) -> None:
        peak_rows(b, self.key, self.map_name, 10.0 ** (b.level(self) / 10.0))

    def view(self, spec: Any, design: Any, loads: tuple[Any, ...]) -> tuple[GoalView, ...]:
        w = np.geomspace(1e-1, 1e6, 1400)
        curves = tuple(Curve(load_label(ld), w, np.asarray(db(np.abs(
            response_function(spec, self.map_name, design, ld)(w))))) for ld in loads)
        limit = Curve("limit", w, np.full(w.size, self.level))
        return (GoalView(f"goal_{self.key}", f"{self.label} (limit {self.level:g} dB)", "frequency [rad/s]",
                         f"{self.label} [dB]", curves, limit, "max"),)

    def exchange(self, x: ExchangeContext) -> None:
        if self.key in x.violated:
            exchange_peaks(x, self.key, self.map_name,
                           tuple(float(getattr(m, self.metric_field)) > self.level for m in x.scenarios))


def peak_rows(b: RowBuilder, key: str, map_name: str, bound: Any) -> None:
    """``|H(jw)|^2 <= bound`` of every load: on the grid, on movable samples ``key:omega``, at DC.

    Shared by every goal on the peak of a loaded map (the peaks, the loaded effort).
    """
    default = np.tile(np.geomspace(b.grid[0], b.grid[-1], N_REFINE), (b.n_scenarios, 1))
    refine = b.sample(f"{key}:omega", default)
    for i in range(b.n_scenarios):
        b.add(f"{key}[{i}]", b.mag2(map_name, b.grid, b.loads[i]) / bound - 1.0, -math.inf, 0.0)
        b.add(f"{key}:refine[{i}]", b.mag2(map_name, refine[i, :], b.loads[i]) / bound - 1.0,
              -math.inf, 0.0)
        # the supremum includes w = 0, below the grid: the exact DC limit as its own row
        b.add(f"{key}:dc[{i}]", b.dc(map_name, b.loads[i]) ** 2 / bound - 1.0, -math.inf, 0.0)
    dc = b.fixed_dc(map_name)
    b.on_certificate(lambda problem: _dc_proof(problem, key, map_name, dc))


def _dc_proof(problem: Any, key: str, map_name: str, dc: Callable[[float], float | None]) -> str | None:
    """Why a DC limit no design changes proves the problem infeasible (``None``: it does not)."""
    level = problem.requirements.get(key).level
    for load in problem.loads:
        value = dc(load.I_l)
        # a hair of slack: a level equal to the DC value up to rounding is no proof
        at_dc = math.nan if value is None else float(db(abs(value)))
        if at_dc > level + 1e-9:
            return (f"`requirements.{key}` = {level:g} dB is below |{map_name}(0)| = {at_dc:g} dB at "
                    f"I_l = {load.I_l:g} kg m^2, a DC value that no K_p, K_d or w_c changes")
    return None


def exchange_peaks(x: ExchangeContext, key: str, map_name: str, violated: tuple[bool, ...]) -> None:
    """Move the samples ``key:omega`` of every violated load around its exact peak (:func:`peak_rows`)."""
    refine = np.array(x.samples[f"{key}:omega"], dtype=float)
    for i, load in enumerate(x.loads):
        if violated[i]:
            h = response_function(x.spec, map_name, x.design, load)
            dc = dc_value(x.spec, map_name, x.design, load)
            _, where = peak(h, MetricGrid().omega(), dc, at_infinity=True)
            if 0.0 < where < math.inf:  # a peak at DC or infinity has its own row
                refine[i] = moved(refine[i], where, math.inf)  # earlier peaks keep their samples
    x.move(f"{key}:omega", refine)


@dataclass(frozen=True)
class PeakRy(PeakGoal):
    """Maximum peak of ``|H_ry|`` (reference tracking resonance) [dB]."""

    key: ClassVar[str] = "peak_ry_max_db"
    label: ClassVar[str] = "peak of |H_ry|"
    definition: ClassVar[str] = "sup_w |H_ry(jw)| (DC included), reference -> torque"
    map_name: ClassVar[str] = "H_ry"
    metric_field: ClassVar[str] = "peak_ry_db"


@dataclass(frozen=True)
class PeakDy(PeakGoal):
    """Maximum peak of ``|H_dy|`` (input disturbance to torque) [dB]."""

    key: ClassVar[str] = "peak_dy_max_db"
    label: ClassVar[str] = "peak of |H_dy|"
    definition: ClassVar[str] = "sup_w |H_dy(jw)|, input disturbance -> torque"
    map_name: ClassVar[str] = "H_dy"
    metric_field: ClassVar[str] = "peak_dy_db"


@dataclass(frozen=True)
class PeakNy(PeakGoal):
    """Maximum peak of ``|H_ny|`` (measurement noise to torque) [dB]."""

    key: ClassVar[str] = "peak_ny_max_db"
    label: ClassVar[str] = "peak of |H_ny|"
    definition: ClassVar[str] = "sup_w |H_ny(jw)|, torque-sensor noise -> torque"
    map_name: ClassVar[str] = "H_ny"
    metric_field: ClassVar[str] = "peak_ny_db"
