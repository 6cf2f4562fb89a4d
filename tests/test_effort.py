"""The nominal-effort requirement as an exact K_p bound, and the design-load bandwidth bound."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from seaopt.goals.effort_rule import EffortRule
from seaopt.loop.controller import Design
from seaopt.loop.metrics import nominal_effort_db
from seaopt.loop.model import Load
from seaopt.problem import Bounds, load_problem
from seaopt.tuning.nlp import PROVEN_INFEASIBLE, TuningNLP
from seaopt.tuning.solve import Tuner, backed_off


@pytest.fixture(scope="module")
def paper(paper_path):
    return load_problem(paper_path)


@pytest.fixture(scope="module")
def tuner():
    return Tuner()


@pytest.fixture(scope="module")
def rule(paper, tuner):
    fit = tuner.fit(paper)
    return EffortRule(paper.spec(), fit, fit.lo, fit.hi)


@pytest.mark.parametrize("wc", [10.0, 300.0, 5e4])
def test_nominal_effort_does_not_depend_on_wc(paper, wc):
    # the premise of the bound: with P = P_n the DOB drops out of H_ru^n
    ref = nominal_effort_db(paper.spec(), Design(Kp=4.0, Kd=0.02, wc=1.0))
    assert_allclose(nominal_effort_db(paper.spec(), Design(Kp=4.0, Kd=0.02, wc=wc)), ref, rtol=1e-12)


def test_scan_is_monotone_for_table1(rule):
    assert rule.monotone
    assert rule.effort_db[0] == pytest.approx(0.0, abs=1e-9)  # K_p = 0: H_ru^n = lambda / (1 + 0) = 1


@pytest.mark.parametrize("level", [3.0, 9.0, 12.0, 15.0, 21.0])
def test_kp_max_is_the_exact_boundary(rule, level):
    k = rule.kp_max(level)
    assert rule.lo < k < rule.hi
    assert rule.effort(k) <= level  # meets the level exactly ...
    assert rule.effort(k + 1e-8) > level  # ... and no larger K_p does (tight to 1e-8)


def test_kp_max_outside_the_scan(rule):
    assert rule.kp_max(-1.0) == -math.inf  # below the effort at K_p = lo: nothing meets it
    assert rule.kp_max(rule.effort_db[-1] + 1.0) == rule.hi


def test_paper_optimum_sits_on_the_effort_bound(paper, tuner):
    """The paper's binding effort requirement: K_p of the optimum is K_p^max(15 dB)."""
    result = tuner.tune(paper, check=False)
    nlp, _ = tuner.nlp(paper)
    assert "effort_max_db:rule" in nlp.builder.state
    assert result.status == "optimal"
    kp_max = nlp.builder.state["effort_max_db:kp_max"]
    assert_allclose(result.design.Kp, kp_max(backed_off(paper)), rtol=1e-9)
    assert [b.key for b in result.binding] == ["delay_margin_s", "effort_max_db"]
    assert_allclose(result.evaluation.scenarios[0].effort_nominal_db, 15.0, atol=1e-3)


def test_no_effort_samples_in_rule_mode(paper, tuner):
    nlp, _ = tuner.nlp(paper)
    sampled = TuningNLP(paper, "free", damping="at_least")
    # the free-mode NLP samples the effort on the grid (Kd is a variable there), rule mode does not
    n_grid = paper.grid.points
    assert "effort_max_db:rule" not in sampled.builder.state
    assert sampled.constraint_bounds(paper)[0].size >= nlp.constraint_bounds(paper)[0].size + n_grid


def test_effort_infeasible_before_ipopt(paper):
    """K_p >= 2 with u_max = 6 dB (reached at K_p ~ 1.2): infeasible, named, IPOPT never runs."""
    problem = dataclasses.replace(
        paper,
        bounds=Bounds(Kp=(2.0, 20.0), Kd=paper.bounds.Kd, wc=paper.bounds.wc),
        requirements=paper.requirements.replace(effort_max_db=6.0),
    )
    result = Tuner().tune(problem, check=False)
    assert result.status == "infeasible"
    assert result.solver.return_status == PROVEN_INFEASIBLE
    assert result.solver.iterations == 0
    assert "effort_max_db" in result.violated
    assert result.design.Kp == pytest.approx(2.0)  # the least effort the bounds allow


def test_design_load_bandwidth_is_a_bound(paper, tuner):
    """At the design load the minimum bandwidth is omega_b's bound; its band rows are freed."""
    nlp, _ = tuner.nlp(paper)
    elsewhere = dataclasses.replace(paper.objective, design_load=Load(I_l=0.5))
    other = dataclasses.replace(paper, objective=elsewhere)
    freed = np.isneginf(nlp.constraint_bounds(paper)[0]) & np.isfinite(nlp.constraint_bounds(other)[0])
    assert freed.sum() == paper.grid.points // 16  # the one band of the only scenario
    log_wb = nlp.builder.x_index("log_omega_b").start
    level = paper.requirements.active()["bandwidth_min"]
    assert_allclose(nlp.bounds(paper)[0][log_wb], math.log(level), rtol=1e-15)
    assert nlp.bounds(other)[0][log_wb] < math.log(level)
    for level in (100.0, 130.0):  # below the optimum's 142 rad/s: same optimum, no rebuild
        problem = dataclasses.replace(paper, requirements=paper.requirements.replace(
                                                                           bandwidth_min=level))
        builds = tuner.builds
        result = tuner.tune(problem, check=False)
        assert tuner.builds == builds
        assert result.status == "optimal", result.message
        assert result.evaluation.scenarios[0].bandwidth >= level


def test_no_bound_with_a_loop_delay(paper, tuner):
    """With a delay the nominal effort depends on w_c: the NLP samples it, the rule refuses."""
    delayed = dataclasses.replace(paper, loop_delay_s=0.5e-3)
    spec = delayed.spec()
    a = nominal_effort_db(spec, Design(Kp=3.6, Kd=0.02, wc=100.0))
    b = nominal_effort_db(spec, Design(Kp=3.6, Kd=0.02, wc=300.0))
    assert abs(a - b) > 0.01
    with pytest.raises(ValueError, match="loop delay"):
        EffortRule(spec, tuner.fit(delayed), 0.0, 20.0)
    nlp, _ = tuner.nlp(delayed)
    assert "effort_max_db:rule" not in nlp.builder.state
