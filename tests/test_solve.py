"""tune(): optimality against an exact brute-force search, infeasibility, re-solves, modes."""

from __future__ import annotations

import dataclasses
import math

import casadi
import numpy as np
import pytest

from seaopt.evaluate import evaluate
from seaopt.problem import load_problem
from seaopt.tuning.solve import Tuner, tune
from seaopt.tuning.status import IPOPT_STATUS

assert casadi.has_nlpsol("ipopt"), "IPOPT must be present: solver tests may not skip"


def _exact_objective(problem, fit, kp, wc):
    ev = evaluate(problem, Kp=float(kp), Kd=max(float(fit(kp)), 0.0), wc=float(wc), check=False)
    return ev.objective if ev.feasible else math.inf


def brute_force(problem, fit, coarse=10, zoom=9):
    """Best exact-feasible objective over (Kp, wc) with Kd = fit(Kp): a coarse grid over the bounds,
    then a zoomed grid of +-1 coarse cell around its best point (independent of the NLP)."""
    b = problem.bounds
    kp = np.linspace(*b.Kp, coarse)
    wc = np.linspace(max(b.wc[0], 1e-3 * b.wc[1]), b.wc[1], coarse)
    vals = np.array([[_exact_objective(problem, fit, a, w) for w in wc] for a in kp])
    i, j = np.unravel_index(np.argmin(vals), vals.shape)
    assert np.isfinite(vals[i, j]), "no feasible coarse point"
    dk, dw = kp[1] - kp[0], wc[1] - wc[0]
    kz = np.linspace(max(kp[i] - dk, b.Kp[0]), min(kp[i] + dk, b.Kp[1]), zoom)
    wz = np.linspace(max(wc[j] - dw, wc[0]), min(wc[j] + dw, b.wc[1]), zoom)
    zoomed = np.array([[_exact_objective(problem, fit, a, w) for w in wz] for a in kz])
    return float(min(vals.min(), zoomed.min())), float(vals.min())


@pytest.fixture(scope="module")
def paper(request):
    from pathlib import Path

    return load_problem(Path(request.config.rootpath) / "problems" / "paper.toml")


@pytest.fixture(scope="module")
def tuner():
    return Tuner()


def _assert_optimal(result, problem, fit, reference=None):
    assert result.status == "optimal", result.message
    assert result.success
    assert result.evaluation.feasible  # exact metrics, every scenario
    assert all(m.stable for m in result.evaluation.scenarios)
    assert result.evaluation.check is None or result.evaluation.check.agrees
    best, coarse = reference or brute_force(problem, fit)
    # no exactly-feasible grid point beats the optimum (the NLP found no worse local minimum) ...
    assert result.objective <= coarse * (1 + 1e-9)
    # ... and the optimum is within 1 % of the brute-force best (it is usually below it)
    assert result.objective <= best * 1.01


def test_paper_problem(paper, tuner):
    result = tuner.tune(paper)
    _assert_optimal(result, paper, tuner.fit(paper))
    # the binding requirements (formulation.md section 5): nominal effort and delay margin
    slack = {r.name: r.slack for r in result.evaluation.requirements}
    assert slack["effort_max_db"] == pytest.approx(0.0, abs=1e-3)
    assert slack["delay_margin_s"] == pytest.approx(0.0, abs=1e-7)
    assert result.max_sampling_error < 1e-6
    assert result.solver.return_status == "Solve_Succeeded"


# best exact-feasible objective of paper_robust.toml from brute_force(coarse=20, zoom=21) (~2 min,
# run once with this file's brute_force); the test recomputes a coarse 6 x 6 version below
PAPER_ROBUST_BEST = 0.0302327


def test_paper_robust_problem(request, tuner):
    from pathlib import Path

    problem = load_problem(Path(request.config.rootpath) / "problems" / "paper_robust.toml")
    result = tuner.tune(problem)
    fit = tuner.fit(problem)
    assert len(result.evaluation.scenarios) == 7
    coarse = brute_force(problem, fit, coarse=6, zoom=3)[1]
    _assert_optimal(result, problem, fit, reference=(PAPER_ROBUST_BEST, coarse))


PERTURBED = {
    "softer-spring": {"plant": {"k_b": 3000.0}},
    "lighter-rotor": {"plant": {"I_m": 0.2}},
    "pm60-dm1ms": {"requirements": {"phase_margin_deg": 60.0, "delay_margin_s": 1.0e-3}},
    "effort12db-w0.8": {"requirements": {"effort_max_db": 12.0}, "objective": {"weight": 0.8}},
}


def _perturb(problem, changes):
    out = problem
    if "plant" in changes:
        out = dataclasses.replace(out, plant=dataclasses.replace(out.plant, **changes["plant"]))
    if "requirements" in changes:
        out = dataclasses.replace(out, requirements=out.requirements.replace(
                                                                        **changes["requirements"]))
    if "objective" in changes:
        out = dataclasses.replace(out, objective=dataclasses.replace(out.objective, **changes["objective"]))
    return out


@pytest.mark.parametrize("name", list(PERTURBED))
def test_perturbed_problems(paper, tuner, name):
    problem = _perturb(paper, PERTURBED[name])
    result = tuner.tune(problem, check=False)
    _assert_optimal(result, problem, tuner.fit(problem))


def test_infeasible_problem_is_reported(paper):
    problem = _perturb(paper, {"requirements": {"delay_margin_s": 10e-3, "bandwidth_min": 300.0}})
    result = tune(problem, check=False)
    assert result.status == "infeasible"
    assert not result.success
    assert "delay_margin_s" in result.violated and "bandwidth_min" in result.violated
    assert "delay_margin_s" in result.message


def test_resolve_does_not_rebuild(paper):
    tuner = Tuner()
    first = tuner.tune(paper, check=False)
    assert tuner.builds == 1
    changed = [
        _perturb(paper, {"requirements": {"delay_margin_s": 1.1e-3}}),
        _perturb(paper, {"objective": {"weight": 0.7}}),
        dataclasses.replace(paper, bounds=dataclasses.replace(paper.bounds, Kp=(0.0, 15.0))),
        dataclasses.replace(paper, loads=(dataclasses.replace(paper.loads[0], I_l=0.08),)),
    ]
    for problem in changed:
        again = tuner.tune(problem, check=False)
        assert tuner.builds == 1, "a parameter change must not rebuild the NLP"
        assert not again.solver.rebuilt and again.solver.build_s == 0.0
        fresh = Tuner().tune(problem, check=False)
        assert fresh.solver.rebuilt
        np.testing.assert_allclose(
            [again.design.Kp, again.design.wc, again.objective],
            [fresh.design.Kp, fresh.design.wc, fresh.objective], rtol=1e-7)
    assert first.status == "optimal"


def test_modes_agree(paper):
    rule = Tuner(mode="rule").tune(paper, check=False)
    equal = Tuner(mode="free", damping="equal").tune(paper, check=False)
    at_least = Tuner(mode="free", damping="at_least").tune(paper, check=False)
    for r in (rule, equal, at_least):
        assert r.status == "optimal", r.message
    # with the damping held exactly at 0.875, K_d is the exact rule (no fit error)
    from seaopt.loop.damping import kd_for_damping

    kd_exact = kd_for_damping(paper.spec().nominal, equal.design.Kp, paper.damping_ratio)
    assert equal.design.Kd == pytest.approx(kd_exact, rel=1e-7)
    # the rule mode differs from it only through the polynomial fit's error in K_d
    fit = Tuner().fit(paper)
    assert abs(rule.design.Kd - kd_for_damping(paper.spec().nominal, rule.design.Kp)) <= fit.max_error
    assert rule.objective == pytest.approx(equal.objective, rel=1e-2)
    assert rule.design.Kp == pytest.approx(equal.design.Kp, rel=1e-3)
    # damping >= 0.875 relaxes damping = 0.875: never worse, to the accuracy of two IPOPT optima (tol 1e-10):
    # measured 5.6e-10 better, but 3.0e-10 worse with bound_relax_factor = 0 (IPOPT's default 1e-8 bound
    # relaxation favours the inequality), so 1e-9 is three times the solves' own disagreement
    assert at_least.objective <= equal.objective * (1 + 1e-9)


def test_status_map_never_calls_acceptable_success():
    assert IPOPT_STATUS["Solved_To_Acceptable_Level"] != "solved"
    assert IPOPT_STATUS["Solve_Succeeded"] == "solved"


def test_result_json(paper, tuner):
    import json

    data = json.loads(json.dumps(tuner.tune(paper, check=False).to_dict(), allow_nan=False))
    assert data["status"] == "optimal"
    assert set(data["design"]) == {"Kp", "Kd", "wc"}
    assert {"name", "iterations", "build_s", "solve_s"} <= set(data["solver"])
    assert {"Kp", "wc", "objective", "feasible"} <= set(data["initial_guess"])
    assert "max_discrepancy" in data["check"] or data["check"]["agrees"] is None
    assert len(data["scenarios"]) == 1 and data["requirements"]


@pytest.mark.parametrize("limit", [1e-3, 0.05])
def test_time_limit_ends_with_an_honest_status(paper, limit):
    """A budget too short to finish: the run stops, says why, and never claims optimality or infeasibility."""
    result = tune(paper, time_limit_s=limit, check=False)
    if result.status == "optimal":  # 50 ms can be enough on a fast machine: then nothing was cut
        return
    assert result.status in ("feasible", "solver_failure"), result.message
    assert f"time limit of {limit:g} s" in result.message
    assert result.status != "feasible" or result.evaluation.feasible


@pytest.mark.parametrize("limit", [0.0, -1.0, math.inf, math.nan, 1e6])
def test_time_limit_out_of_range_is_refused(limit):
    with pytest.raises(ValueError, match="time_limit_s must be in"):
        Tuner(time_limit_s=limit)
