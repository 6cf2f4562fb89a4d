"""Peak rows (grid, movable samples, the DC limit) and the proof from a DC value no design moves."""

from __future__ import annotations

import dataclasses

import pytest
from numpy.testing import assert_allclose

from seaopt.loop.controller import Design
from seaopt.loop.model import Load
from seaopt.loop.responses import dc_value
from seaopt.loop.sampled import db
from seaopt.problem import load_problem
from seaopt.tuning.solve import tune

FRICTION = 1.5  # N m s/rad: a viscous load makes the loaded effort finite at DC


@pytest.fixture(scope="module")
def viscous(paper_path):
    base = load_problem(paper_path)
    loads = (Load(I_l=0.04, d_l=FRICTION), Load(I_l=3.0, d_l=FRICTION))
    return dataclasses.replace(base, loads=loads,
                               objective=dataclasses.replace(base.objective, design_load=loads[0]))


def _dc_db(problem, name):
    """|H(0)| [dB] at the worst load, at two unrelated designs (it must not depend on them)."""
    values = [[float(db(abs(dc_value(problem.spec(), name, d, ld)))) for ld in problem.loads]
              for d in (Design(Kp=1.0, Kd=0.01, wc=50.0), Design(Kp=8.0, Kd=0.05, wc=900.0))]
    assert_allclose(values[0], values[1], rtol=1e-12, atol=1e-12)
    return max(values[0])


def test_loaded_effort_below_its_dc_value_is_proven_infeasible(viscous):
    dc = _dc_db(viscous, "H_ru")
    req = viscous.requirements.replace(effort_max_db=dc - 0.5, effort_map="loaded")
    result = tune(dataclasses.replace(viscous, requirements=req))
    assert result.status == "infeasible" and result.proven, result.message
    assert "DC value" in result.message and "effort_max_db" in result.message


def test_loaded_effort_binding_at_dc_is_met_exactly(viscous):
    """Just above its DC value the loaded effort binds at w = 0, below the grid: the DC row holds it."""
    dc = _dc_db(viscous, "H_ru")
    off = {g.key: None for g in viscous.requirements}
    req = viscous.requirements.replace(**{**off, "effort_max_db": dc + 0.2, "effort_map": "loaded"})
    result = tune(dataclasses.replace(viscous, requirements=req))
    assert result.status == "optimal", result.message
    assert not result.proven
    worst = max(m.effort_loaded_db for m in result.evaluation.scenarios)
    assert worst <= dc + 0.2


def test_reference_peak_below_the_dc_gain_is_proven_infeasible(viscous):
    """With a viscous load |H_ry(0)| = 1 (0 dB) for every design: a peak below it is impossible."""
    assert_allclose(_dc_db(viscous, "H_ry"), 0.0, atol=1e-9)
    req = viscous.requirements.replace(peak_ry_max_db=-0.1)
    result = tune(dataclasses.replace(viscous, requirements=req))
    assert result.status == "infeasible" and result.proven, result.message
    assert "peak_ry_max_db" in result.message


def test_level_at_the_dc_value_is_not_called_infeasible(viscous):
    """The proof compares with the stated level: a loaded-effort level of exactly |H_ru(0)| is no proof,
    although the NLP's backed-off level lies 1e-6 (relative) below it."""
    dc = _dc_db(viscous, "H_ru")
    off = {g.key: None for g in viscous.requirements}
    req = viscous.requirements.replace(**{**off, "effort_max_db": dc, "effort_map": "loaded"})
    result = tune(dataclasses.replace(viscous, requirements=req))
    assert not result.proven, result.message


def test_a_dc_value_the_design_moves_gives_no_proof(paper_path):
    """With the paper's free loads |H_ry(0)| depends on the design: no certificate, whatever the level."""
    problem = load_problem(paper_path)
    req = problem.requirements.replace(peak_ry_max_db=-0.1)
    result = tune(dataclasses.replace(problem, requirements=req))
    assert not result.proven, result.message
