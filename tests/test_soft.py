"""Soft goals (systune's form): minimise the worst normalised soft goal subject to the hard goals."""

from __future__ import annotations

import dataclasses
import itertools
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from seaopt import Design, evaluate, load_problem, tune
from seaopt.errors import SeaoptError
from seaopt.goals import Requirements
from seaopt.goals.margins import PhaseMargin
from seaopt.goals.passivity import Passive
from seaopt.goals.peaks import PeakNy
from seaopt.goals.sensitivity import DiskMargin

SOFT = "problems/paper_soft.toml"


@pytest.mark.parametrize("goal, value, expected", [
    (PhaseMargin(45.0), 90.0, 0.5),            # ratio, min: level / value
    (PhaseMargin(45.0), 30.0, 1.5),
    (DiskMargin(1.2), 0.6, 2.0),
    (PeakNy(2.0), 8.0, 10.0 ** (6.0 / 20.0)),  # dB, max: the magnitudes' ratio
    (PeakNy(2.0), 2.0, 1.0),
    (Passive(0.0), -0.25, 1.25),               # offset, min: 1 + level - value
    (Passive(0.0), 0.5, 0.5),
])
def test_normalised_value_is_one_at_the_level_and_below_one_when_met(goal, value, expected):
    assert_allclose(goal.normalised_value(value), expected, rtol=1e-12)
    assert goal.normalised_value(goal.level) == pytest.approx(1.0)
    assert (goal.normalised_value(value) <= 1.0) == (goal.slack(value) >= 0.0)


@pytest.mark.parametrize("goal", [PhaseMargin(45.0), PeakNy(2.0), Passive(0.0)])
def test_relaxed_level_is_where_the_normalised_value_reaches_t(goal):
    import casadi as ca

    for t in (0.5, 1.0, 2.0):
        relaxed = float(ca.DM(goal.relaxed(ca.DM(goal.level), ca.DM(t))))
        assert_allclose(goal.normalised_value(relaxed), t, rtol=1e-12)


@pytest.fixture(scope="module")
def soft_result():
    return tune(load_problem(SOFT))


def test_soft_problem_minimises_the_worst_normalised_soft_goal(soft_result):
    r = soft_result
    assert r.status == "optimal", r.message
    soft = [c for c in r.evaluation.requirements if c.soft]
    assert {c.name for c in soft} == {"sensitivity_peak_max_db", "disk_margin_min"}
    assert_allclose(r.objective, max(c.normalised for c in soft), rtol=1e-12)
    assert any(b.key in {c.name for c in soft} for b in r.binding)
    data = r.to_dict()
    assert data["objective_is"] == "the worst normalised soft goal"
    assert {q["name"]: q["soft"] for q in data["requirements"]}["disk_margin_min"] is True


def test_no_design_nearby_that_meets_the_hard_goals_has_a_better_worst_soft_goal(soft_result):
    """A local check, independent of the NLP: exact evaluations on a small box around the optimum."""
    problem, d = load_problem(SOFT), soft_result.design  # evaluate takes K_d from the fit tune uses
    better = []
    for kp, wc in itertools.product(d.Kp * np.array([0.97, 0.99, 1.0]), d.wc * np.array([0.97, 1.0, 1.03])):
        ev = evaluate(problem, Kp=float(kp), wc=float(wc))
        if ev.feasible and ev.soft_objective < soft_result.objective * (1.0 - 1e-6):
            better.append((kp, wc, ev.soft_objective))
    assert not better


def test_a_violated_soft_goal_leaves_the_design_feasible():
    problem = load_problem(SOFT)
    tight = dataclasses.replace(problem, requirements=problem.requirements.replace(disk_margin_min=1.9))
    r = tune(tight)
    assert r.status == "optimal", r.message
    disk = next(c for c in r.evaluation.requirements if c.name == "disk_margin_min")
    assert disk.soft and not disk.holds and disk.normalised > 1.0 and r.evaluation.feasible
    assert "disk_margin_min" not in r.evaluation.violated


def test_a_soft_effort_goal_is_minimised_not_bounded():
    """Hard, the effort sits on its level (the exact K_p bound); soft, it is the objective and falls below."""
    base = load_problem("problems/paper.toml")
    values = {}
    for soft in ([], ["effort_max_db"]):
        req = base.requirements.replace(effort_max_db=5.0, soft=soft)
        r = tune(dataclasses.replace(base, requirements=req))
        assert r.status == "optimal", r.message
        values[bool(soft)] = next(c for c in r.evaluation.requirements if c.name == "effort_max_db")
    assert_allclose(values[False].value, 5.0, atol=1e-4) and not values[False].soft
    assert values[True].soft and values[True].value < 4.0 and values[True].normalised < 1.0


@pytest.mark.parametrize("table, message", [
    ({"soft": ["disk_margin_min"]}, "disk_margin_min"),   # the goal is off
    ({"soft": ["no_such_goal"]}, "no_such_goal"),
    ({"soft": "phase_margin_deg"}, "list"),
])
def test_bad_soft_lists_name_the_key(table, message):
    with pytest.raises(SeaoptError, match=message):
        Requirements.from_table(table)


def test_evaluate_reports_soft_goals_without_requiring_them():
    problem = load_problem(SOFT)
    ev = evaluate(problem, Design(Kp=4.0, Kd=0.02, wc=900.0))
    soft = {c.name: c for c in ev.requirements if c.soft}
    assert set(soft) == {"sensitivity_peak_max_db", "disk_margin_min"}
    assert ev.soft_objective == max(c.normalised for c in soft.values())
    assert ev.feasible == all(c.holds for c in ev.requirements if not c.soft)


@pytest.mark.parametrize("margin", ["phase_margin_deg", "disk_margin_min"])
def test_margin_objective_maximises_the_margin(margin):
    """The hard goals of paper_soft.toml (bandwidth, DC gain, effort) with one margin maximised."""
    soft = load_problem(SOFT)
    req = soft.requirements.replace(soft=[], sensitivity_peak_max_db=None)
    report = dataclasses.replace(soft.objective, kind="report")
    base = dataclasses.replace(soft, requirements=req, objective=report)
    problem = dataclasses.replace(base, objective=dataclasses.replace(report, kind="margin", margin=margin))
    assert problem.requirements.soft == (margin,)
    r = tune(problem)
    assert r.status == "optimal", r.message
    value = next(c for c in r.evaluation.requirements if c.name == margin).value
    assert_allclose(r.objective, problem.requirements.get(margin).level / value, rtol=1e-12)
    hard = tune(base)  # the report's objective, the same hard goals
    hard_value = next(c for c in hard.evaluation.requirements if c.name == margin).value
    assert value >= hard_value - 1e-9
    # a local maximum (the problem is not convex): no feasible neighbour has a larger margin
    d = r.design
    for kp, wc in itertools.product(d.Kp * np.array([0.99, 1.01]), d.wc * np.array([0.99, 1.01])):
        ev = evaluate(problem, Kp=float(kp), wc=float(wc))
        neighbour = next(c for c in ev.requirements if c.name == margin).value
        assert not ev.feasible or neighbour <= value * (1.0 + 1e-6)


@pytest.mark.parametrize("objective, requirements, message", [
    ({"kind": "margin"}, {}, "objective.margin"),
    ({"kind": "margin", "margin": "bandwidth_min"}, {}, "objective.margin"),
    ({"kind": "margin", "margin": "gain_margin_db"}, {}, "requirements.gain_margin_db"),
    ({"kind": "soft"}, {}, "soft goals"),
    ({"kind": "best"}, {}, "objective.kind"),
    ({"margin": "phase_margin_deg"}, {}, "objective.margin"),
])
def test_bad_objectives_name_the_field(tmp_path, objective, requirements, message):
    text = Path("problems/paper.toml").read_text()
    lines = "".join(f"{k} = {v!r}\n".replace("'", '"') for k, v in objective.items())
    path = tmp_path / "p.toml"
    path.write_text(text.replace("[objective]\n", "[objective]\n" + lines))
    with pytest.raises(SeaoptError, match=message):
        load_problem(path)


def test_soft_goals_in_a_file_make_the_objective_soft():
    assert load_problem(SOFT).objective.kind == "soft"
    assert load_problem("problems/paper.toml").objective.kind == "report"


def test_iae_objective_minimises_the_step_error():
    from seaopt import Load

    base = load_problem("problems/paper.toml")
    loads = (Load(I_l=0.04, d_l=0.5),)  # a free load never reaches 1 (its IAE is infinite)
    objective = dataclasses.replace(base.objective, design_load=loads[0])
    report = dataclasses.replace(base, loads=loads, requirements=base.requirements.replace(iae_max=0.05),
                                 objective=objective)
    iae = dataclasses.replace(report, objective=dataclasses.replace(report.objective, kind="iae"))
    assert iae.requirements.soft == ("iae_max",)
    r, ref = tune(iae), tune(report)
    assert r.status == "optimal" and ref.status == "optimal", (r.message, ref.message)
    value = next(c for c in r.evaluation.requirements if c.name == "iae_max").value
    ref_value = next(c for c in ref.evaluation.requirements if c.name == "iae_max").value
    assert_allclose(r.objective, value / 0.05, rtol=1e-12)
    assert value <= ref_value * (1.0 + 1e-6)  # no worse than the report's objective's design
