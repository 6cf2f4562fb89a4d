"""Designs under model error: on the three-body plant and over a box of lumped parameters.

:func:`model_error_study` tunes the problem twice more, once with the three-body plant of a given
gear inertia as a scenario beside the lumped one (:class:`~seaopt.loop.variants.PlantVariant`) and
once robustly over a box of ``k_b`` and ``I_m`` (:func:`seaopt.robust.robust_tune.robust_tune`),
then checks every design it is given and these two exactly: the worst margins on the three-body
plant, the worst point of the box per goal (:func:`seaopt.robust.worst_case.worst_case`) and a
seeded Monte-Carlo validation over the box. It returns data; :mod:`seaopt.report` writes it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

from ..evaluate import evaluate, plant_scenarios
from ..loop.controller import Design
from ..loop.model import log_spaced_loads
from ..loop.variants import ParameterBox, PlantVariant
from ..problem import TuningProblem
from ..problem.uncertainty import Uncertainty
from ..tuning.result import TuneResult
from ..tuning.solve import Tuner
from .robust_tune import RobustResult, robust_tune
from .variants import evaluate_variant
from .worst_case import MonteCarlo, monte_carlo, worst_case

__all__ = ["ModelErrorRow", "ModelErrorStudy", "model_error_study", "BOX_SPREAD", "BOX_LOADS",
           "BOX_SAMPLES"]

#: the box of the study: relative spread of the sensor stiffness and the rotor inertia
BOX_SPREAD = {"k_b": 0.2, "I_m": 0.2}
#: loads of the box's checks (log-spaced over the report's range, kg m^2)
BOX_LOADS = log_spaced_loads(0.04, 10.0, 3)
#: Monte-Carlo samples per design (seeded)
BOX_SAMPLES = 200


@dataclass(frozen=True)
class ModelErrorRow:
    """One design on the three-body plant and over the box.

    Attributes
    ----------
    label : str
        The design's name.
    design : Design
        Its gains.
    objective : float
        Report eq. 14 at the problem's design load, nominal plant [s/rad].
    three_body_pm, three_body_dm : float
        Worst phase margin [deg] and delay margin [s] over the problem's loads on the three-body plant.
    three_body_ok : bool
        Every hard goal holds on the three-body plant at every load.
    box_worst : dict of str to float
        Per hard goal, the worst normalised value found in the box (<= 1: met).
    monte_carlo : MonteCarlo
        The validation over the box.
    """

    label: str
    design: Design
    objective: float
    three_body_pm: float
    three_body_dm: float
    three_body_ok: bool
    box_worst: dict[str, float]
    monte_carlo: MonteCarlo

    def worst_goal(self) -> tuple[str, float]:
        """The hard goal furthest from its level in the box, ``("stable", inf)`` if a point is unstable."""
        if not self.box_worst.get("stable", 1.0) <= 1.0:
            return "stable", math.inf
        goals = {g: v for g, v in self.box_worst.items() if g != "stable"}
        return max(goals.items(), key=lambda kv: kv[1]) if goals else ("stable", 1.0)


@dataclass(frozen=True)
class ModelErrorStudy:
    """What :func:`model_error_study` found (``rows`` in the order given, then the two new designs)."""

    gear: PlantVariant
    box: ParameterBox
    three_body: TuneResult
    robust: RobustResult
    rows: tuple[ModelErrorRow, ...]


def model_error_study(problem: TuningProblem, designs: dict[str, Design], I_g: float, *,
                      tuner: Tuner | None = None, samples: int = BOX_SAMPLES,
                      progress: Callable[[str], None] = lambda _: None) -> ModelErrorStudy:
    """Tune against the three-body plant and over the box; check ``designs`` and those two.

    Parameters
    ----------
    problem : TuningProblem
        The problem (its loads for the three-body checks; the box uses :data:`BOX_LOADS`).
    designs : dict of str to Design
        Designs to compare, by label.
    I_g : float
        Gear inertia of the three-body plant [kg m^2].
    tuner : Tuner, optional
        Reused for the tunes.
    samples : int
        Monte-Carlo samples per design.
    progress : callable
        Told what is being done.
    """
    tuner = tuner or Tuner()
    gear = PlantVariant(problem.plant, I_g, f"three-body (I_g = {I_g:g})")
    progress(f"tuning with the three-body plant (I_g = {I_g:g} kg m^2) as a scenario ...")
    three = tuner.tune(dataclasses.replace(problem, name=f"{problem.name}_threebody",
                                           uncertainty=Uncertainty((gear,))))
    box = ParameterBox.relative(problem.plant, BOX_SPREAD)
    boxed = dataclasses.replace(problem, name=f"{problem.name}_uncertain", loads=BOX_LOADS,
                                uncertainty=Uncertainty(box=box, samples=samples))
    progress("robust tune over the box (k_b, I_m +-20 %) ...")
    robust = robust_tune(boxed, tuner=tuner, progress=progress)
    every = {**designs, "seaopt three-body": three.design, "seaopt box-robust": robust.result.design}
    rows = []
    for label, design in every.items():
        progress(f"  {label}: three-body plant, worst case and Monte-Carlo over the box ...")
        rows.append(_row(problem, boxed, gear, box, label, design, samples))
    return ModelErrorStudy(gear, box, three, robust, tuple(rows))


def _row(problem: TuningProblem, boxed: TuningProblem, gear: PlantVariant, box: ParameterBox, label: str,
         design: Design, samples: int) -> ModelErrorRow:
    on_gear = evaluate_variant(problem, design, gear)
    metrics = [s.metrics for s in plant_scenarios(problem, gear.spec(problem.spec()), design)]
    found = worst_case(boxed, design, box)
    return ModelErrorRow(
        label, design, evaluate(problem, design, check=False).objective,
        min(m.phase_margin_deg for m in metrics), min(m.delay_margin_s for m in metrics), on_gear.feasible,
        {g.goal: g.normalised for g in found.goals}, monte_carlo(boxed, design, box, samples, 0))
