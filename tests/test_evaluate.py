"""evaluate(): requirement checks over scenarios and the JSON form."""

from __future__ import annotations

import dataclasses
import json
import math

import pytest

from seaopt.errors import ValidationError
from seaopt.evaluate import check_requirements, evaluate
from seaopt.goals import Requirements
from seaopt.goals.context import Scenario
from seaopt.loop.model import TABLE1
from seaopt.problem import load_problem, problem_from_dict
from seaopt.references import PREVIOUS_DESIGN, REPORT_DESIGN


def _problem(**req):
    return problem_from_dict({
        "plant": dataclasses.asdict(TABLE1),
        "loads": {"I_l_min": 0.04, "I_l_max": 10.0, "count": 3},
        "requirements": req,
    })


def test_previous_design_on_the_paper_problem(paper_path):
    ev = evaluate(load_problem(paper_path), **PREVIOUS_DESIGN.as_dict())
    # formulation.md: the previous design misses the 40 rad/s bandwidth at the smallest load
    assert ev.violated == ("bandwidth_min",)
    assert not ev.feasible
    assert ev.check is not None and ev.check.agrees
    bw = next(r for r in ev.requirements if r.name == "bandwidth_min")
    assert bw.value == pytest.approx(34.27, abs=0.01)
    assert bw.slack == pytest.approx(bw.value - 40.0, rel=1e-12)


def test_report_design_is_infeasible_with_named_requirements(paper_path):
    ev = evaluate(load_problem(paper_path), **REPORT_DESIGN.as_dict(), check=False)
    # formulation.md section 5: with the nominal 15 dB effort bound the report's optimum fails
    assert set(ev.violated) == {"delay_margin_s", "effort_max_db"}
    assert ev.check is None


def test_worst_case_over_scenarios():
    ev = evaluate(_problem(), **PREVIOUS_DESIGN.as_dict(), check=False)
    pm = next(r for r in ev.requirements if r.name == "phase_margin_deg")
    assert pm.value == min(m.phase_margin_deg for m in ev.scenarios)
    assert len(pm.per_scenario) == 3
    bw = next(r for r in ev.requirements if r.name == "bandwidth_min")
    assert bw.value == min(m.bandwidth for m in ev.scenarios)


def test_kd_from_the_damping_rule(paper_path):
    exact = evaluate(load_problem(paper_path), Kp=3.0, wc=105.4, kd_rule="exact", check=False)
    assert exact.kd_source == "damping rule"
    assert exact.design.Kd == pytest.approx(0.0197, rel=1e-3)
    fit = evaluate(load_problem(paper_path), Kp=3.0, wc=105.4, check=False)  # the rule tune uses
    assert fit.kd_source == "damping-rule fit"
    assert fit.design.Kd == pytest.approx(0.0204, rel=5e-3)  # the degree-8 fit is 3 % off at K_p = 3


def test_switched_off_requirements_are_not_checked():
    ev = evaluate(_problem(bandwidth_min=False, effort_max_db=False), **PREVIOUS_DESIGN.as_dict(),
                  check=False)
    assert {r.name for r in ev.requirements} == {"stable", "phase_margin_deg", "delay_margin_s"}


def test_loaded_effort_of_a_free_load_is_rejected_up_front():
    with pytest.raises(ValidationError, match="loads.d_l"):
        _problem(effort_map="loaded")


def test_nan_metric_counts_as_violated():
    problem = _problem()
    m = evaluate(problem, **PREVIOUS_DESIGN.as_dict(), check=False).scenarios
    broken = (dataclasses.replace(m[0], bandwidth=math.nan),) + m[1:]
    spec = problem.spec()
    scenarios = tuple(Scenario(spec, PREVIOUS_DESIGN, ld, s)
                      for ld, s in zip(problem.loads, broken, strict=True))
    checks = check_requirements(Requirements(), scenarios)
    bw = next(r for r in checks if r.name == "bandwidth_min")
    assert not bw.holds and math.isnan(bw.value)


def test_json_round_trip(paper_path):
    ev = evaluate(load_problem(paper_path), **PREVIOUS_DESIGN.as_dict())
    data = json.loads(json.dumps(ev.to_dict(), allow_nan=False))
    assert data["design"] == {"Kp": 3.0, "Kd": 0.019, "wc": 105.4}
    assert data["scenarios"][0]["gain_margin_db"] == "inf"
    assert data["check"]["agrees"] is True
    names = [r["name"] for r in data["requirements"]]
    assert names[0] == "stable" and "delay_margin_s" in names
