"""The NLP's start: the crossings the start rules read, computed alone, give the same start vector."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from seaopt.goals.context import StartContext
from seaopt.loop.controller import Design
from seaopt.loop.metrics import LoopCrossings, load_metrics, loop_crossings, scenario_metrics
from seaopt.problem import load_problem
from seaopt.robust.robust_tune import corner_variants
from seaopt.tuning.solve import Tuner
from seaopt.tuning.start import soft_start, start_context

DESIGNS = [Design(Kp=3.0, Kd=0.019, wc=105.4), Design(Kp=10.0, Kd=0.036, wc=600.0),
           Design(Kp=0.5, Kd=0.01, wc=3.0)]


def _with_corners(path: str):
    box = load_problem(path)
    corners = box.uncertainty.with_variants(corner_variants(box.uncertainty.box))
    return dataclasses.replace(box, uncertainty=corners)


def _full_context(problem, design) -> StartContext:
    """The context from the full exact metrics (what the start read before it computed crossings alone)."""
    w = problem.objective.weight
    nominal = load_metrics(problem.spec(), design, problem.loads, w)
    variants = tuple(load_metrics(vs, design, problem.loads, w) for vs in problem.variant_specs())
    point = scenario_metrics(problem.spec(), design, problem.objective.design_load, w)

    def crossings(metrics):
        return tuple(LoopCrossings.of(m) for m in metrics)

    soft = soft_start(problem, design, nominal, variants)
    levels = {g.key: g.level for g in problem.requirements if g.numeric}
    per_variant = tuple(StartContext(design, crossings(v), LoopCrossings.of(point), soft, levels=levels)
                        for v in variants)
    return StartContext(design, crossings(nominal), LoopCrossings.of(point), soft, per_variant, levels=levels)


@pytest.mark.parametrize("design", DESIGNS, ids=["previous", "report", "slow"])
@pytest.mark.parametrize("name", ["paper", "paper_robust", "paper_step", "paper_soft", "corners"])
def test_the_start_is_the_one_full_metrics_give(name, design):
    problem = _with_corners("problems/paper_uncertain.toml") if name == "corners" else \
        load_problem(f"problems/{name}.toml")
    got, want = start_context(problem, design), _full_context(problem, design)
    # crossings computed alone are those of the full metrics, to the bit (repr: nan != nan)
    assert repr(got) == repr(want)
    nlp, _ = Tuner().nlp(problem)
    np.testing.assert_array_equal(nlp.start(got), nlp.start(want))


def test_a_soft_start_reads_the_exact_soft_values():
    problem = load_problem("problems/paper_soft.toml")
    design = DESIGNS[1]
    metrics = load_metrics(problem.spec(), design, problem.loads, problem.objective.weight)
    got = start_context(problem, design).soft
    assert got == soft_start(problem, design, metrics)
    assert got != 1.0  # the soft goals' value, not the default of a problem without them


@pytest.mark.parametrize("design", DESIGNS, ids=["previous", "report", "slow"])
def test_loop_crossings_are_those_of_the_full_metrics(design):
    problem = load_problem("problems/paper_robust.toml")
    for load in problem.loads:
        full = scenario_metrics(problem.spec(), design, load)
        assert repr(loop_crossings(problem.spec(), design, load)) == repr(LoopCrossings.of(full))


def test_a_design_load_outside_the_loads_gets_its_own_crossings():
    problem = load_problem("problems/paper.toml")
    other = dataclasses.replace(problem, objective=dataclasses.replace(
        problem.objective, design_load=dataclasses.replace(problem.loads[0], I_l=2.5)))
    got = start_context(other, DESIGNS[0]).design_point
    assert got.I_l == 2.5
    assert repr(got) == repr(loop_crossings(problem.spec(), DESIGNS[0], other.objective.design_load))
