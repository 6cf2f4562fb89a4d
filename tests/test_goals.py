"""Tests generated from the goal registry: a goal cannot be registered without passing them.

For every goal: (a) its exact metric against an independent computation made here (a dense
grid of the closed-form responses, or the poles), (b) a problem where it binds tunes to
``optimal`` with the goal active and python-control agreeing on it, (c) a level that cannot be
met is reported ``infeasible`` naming it, (d) a deliberately wrong exact metric is caught by
the cross-check.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest
from numpy.testing import assert_allclose

from seaopt import REGISTRY, Design, Load, tune
from seaopt.check import cross_check
from seaopt.evaluate import evaluate
from seaopt.goals import Goal, Requirements
from seaopt.goals.context import Scenario
from seaopt.loop.metrics import scenario_metrics
from seaopt.loop.responses import dc_value, frequency_response
from seaopt.problem import Bounds, load_problem

PAPER = "problems/paper.toml"
DESIGN = Design(Kp=10.0, Kd=0.036, wc=600.0)  # a design with phase crossovers at large loads
LOADS = (Load(I_l=0.04), Load(I_l=1.5874), Load(I_l=10.0, d_l=0.5))
DENSE = np.geomspace(1e-3, 1e7, 400001)

@dataclass(frozen=True)
class Case:
    """A goal's tuning problems: one where it binds, one level that cannot be met."""

    loads: tuple[Load, ...]
    binds: dict[str, Any]
    impossible: dict[str, Any]
    mode: str = "rule"
    problem: dict[str, Any] = field(default_factory=dict)  # other fields of the problem
    impossible_problem: dict[str, Any] = field(default_factory=dict)
    #: False only where this plant gives no optimum with the goal active (see its comment)
    active: bool = True


L1 = (Load(I_l=0.04),)
NO_DM = {"delay_margin_s": None}
#: per goal key; the levels make the goal active at the optimum (checked through `binding`)
CASES: dict[str, Case] = {
    "phase_margin_deg": Case(L1, {"phase_margin_deg": 65.0, **NO_DM}, {"phase_margin_deg": 179.0}),
    "delay_margin_s": Case(L1, {}, {"delay_margin_s": 5.0}),
    "gain_margin_db": Case((Load(I_l=0.04), Load(I_l=10.0)),
                           {"effort_max_db": None, "gain_margin_db": 20.0, **NO_DM},
                           {"gain_margin_db": 59.0},
                           # with a loop delay the phase crosses -180 deg at every design
                           impossible_problem={"loop_delay_s": 0.5e-3}),
    # the bandwidth grows with the objective along every other boundary of this plant (Kp at the
    # effort cap, w_c up to the delay margin), so no optimum has it active; (c) shows its rows bite
    "bandwidth_min": Case((Load(I_l=0.04), Load(I_l=10.0)), {"bandwidth_min": 120.0}, {"bandwidth_min": 5e4},
                          active=False),
    "dc_gain_min": Case(L1, {"dc_gain_min": 0.3, "effort_max_db": None}, {"dc_gain_min": 2.0},
                        problem={"bounds": Bounds(wc=(1.0, 5.0))}),
    "effort_max_db": Case(L1, {}, {"effort_max_db": 0.0}),
    "peak_ry_max_db": Case(L1, {"peak_ry_max_db": -0.1, "effort_max_db": None, **NO_DM},
                           {"peak_ry_max_db": -30.0}),
    "peak_dy_max_db": Case(L1, {"peak_dy_max_db": -32.5, **NO_DM}, {"peak_dy_max_db": -80.0}, mode="free"),
    "peak_ny_max_db": Case(L1, {"peak_ny_max_db": 0.5}, {"peak_ny_max_db": -60.0}),
}


def _goal(cls: type[Goal]) -> Goal:
    return cls(level=float(np.clip(1.0, *cls.bounds)))


def _independent(goal: Goal, spec, design: Design, load: Load) -> float:
    """The metric by brute force on a dense grid of the closed forms (or from the DC limit)."""
    def mag(name: str, ld: Load | None) -> np.ndarray:
        return np.abs(frequency_response(spec, name, design, DENSE, ld))

    key = goal.key
    if key in ("peak_ry_max_db", "peak_dy_max_db", "peak_ny_max_db"):
        name = {"peak_ry_max_db": "H_ry", "peak_dy_max_db": "H_dy", "peak_ny_max_db": "H_ny"}[key]
        return 20 * math.log10(max(mag(name, load).max(), abs(dc_value(spec, name, design, load))))
    if key == "effort_max_db":
        ld = None if goal.effort_map == "nominal" else load  # type: ignore[attr-defined]
        return 20 * math.log10(max(mag("H_ru", ld).max(), spec.lam + design.Kp))
    if key == "dc_gain_min":
        h = frequency_response(spec, "H_ry", design, np.array([1e-6]), load)
        return float(abs(h[0]))
    L = frequency_response(spec, "L", design, DENSE, load)
    if key in ("phase_margin_deg", "delay_margin_s"):
        i = np.flatnonzero(np.diff(np.sign(np.abs(L) - 1.0)) != 0)
        theta = np.angle(L[i])
        if key == "phase_margin_deg":
            return float(np.min(180.0 - np.degrees(np.abs(theta)), initial=math.inf))
        return float(np.min(((theta + math.pi) % (2 * math.pi)) / DENSE[i], initial=math.inf))
    if key == "gain_margin_db":
        i = np.flatnonzero((np.diff(np.sign(L.imag)) != 0) & (L.real[:-1] < 0))
        gm = -20 * np.log10(np.abs(L.real[i]))
        return float(np.min(np.abs(gm), initial=math.inf))
    if key == "bandwidth_min":
        dc = abs(dc_value(spec, "H_ry", design, load))
        below = np.flatnonzero(mag("H_ry", load) < dc / math.sqrt(2))
        return float(DENSE[below[0]]) if below.size else math.nan
    raise AssertionError(f"no independent computation for {key}: add one when registering the goal")


def _problem(loads: tuple[Load, ...], levels: dict[str, Any], **fields: Any):
    base = load_problem(PAPER)
    req = base.requirements.replace(**levels)
    return dataclasses.replace(base, loads=loads, requirements=req,
                               objective=dataclasses.replace(base.objective, design_load=loads[0]), **fields)


@pytest.mark.parametrize("cls", REGISTRY, ids=lambda c: c.__name__)
def test_every_goal_has_its_cases_and_declarations(cls):
    assert cls.key in CASES or cls.__name__ == "LoadedEffort"
    assert cls.sense in ("min", "max") and cls.unit and cls.label and cls.definition
    lo, hi = cls.bounds
    assert lo < hi and all(t >= 0 for t in cls.tolerance)


@pytest.mark.parametrize("cls", REGISTRY, ids=lambda c: c.__name__)
@pytest.mark.parametrize("load", LOADS, ids=lambda ld: f"I_l={ld.I_l:g},d_l={ld.d_l:g}")
def test_exact_metric_matches_an_independent_computation(cls, load):
    if cls.__name__ == "LoadedEffort" and load.d_l == 0.0:
        return  # a free load's loaded effort is rejected up front (test_loaded_effort_with_a_free_load...)
    goal = _goal(cls)
    problem = _problem((load,), {})
    spec = problem.spec()
    m = scenario_metrics(spec, DESIGN, load)
    exact = float(goal.exact(Scenario(spec, DESIGN, load, m)))
    brute = _independent(goal, spec, DESIGN, load)
    if math.isinf(brute) or math.isnan(brute):
        assert exact == brute or (math.isnan(exact) and math.isnan(brute))
    else:  # the dense grid is 1 point per 0.006 %: crossings agree to that, peaks from below
        assert_allclose(exact, brute, rtol=1e-4, atol=1e-6)
        if cls.sense == "max":
            assert exact >= brute - 1e-9  # the exact peak is refined, never below a grid value


@pytest.mark.parametrize("cls", REGISTRY, ids=lambda c: c.__name__)
def test_a_wrong_metric_is_caught_by_the_cross_check(cls):
    load = LOADS[2] if cls.__name__ == "LoadedEffort" else LOADS[1]
    problem = _problem((load,), {})
    spec = problem.spec()
    m = scenario_metrics(spec, DESIGN, load)

    class Wrong(cls):  # type: ignore[misc, valid-type]
        def exact(self, s: Scenario) -> float:
            return float(super().exact(s)) * 1.01 + 0.01

    good = cross_check(spec, DESIGN, (load,), (m,), (_goal(cls),))
    bad = cross_check(spec, DESIGN, (load,), (m,), (Wrong(level=_goal(cls).level),))
    ours = [c for c in good.comparisons if c.metric == cls.key]
    assert ours and all(c.agrees for c in ours)
    if math.isfinite(ours[0].seaopt):
        assert cls.key in {c.metric for c in bad.disagreements}


@pytest.mark.parametrize("key", sorted(CASES))
def test_binding_problem_is_optimal_with_the_goal_active(key):
    case = CASES[key]
    result = tune(_problem(case.loads, case.binds, **case.problem), mode=case.mode)
    assert result.status == "optimal", result.message
    check = next(r for r in result.evaluation.requirements if r.name == key)
    assert check.holds
    if case.active:
        assert key in {b.key for b in result.binding}
        assert next(b for b in result.binding if b.key == key).multiplier > 0.0
    ours = [c for c in result.evaluation.check.comparisons if c.metric == key]
    assert len(ours) == len(case.loads) and all(c.agrees for c in ours)


@pytest.mark.parametrize("key", sorted(CASES))
def test_a_level_that_cannot_be_met_is_infeasible_naming_the_goal(key):
    case = CASES[key]
    result = tune(_problem(case.loads, case.impossible, **case.impossible_problem), mode=case.mode)
    assert result.status == "infeasible", result.message
    assert key in result.message


def test_requirements_table_round_trip_and_defaults():
    req = Requirements.from_table({"gain_margin_db": 6, "bandwidth_min": False})
    assert req.active() == {"phase_margin_deg": 45.0, "delay_margin_s": 1.25e-3, "gain_margin_db": 6.0,
                            "effort_max_db": 15.0}
    assert req.replace(gain_margin_db=None) == Requirements(bandwidth_min=None)


def test_loaded_effort_with_a_free_load_is_rejected():
    from seaopt.errors import ValidationError

    with pytest.raises(ValidationError, match="loads.d_l"):
        _problem((Load(I_l=0.04),), {"effort_map": "loaded"})


def test_evaluate_takes_kd_from_the_rule_tune_uses():
    problem = load_problem(PAPER)
    result = tune(problem)
    again = evaluate(problem, Kp=result.design.Kp, wc=result.design.wc, check=False)
    assert_allclose(again.design.Kd, result.design.Kd, rtol=1e-12)
    assert again.feasible
