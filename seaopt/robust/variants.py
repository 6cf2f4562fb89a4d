"""A design checked exactly on one plant variant (:class:`~seaopt.loop.variants.PlantVariant`).

:func:`evaluate_variant` checks a design on a variant goal by goal and load by load, with the
same exact metrics as :func:`seaopt.evaluate.evaluate` (:func:`seaopt.evaluate.plant_scenarios`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..evaluate import RequirementCheck, check_requirements, plant_scenarios
from ..loop.controller import Design
from ..loop.variants import BOX_FIELDS, ParameterBox, PlantVariant
from ..problem import TuningProblem

__all__ = ["PlantVariant", "ParameterBox", "VariantCheck", "evaluate_variant", "BOX_FIELDS"]


@dataclass(frozen=True)
class VariantCheck:
    """A design on one variant: every goal and stability, exactly, over the problem's loads."""

    variant: PlantVariant
    requirements: tuple[RequirementCheck, ...]

    @property
    def feasible(self) -> bool:
        """Every hard goal and stability hold."""
        return all(r.holds for r in self.requirements if not r.soft)

    def scores(self) -> dict[str, tuple[float, float]]:
        """Hard goal (and ``"stable"``) -> ``(normalised value, value)``; undefined or unstable: inf."""
        out = {}
        for r in self.requirements:
            if not r.soft:
                defined = math.isfinite(r.normalised) and not math.isnan(r.value)
                out[r.name] = (r.normalised if defined else math.inf, r.value)
        return out

    def worst_normalised(self) -> float:
        """The largest normalised value of a hard goal (<= 1: met; inf: unstable or undefined)."""
        return max((n for n, _ in self.scores().values()), default=0.0)


def evaluate_variant(problem: TuningProblem, design: Design, variant: PlantVariant) -> VariantCheck:
    """Exact check of ``design`` on ``variant`` at every load of ``problem``."""
    scenarios = plant_scenarios(problem, variant.spec(problem.spec()), design)
    return VariantCheck(variant, check_requirements(problem.requirements, scenarios))
