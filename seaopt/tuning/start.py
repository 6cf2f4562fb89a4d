"""What the NLP's start rules read at a start design: its exact crossings, per load and plant."""

from __future__ import annotations

import math

import numpy as np

from ..goals.context import Scenario, StartContext
from ..loop.controller import Design
from ..loop.metrics import LoopCrossings, ScenarioMetrics, load_metrics, loop_crossings
from ..problem import TuningProblem

__all__ = ["start_context", "soft_start"]


def start_context(problem: TuningProblem, design: Design) -> StartContext:
    """The exact crossings of ``design`` on every load and plant variant of ``problem``, and its levels.

    Without soft goals no start rule reads a peak or a pole, so only the crossings are computed;
    with them, the full metrics (:func:`soft_start` reads them too).
    """
    specs = (problem.spec(), *problem.variant_specs())
    if problem.requirements.soft:
        full = tuple(load_metrics(s, design, problem.loads, problem.objective.weight) for s in specs)
        soft = soft_start(problem, design, full[0], full[1:])
        plants = tuple(tuple(LoopCrossings.of(m) for m in metrics) for metrics in full)
    else:
        soft = soft_start(problem, design, ())
        plants = tuple(tuple(loop_crossings(s, design, ld) for ld in problem.loads) for s in specs)
    load = problem.objective.design_load
    point = next((c for c, ld in zip(plants[0], problem.loads, strict=True) if ld == load), None)
    point = loop_crossings(problem.spec(), design, load) if point is None else point
    levels = {g.key: g.level for g in problem.requirements if g.numeric}
    per_variant = tuple(StartContext(design, v, point, soft, levels=levels) for v in plants[1:])
    return StartContext(design, plants[0], point, soft, per_variant, levels=levels)


def soft_start(problem: TuningProblem, design: Design, scenarios: tuple[ScenarioMetrics, ...],
               variants: tuple[tuple[ScenarioMetrics, ...], ...] = ()) -> float:
    """The worst exact normalised value of the soft goals at ``design`` (1 without soft goals).

    ``scenarios``: metrics per load on the nominal plant; ``variants``: the same per variant.
    Without soft goals nothing reads it (the NLP has no bound ``t``).
    """
    if not problem.requirements.soft:
        return 1.0
    plants = ((problem.spec(), scenarios), *zip(problem.variant_specs(), variants, strict=True))
    worst = 0.0
    for goal in problem.requirements:
        if goal.soft:
            values = tuple(goal.exact(Scenario(spec, design, ld, m)) for spec, metrics in plants
                           for ld, m in zip(problem.loads, metrics, strict=True))
            worst = max(worst, float(goal.normalised_value(goal.worst(values))))
    # a start on the bound is feasible for the relaxed rows; beyond the variable's range it is clipped
    return float(np.clip(worst * 1.01, 1e-6, 1e6)) if math.isfinite(worst) else 1e6
