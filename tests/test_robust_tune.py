"""Plant variants as scenarios of the tuning NLP, and the worst-case loop over a parameter box.

The three-body plant of the report's gear inertia breaks the lumped optimum's phase and delay
margins (22.8 deg, 0.50 ms); with the plant as a scenario the tuned design must meet them there,
exactly, with python-control agreeing. Over a box the loop must end with every hard goal met at
the worst point found and in every Monte-Carlo sample, or say why not.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from seaopt import load_problem
from seaopt.evaluate import damping_fit
from seaopt.loop.controller import Design
from seaopt.loop.variants import ParameterBox, PlantVariant
from seaopt.problem.uncertainty import Uncertainty
from seaopt.robust.robust_tune import corner_variants, robust_tune
from seaopt.robust.variants import evaluate_variant
from seaopt.tuning.nlp import TuningNLP
from seaopt.tuning.solve import tune

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"
#: the report's gear inertia [kg m^2]
I_G = 0.07885
#: the lumped optimum of problems/paper.toml (rounded: it violates the three-body margins by far)
LUMPED = Design(Kp=4.623, Kd=0.02377, wc=542.3)


@pytest.fixture(scope="module")
def paper():
    return load_problem(PROBLEMS / "paper.toml")


@pytest.fixture(scope="module")
def gear(paper):
    return PlantVariant(paper.plant, I_G, "three-body")


@pytest.fixture(scope="module")
def threebody(paper, gear):
    return dataclasses.replace(paper, uncertainty=Uncertainty((gear,)))


@pytest.fixture(scope="module")
def tuned(threebody):
    return tune(threebody)


def test_variant_rows_repeat_the_goals_of_the_plant(paper, threebody):
    rows = [b.name for b in TuningNLP(threebody, "rule", damping_fit(threebody)).builder.rows]
    plain = [b.name for b in TuningNLP(paper, "rule", damping_fit(paper)).builder.rows]
    variant = [n for n in rows if n.startswith("plant1/")]
    assert not any(n.startswith("plant1/") for n in plain)
    assert {n.split("/")[1].split("[")[0].split(":")[0] for n in variant} == {
        "phase_margin_deg", "delay_margin_s", "bandwidth_min", "gain_crossover", "gain_crossover_band"}
    # the nominal effort is a property of the controller and the model alone: no copy on a variant
    assert not any("effort" in n for n in variant)
    assert len(rows) == len(plain) + len(variant)


def test_the_lumped_optimum_fails_on_the_three_body_plant(paper, gear):
    check = evaluate_variant(paper, LUMPED, gear)
    margins = {r.name: r.value for r in check.requirements}
    assert_allclose(margins["phase_margin_deg"], 22.84, atol=0.01)  # the report's reading, 2 decimals
    assert not check.feasible


def test_tuning_with_the_variant_meets_every_goal_on_it(paper, gear, tuned):
    assert tuned.status == "optimal", tuned.message
    assert evaluate_variant(paper, tuned.design, gear).feasible
    ev = tuned.evaluation
    assert [v.label for v in ev.variants] == ["three-body"]
    pm = next(r for r in ev.requirements if r.name == "phase_margin_deg")
    assert len(pm.per_scenario) == 2  # one load on each of two plants
    assert_allclose(pm.value, min(pm.per_scenario), rtol=0.0)
    # the price of the variant: the lumped optimum's objective is 0.02994 s/rad
    assert tuned.objective > 0.02994


def test_the_cross_check_covers_the_variant(tuned):
    metrics = [c.metric for c in tuned.evaluation.check.comparisons]
    assert any(m.startswith("three-body: phase_margin_deg") for m in metrics)
    assert tuned.evaluation.check.agrees


def test_a_binding_goal_of_the_variant_is_credited_to_its_goal(tuned):
    # the multipliers of rows `plant1/<goal>...` count for <goal>
    assert {b.key for b in tuned.binding} & {"phase_margin_deg", "delay_margin_s"}


def test_paper_threebody_file_tunes_and_states_its_price():
    problem = load_problem(PROBLEMS / "paper_threebody.toml")
    assert [v.I_g for v in problem.uncertainty.variants] == [I_G]
    result = tune(problem)
    assert result.status == "optimal", result.message
    plant = problem.uncertainty.variants[0]
    assert evaluate_variant(problem, result.design, plant).feasible


def test_corners_are_the_first_scenarios(paper):
    box = ParameterBox.relative(paper.plant, {"k_b": 0.2, "I_m": 0.2})
    corners = corner_variants(box)
    assert len(corners) == 4
    got = sorted((v.plant.k_b, v.plant.I_m) for v in corners)
    want = sorted((kb * paper.plant.k_b, im * paper.plant.I_m) for kb in (0.8, 1.2) for im in (0.8, 1.2))
    assert_allclose(np.array(got), np.array(want), rtol=1e-15)


def test_robust_tune_meets_the_box_and_its_samples(paper):
    box = ParameterBox.relative(paper.plant, {"k_b": 0.2, "I_m": 0.2})
    rr = robust_tune(dataclasses.replace(paper, uncertainty=Uncertainty(box=box, samples=200)))
    assert rr.status == "robust", rr.message
    assert rr.rounds[0].plants == 5  # nominal and four corners
    assert not rr.worst.violated
    assert rr.monte_carlo.met == rr.monte_carlo.samples == 200
    assert rr.result.status == "optimal"


def test_a_box_of_many_parameters_adds_its_worst_points(paper):
    box = ParameterBox.relative(paper.plant, {"k_b": 0.2, "I_m": 0.2, "d_m": 0.3, "d_mg": 0.3})
    assert corner_variants(box) == ()  # 16 corners: the loop starts on the nominal plant alone
    rr = robust_tune(dataclasses.replace(paper, uncertainty=Uncertainty(box=box, samples=100)))
    assert rr.rounds[0].plants == 1
    assert rr.rounds[0].added  # the nominal optimum loses its margins somewhere in the box
    assert rr.status == "robust", rr.message
    assert rr.rounds[-1].plants == 1 + sum(len(r.added) for r in rr.rounds[:-1])
    assert rr.monte_carlo.met == 100


def test_a_box_too_wide_is_reported_infeasible(paper):
    box = ParameterBox.relative(paper.plant, {"k_b": 0.9, "I_m": 0.5})
    rr = robust_tune(dataclasses.replace(paper, uncertainty=Uncertainty(box=box, samples=10)))
    assert rr.status == "infeasible", rr.message
    assert "delay_margin_s" in rr.message
    assert rr.monte_carlo is None  # no design meets the goals on the box's corners


def test_robust_tune_needs_a_box(paper):
    with pytest.raises(ValueError, match="box"):
        robust_tune(paper)


def test_paper_uncertain_meets_every_goal_in_1000_samples():
    problem = load_problem(PROBLEMS / "paper_uncertain.toml")
    assert problem.uncertainty.samples == 1000
    rr = robust_tune(problem)
    assert rr.status == "robust", rr.message
    assert rr.result.status == "optimal"
    assert rr.monte_carlo.met == 1000
    assert float(np.max(rr.monte_carlo.normalised)) <= 1.0


def test_a_warm_start_skips_the_grid(paper, monkeypatch):
    from seaopt.tuning import solve
    from seaopt.tuning.solve import Tuner

    tuner = Tuner()
    cold = tuner.tune(paper)
    searched, grid_guess = [], solve.grid_guess
    monkeypatch.setattr(solve, "grid_guess", lambda *a, **k: searched.append(1) or grid_guess(*a, **k))
    warm = tuner.tune(paper, warm=cold.design)
    assert searched == []  # a verified design from the warm start: no grid was evaluated
    assert (cold.solver.solves, warm.solver.solves) == (1, 1)
    assert warm.status == "optimal" and not warm.guess_searched and cold.guess_searched
    assert warm.initial_guess.Kp == cold.design.Kp
    assert_allclose(warm.objective, cold.objective, rtol=1e-9)
    guess = warm.to_dict()["initial_guess"]
    assert guess["grid_searched"] is False and guess["objective"] is None  # JSON has no nan
    json.dumps(warm.to_dict(), allow_nan=False)


def test_a_warm_start_that_fails_falls_back_to_the_grid(paper):
    from seaopt.loop.controller import Design
    from seaopt.tuning.solve import Tuner

    # a design far outside the feasible set and the bounds' interior: IPOPT from it alone is not
    # trusted to end verified; whatever it does, the result must match a cold tune's verdict
    tuner = Tuner(ipopt_options={"max_iter": 1})
    result = tuner.tune(paper, warm=Design(Kp=0.0, Kd=0.0, wc=1e-3))
    assert result.guess_searched  # the restarts came from the grid
    assert result.starts_tried >= 2


def test_a_variant_is_held_to_the_load_friction_rule(paper):
    from seaopt.errors import ValidationError
    from seaopt.loop.model import Load

    load = Load(I_l=0.04, d_l=0.001)  # (I_l + I_m) / d_l = 335 s on the nominal plant, 5040 s on the variant
    objective = dataclasses.replace(paper.objective, design_load=load)
    slow = dataclasses.replace(paper, loads=(load,), objective=objective)
    heavy = PlantVariant(dataclasses.replace(paper.plant, I_m=5.0), 0.0, "heavy rotor")
    with pytest.raises(ValidationError, match=r"uncertainty.variant\[0\]"):
        dataclasses.replace(slow, uncertainty=Uncertainty((heavy,)))


def test_a_step_goal_on_the_corners_of_a_box_has_finite_rows():
    """The corners' actuator polynomials lead with an exact 0, which made the step polynomials lead with
    ``0 * s^7``: the guess raised (numpy's eigvals on inf) and every step row of the NLP was nan at the
    start (IPOPT: Invalid_Number_Detected after 0 iterations)."""
    from seaopt.tuning.guess import grid_guess
    from seaopt.tuning.solve import Tuner, backed_off

    base = load_problem(PROBLEMS / "paper_uncertain.toml")
    box = dataclasses.replace(base, requirements=base.requirements.replace(overshoot_max_pct=2.0))
    corners = box.uncertainty.with_variants(corner_variants(box.uncertainty.box))
    work = dataclasses.replace(box, uncertainty=corners)
    tuner = Tuner()
    start = grid_guess(work, tuner.kd_of(work)).starts[0]
    nlp, _ = tuner.nlp(work)
    context = tuner.context(work, start)
    x0 = nlp.start(context)
    p = nlp.parameters(backed_off(work), nlp.start_samples(context))
    g = np.asarray(nlp.functions["g"](x0, p)).ravel()
    assert np.isfinite(x0).all() and np.isfinite(g).all()
    assert any(b.name.startswith("plant1/overshoot_max_pct") for b in nlp.builder.rows)
