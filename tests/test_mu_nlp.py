"""mu inside the tuning NLP: the extension hook, the epigraph, IPOPT, refinement and the exact check."""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest
from numpy.testing import assert_allclose

from seaopt.evaluate import evaluate
from seaopt.loop.controller import Design
from seaopt.loop.model import log_spaced_loads
from seaopt.problem import load_problem
from seaopt.robust.interconnection import robust_setup
from seaopt.robust.mu import mu_bounds
from seaopt.robust.mu_nlp import N_REFINE, T_PULL, MuNLP, dense_mu_peak, without_requirements
from seaopt.robust.mu_study import MuDesign
from seaopt.tuning.guess import grid_guess
from seaopt.tuning.nlp import NLPStructure, TuningNLP
from seaopt.tuning.nlp_extension import Extension
from seaopt.tuning.solve import Tuner, backed_off

PROBLEM = load_problem("problems/paper_robust.toml")
PAPER = load_problem("problems/paper.toml")
# three loads keep the requirement rows (one crossover per load) quick to build
SMALL = dataclasses.replace(PROBLEM, loads=log_spaced_loads(0.04, 10.0, 3))
SETUP = robust_setup(PROBLEM.spec().nominal)
# the scenario-robust design of paper_robust.toml (tune(); recomputed in test_mu_study)
ROBUST = Design(Kp=4.623403543566784, Kd=0.023769370253774486, wc=542.2530834726339)
FIT = Tuner().fit(PROBLEM)


def test_ipopt_is_available() -> None:
    assert ca.has_nlpsol("ipopt")


# ------------------------------------------------------------------------------ the hook
@pytest.fixture(scope="module")
def paper_nlp() -> TuningNLP:
    return TuningNLP(PAPER, "rule", FIT)


def test_plain_nlp_has_no_extension(paper_nlp: TuningNLP) -> None:
    assert paper_nlp.extension is None
    assert paper_nlp.extra_x.stop - paper_nlp.extra_x.start == 0
    with pytest.raises(ValueError, match="extra_p"):
        paper_nlp.parameters(PAPER, extra_p=np.ones(2))


def test_an_extension_row_and_parameter_reach_the_solution(paper_nlp: TuningNLP) -> None:
    # K_p <= cap as an extension row with the cap a parameter: below the report's optimum
    # (K_p = 4.62, the exact effort bound) the row is active and the objective gets worse
    cap = ca.SX.sym("cap")
    nlp = TuningNLP(PAPER, "rule", FIT, extension=lambda Kp, Kd, wc: Extension(
        p=cap, g=Kp - cap, lbg=-math.inf, ubg=0.0))
    x0 = Tuner().start(paper_nlp, PAPER, grid_guess(PAPER, FIT, (10, 10)).best)
    plain = paper_nlp.solve(x0, backed_off(PAPER))
    capped = nlp.solve(x0, backed_off(PAPER), extra_p=np.array([3.0]))
    assert plain.return_status == capped.return_status == "Solve_Succeeded"
    assert capped.Kp == pytest.approx(3.0, rel=1e-7)
    assert capped.objective > plain.objective
    # the report's rows and objective are shared: the same NLP with a slack cap has the plain optimum
    loose = nlp.solve(x0, backed_off(PAPER), extra_p=np.array([100.0]))
    assert loose.Kp == pytest.approx(plain.Kp, rel=1e-7)
    assert loose.objective == pytest.approx(plain.objective, rel=1e-9)
    with pytest.raises(ValueError, match="extra_p"):
        nlp.parameters(PAPER)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"x": ca.SX.sym("a", 2), "lbx": [0.0, 1.0, 2.0]}, "lbx"),
    ({"g": ca.SX.sym("a", 2), "ubg": [0.0]}, "ubg"),
    ({"x": 2.0 * ca.SX.sym("a")}, "purely symbolic"),
    ({"p": ca.SX.sym("a") + 1.0}, "purely symbolic"),
])
def test_extension_rejects_bad_parts(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        Extension(**kwargs)  # type: ignore[arg-type]


# ------------------------------------------------------------------------------ the mu NLP's structure
@pytest.fixture(scope="module")
def small_nlps() -> dict[str, MuNLP]:
    return {use: MuNLP(SMALL, SETUP, use, fit=FIT, points=10) for use in ("peak", "constrained")}


@pytest.fixture(scope="module")
def small_plain() -> TuningNLP:
    return TuningNLP(SMALL, "rule", FIT)


@pytest.mark.parametrize("use", ["peak", "constrained"])
def test_report_rows_are_the_tuning_nlps_own(small_nlps: dict[str, MuNLP], small_plain: TuningNLP,
                                             use: str) -> None:
    # the mu NLP's first rows and its objective are those of the plain tuning NLP, evaluated at
    # the same point: the report's formulation is not copied (one definition, two users), so every
    # requirement tune() imposes (peaks, loaded effort, ...) the mu NLP imposes too
    mu, plain = small_nlps[use], small_plain
    assert mu.nlp.structure == plain.structure
    n_x, n_g = plain.extra_x.start, plain.constraint_bounds(SMALL)[0].size
    rng = np.random.default_rng(1)
    x = mu.x0(ROBUST, rng.uniform(-1.0, 1.0, mu.omega.size))
    x *= 1.0 + 0.01 * rng.standard_normal(x.size)  # off the start, where nothing is special
    extra_p = np.concatenate([mu.omega, np.full(N_REFINE, 1e3), [0.5]])
    p = mu.nlp.parameters(backed_off(SMALL), extra_p=extra_p)
    p_plain = plain.parameters(backed_off(SMALL))
    assert_allclose(np.asarray(mu.nlp.functions["g"](x, p)).ravel()[:n_g],
                    np.asarray(plain.functions["g"](x[:n_x], p_plain)).ravel(), rtol=1e-12, atol=1e-14)
    assert_allclose(mu.nlp.constraint_bounds(SMALL)[0][:n_g], plain.constraint_bounds(SMALL)[0])
    t = x[mu.nlp.extra_x][0]
    expected = t if use == "peak" else float(plain.functions["f"](x[:n_x], p_plain)) + T_PULL * t
    assert float(mu.nlp.functions["f"](x, p)) == pytest.approx(expected, rel=1e-12)
    # and the extension: t, one D-scale per sample and slot; two PSD rows per slot (+ the level row)
    n = mu.omega.size + N_REFINE
    assert mu.nlp.extra_x.stop - mu.nlp.extra_x.start == 1 + n
    assert mu.nlp.constraint_bounds(SMALL)[0].size - n_g == 2 * n + (use == "constrained")


def test_without_requirements_builds_the_bare_tuning_nlp() -> None:
    bare = without_requirements(PROBLEM)
    assert bare.requirements.active() == {} and bare.loads == (PROBLEM.objective.design_load,)
    nlp = MuNLP(SMALL, SETUP, "peak", fit=FIT, points=10, requirements=False)
    assert nlp.nlp.structure == NLPStructure.of(bare, "rule")
    assert nlp.nlp.structure.goals == () and nlp.nlp.structure.n_scenarios == 1


def test_rejects_unknown_use() -> None:
    with pytest.raises(ValueError, match="use"):
        MuNLP(PROBLEM, SETUP, "minimax")  # type: ignore[arg-type]


# ------------------------------------------------------------------------------ the epigraph
@pytest.fixture(scope="module")
def free_nlp() -> MuNLP:
    return MuNLP(PROBLEM, SETUP, "peak", fit=FIT, requirements=False, points=40)


@pytest.mark.parametrize("design", [Design(Kp=3.0, Kd=0.0197, wc=105.4), ROBUST])
def test_epigraph_rows_are_the_2x2_psd_conditions(free_nlp: MuNLP, design: Design) -> None:
    # at t slightly above sigma_max^2 of the scaled M both rows are >= 0; slightly below, one is < 0
    w = np.geomspace(1.0, 1e4, 25)
    log_d = np.random.default_rng(0).uniform(-3.0, 3.0, w.size)
    d = np.exp(log_d)
    A = SETUP.matrix(PROBLEM.spec(), design, w)
    A[:, 0, 1] *= d
    A[:, 1, 0] /= d
    s2 = np.linalg.svd(A, compute_uv=False)[:, 0] ** 2
    fn = free_nlp.sample_function().map(w.size)
    above = np.asarray(fn(w, design.Kp, design.Kd, design.wc, log_d, s2 * (1 + 1e-7)))
    below = np.asarray(fn(w, design.Kp, design.Kd, design.wc, log_d, s2 * (1 - 1e-7)))
    assert np.all(above >= -1e-12 * s2**2)
    assert np.all(np.min(below, axis=0) < 0.0)


def test_epigraph_derivatives_match_finite_differences(free_nlp: MuNLP) -> None:
    x = ca.SX.sym("x", 5)  # K_p, K_d, log omega_c, log d, t
    out = free_nlp.sample_function()(300.0, x[0], x[1], ca.exp(x[2]), x[3], x[4])
    jac = ca.Function("j", [x], [ca.jacobian(out, x)])
    val = ca.Function("v", [x], [out])
    x0 = np.array([4.0, 0.021, math.log(500.0), 0.3, 0.5])
    J = np.asarray(jac(x0))
    h = 1e-6
    fd = np.column_stack([(np.asarray(val(x0 + h * e)) - np.asarray(val(x0 - h * e))).ravel() / (2 * h)
                          for e in np.eye(5)])
    assert_allclose(J, fd, rtol=1e-5, atol=1e-8)


# ------------------------------------------------------------------------------ solves, checked exactly
def test_peak_without_requirements_is_verified_by_exact_mu(free_nlp: MuNLP) -> None:
    d0, ld = free_nlp.grid_start((4, 4))
    start_peak = dense_mu_peak(PROBLEM, SETUP, d0)[0]
    r = free_nlp.solve(d0, ld)
    assert r.converged
    # the epigraph bounds the exact mu at every sample (refinement slots add samples)
    sampled = mu_bounds(SETUP.matrix(PROBLEM.spec(), r.design, free_nlp.omega), [(1, 1), (1, 1)]).peak
    assert sampled <= r.gamma * (1.0 + 1e-7)
    # and it is tight: no peak between samples exceeds it (dense exact check, refined)
    assert r.mu_peak == pytest.approx(r.gamma, rel=1e-4)
    assert r.mu_lower == pytest.approx(r.mu_peak, rel=1e-9)  # two blocks: the bound is mu
    assert r.mu_peak <= start_peak * (1.0 + 1e-9)
    assert r.objective == pytest.approx(r.gamma**2, rel=1e-9)  # the objective is t


def test_coarse_grid_peak_is_refined() -> None:
    nlp = MuNLP(PROBLEM, SETUP, "peak", fit=FIT, requirements=False, points=10)
    r = nlp.solve(*nlp.grid_start((3, 3)))
    assert r.refinements >= 1
    # MuNLP.solve's own stopping rule, so this says the refinement converged rather than ran out of
    # slots: one refinement leaves 8.2e-5 (the same with every OpenBLAS kernel set tried)
    assert r.mu_peak <= r.gamma * (1.0 + 1e-4) + 1e-9
    assert dense_mu_peak(PROBLEM, SETUP, r.design)[0] == pytest.approx(r.mu_peak, rel=1e-12)


def test_peak_with_requirements_is_checked_by_the_scenario_evaluator() -> None:
    nlp = MuNLP(SMALL, SETUP, "peak", fit=FIT, points=40)
    r = nlp.solve(*nlp.start([ROBUST]))
    assert r.converged
    ev = evaluate(PROBLEM, Kp=r.design.Kp, Kd=r.design.Kd, wc=r.design.wc, check=False)
    md = MuDesign("test", r, ev)
    stable = next(x for x in ev.requirements if x.name == "stable").holds
    assert md.robust == (r.mu_peak < 1.0 and stable)
    # the report's requirements hold in the exact check at every load of the robust set
    assert ev.feasible, ev.violated
    # it improves on (or equals) its start, both judged by the exact dense peak
    assert r.mu_peak <= dense_mu_peak(PROBLEM, SETUP, ROBUST)[0] * (1.0 + 1e-6)


def test_report_objective_with_mu_constraint() -> None:
    # "constrained" use: report eq. 14 subject to mu_RP <= level; the objective is the exact one
    nlp = MuNLP(SMALL, SETUP, "constrained", fit=FIT, requirements=False, points=40)
    d0, ld = nlp.start([ROBUST])
    r = nlp.solve(d0, ld, level=0.5)
    assert r.converged
    assert r.mu_peak <= 0.5 * (1.0 + 1e-4)
    ev = evaluate(SMALL, Kp=r.design.Kp, Kd=r.design.Kd, wc=r.design.wc, check=False)
    assert r.objective == pytest.approx(ev.objective, rel=1e-3)
    # without the report's requirements the objective beats the scenario-robust design's
    robust_ev = evaluate(SMALL, Kp=ROBUST.Kp, Kd=ROBUST.Kd, wc=ROBUST.wc, check=False)
    assert r.objective < robust_ev.objective
