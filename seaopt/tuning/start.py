"""What the NLP's start rules read at a start design: its exact metrics, per load and plant."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..evaluate import design_point
from ..goals.context import Scenario, StartContext
from ..loop.controller import Design
from ..loop.metrics import scenario_metrics
from ..problem import TuningProblem

__all__ = ["start_context", "soft_start"]


def start_context(problem: TuningProblem, design: Design) -> StartContext:
    """The exact metrics of ``design`` on every load and plant variant of ``problem``, and its levels."""
    spec = problem.spec()
    w = problem.objective.weight
    scenarios = tuple(scenario_metrics(spec, design, load, w) for load in problem.loads)
    variants = tuple(tuple(scenario_metrics(vs, design, load, w) for load in problem.loads)
                     for vs in problem.variant_specs())
    point = design_point(problem, design, scenarios)
    soft = soft_start(problem, design, scenarios, variants)
    levels = {g.key: g.level for g in problem.requirements if g.numeric}
    per_variant = tuple(StartContext(design, v, point, soft, levels=levels) for v in variants)
    return StartContext(design, scenarios, point, soft, per_variant, levels=levels)


def soft_start(problem: TuningProblem, design: Design, scenarios: tuple[Any, ...],
               variants: tuple[tuple[Any, ...], ...] = ()) -> float:
    """The worst exact normalised value of the soft goals at ``design`` (1 without soft goals).

    ``scenarios``: metrics per load on the nominal plant; ``variants``: the same per variant.
    """
    plants = ((problem.spec(), scenarios), *zip(problem.variant_specs(), variants, strict=True))
    worst = 1.0 if not problem.requirements.soft else 0.0
    for goal in problem.requirements:
        if goal.soft:
            values = tuple(goal.exact(Scenario(spec, design, ld, m)) for spec, metrics in plants
                           for ld, m in zip(problem.loads, metrics, strict=True))
            worst = max(worst, float(goal.normalised_value(goal.worst(values))))
    # a start on the bound is feasible for the relaxed rows; beyond the variable's range it is clipped
    return float(np.clip(worst * 1.01, 1e-6, 1e6)) if math.isfinite(worst) else 1e6
