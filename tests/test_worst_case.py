"""Plant variants, parameter boxes, the worst-case search and the Monte-Carlo validation."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest
from numpy.testing import assert_allclose

from seaopt.errors import ValidationError
from seaopt.evaluate import check_requirements
from seaopt.goals.context import Scenario
from seaopt.loop.metrics import scenario_metrics
from seaopt.loop.model import Load, lumped_actuator
from seaopt.problem import load_problem
from seaopt.references import PREVIOUS_DESIGN
from seaopt.robust.variants import ParameterBox, PlantVariant, evaluate_variant
from seaopt.robust.worst_case import monte_carlo, worst_case
from seaopt.tuning.solve import tune

#: the report's gear inertia [kg m^2] (seaopt.report.build.CENTAURO_I_G)
I_G = 0.07885


@pytest.fixture(scope="module")
def paper(paper_path):
    return load_problem(paper_path)


@pytest.fixture(scope="module")
def optimum(paper):
    return tune(paper).design


def _values(check):
    return {r.name: r.value for r in check.requirements}


@pytest.mark.parametrize(("which", "pm", "dm"), [("optimum", 22.84, 0.498e-3), ("previous", 53.8, 1.48e-3)])
def test_three_body_margins_of_the_report(paper, optimum, which, pm, dm):
    """seaopt's lumped optimum loses half its margins on the three-body plant; the previous H-inf design
    keeps them (the numbers of seaopt's report, to its printed digits)."""
    design = optimum if which == "optimum" else PREVIOUS_DESIGN
    values = _values(evaluate_variant(paper, design, PlantVariant(paper.plant, I_G)))
    assert_allclose(values["phase_margin_deg"], pm, atol=0.05)
    assert_allclose(values["delay_margin_s"], dm, atol=0.005e-3)


def test_a_variant_without_gear_inertia_is_the_problem_itself(paper, optimum):
    from seaopt.evaluate import evaluate

    ours = _values(evaluate_variant(paper, optimum, PlantVariant(paper.plant)))
    ref = {r.name: r.value for r in evaluate(paper, optimum, check=False).requirements}
    assert ours.keys() == ref.keys()
    assert_allclose([ours[k] for k in ref], [ref[k] for k in ref], rtol=1e-12)


def _grid_worst(problem, design, box, n=13):
    """Worst normalised value per goal over a dense grid of the box, computed without seaopt.robust."""
    nominal = lumped_actuator(problem.plant)
    worst: dict[str, float] = {}
    b = box.bounds()
    for point in itertools.product(*(np.geomspace(lo, hi, n) for lo, hi in b)):
        plant = dataclasses.replace(problem.plant, **dict(zip(box.names, point, strict=True)))
        spec = dataclasses.replace(problem.spec(), actuator=lumped_actuator(plant), nominal=nominal)
        scenarios = tuple(Scenario(spec, design, ld, scenario_metrics(spec, design, ld))
                          for ld in problem.loads)
        for r in check_requirements(problem.requirements, scenarios):
            worst[r.name] = max(worst.get(r.name, -np.inf), r.normalised)
    return worst


def test_worst_case_is_at_least_as_bad_as_a_dense_grid(paper, optimum):
    box = ParameterBox.relative(paper.plant, {"k_b": 0.2, "I_m": 0.2})
    found = {g.goal: g.normalised for g in worst_case(paper, optimum, box).goals}
    grid = _grid_worst(paper, optimum, box)
    for goal, value in grid.items():
        assert found[goal] >= value * (1.0 - 1e-9), (goal, found[goal], value)
    assert found["delay_margin_s"] > 1.0  # +-20 % of k_b and I_m break the binding delay margin


def test_a_design_robust_by_construction_is_confirmed(paper, optimum):
    """Looser levels than the design was tuned for leave room for a +-3 % box: nothing breaks."""
    loose = dataclasses.replace(paper, requirements=paper.requirements.replace(
        phase_margin_deg=40.0, delay_margin_s=1.0e-3, effort_max_db=15.5))
    box = ParameterBox.relative(paper.plant, {"k_b": 0.03, "I_m": 0.03, "d_m": 0.03})
    assert worst_case(loose, optimum, box).violated == ()
    mc = monte_carlo(loose, optimum, box, n=60, seed=1)
    assert mc.met == mc.samples and np.all(mc.normalised <= 1.0)


def test_a_box_too_wide_is_found_out(paper, optimum):
    box = ParameterBox.relative(paper.plant, {"k_b": 0.6, "I_m": 0.6}, I_g=(0.0, I_G))
    wc = worst_case(paper, optimum, box, local_starts=1)
    assert {"phase_margin_deg", "delay_margin_s"} <= {g.goal for g in wc.violated}
    mc = monte_carlo(paper, optimum, box, n=40, seed=2)
    assert mc.met < mc.samples
    assert mc.worst[0].worst_normalised() == mc.normalised.max()
    # the Monte-Carlo worst is no worse than what the search found
    assert max(g.normalised for g in wc.goals) >= mc.normalised.max() * (1.0 - 1e-9)


def test_monte_carlo_is_seeded(paper, optimum):
    box = ParameterBox.relative(paper.plant, {"k_b": 0.2})
    a, b = (monte_carlo(paper, optimum, box, n=8, seed=5) for _ in range(2))
    assert_allclose(a.normalised, b.normalised, rtol=0.0)


@pytest.mark.parametrize(("make", "match"), [
    (lambda p: ParameterBox(p, {"n": (1.0, 2.0)}), "box perturbs"),
    (lambda p: ParameterBox(p, {"k_b": (2.0, 1.0)}), "lo <= hi"),
    (lambda p: ParameterBox(p, {}), "at least one"),
    (lambda p: ParameterBox.relative(p, {"k_b": 1.0}), r"in \[0, 1\)"),
    (lambda p: ParameterBox(p, {"k_b": (1.0, 2.0)}, I_g=(0.0, 10.0)), "I_g"),
    (lambda p: PlantVariant(p, I_g=-1.0), "I_g"),
])
def test_bad_boxes_are_refused(paper, make, match):
    with pytest.raises(ValidationError, match=match):
        make(paper.plant)


def test_loads_of_the_problem_are_all_checked(paper, optimum):
    two = dataclasses.replace(paper, loads=(Load(I_l=0.04), Load(I_l=10.0)))
    check = evaluate_variant(two, optimum, PlantVariant(paper.plant, I_G))
    assert all(len(r.per_scenario) == 2 for r in check.requirements)
