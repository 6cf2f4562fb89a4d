"""The exchange step: the exact check moves the NLP's samples onto a dip it found between them.

The cases are the report's problem with the nominal effort bounded at 9 dB: ``K_p`` is then capped
at 1.82 and only a DOB cut-off near 11.5 rad/s meets the delay margin, where ``|H_ry|`` has a
shallow dip whose bottom the optimum holds at half power, between two of the 12 band samples.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from seaopt.evaluate import evaluate
from seaopt.goals.sampling import BAND_MARGIN, SPREAD, Samples, beside, moved
from seaopt.loop.model import Load
from seaopt.loop.refine import crossings
from seaopt.loop.responses import dc_value, frequency_response
from seaopt.problem import load_problem
from seaopt.references import REPORT_DESIGN
from seaopt.tuning.exchange import dip_bottom, refined, restarted
from seaopt.tuning.guess import grid_guess
from seaopt.tuning.solve import Tuner, backed_off


def _variant(paper_path, loads=(0.04,), design_load=0.04):
    base = load_problem(paper_path)
    return dataclasses.replace(
        base, loads=tuple(Load(I_l=x) for x in loads),
        objective=dataclasses.replace(base.objective, design_load=Load(I_l=design_load)),
        requirements=base.requirements.replace(effort_max_db=9.0))


def _first_solve(problem):
    tuner = Tuner()
    nlp, _ = tuner.nlp(problem)
    x0 = tuner.start(nlp, problem, grid_guess(problem, tuner.kd_of(problem)).starts[0])
    raw = nlp.solve(x0, backed_off(problem))
    return nlp, raw, evaluate(problem, Kp=raw.Kp, Kd=raw.Kd, wc=raw.wc, check=False)


def _half_power_excess(problem, design, load, omega):
    spec = problem.spec()
    dc = abs(dc_value(spec, "H_ry", design, load))
    h = frequency_response(spec, "H_ry", design, np.atleast_1d(omega), load)
    return np.abs(h) ** 2 / (0.5 * dc * dc) - 1.0


@pytest.fixture(scope="module")
def single(paper_path):
    problem = _variant(paper_path)
    return (problem, *_first_solve(problem))


def test_raw_solve_holds_a_dip_between_band_samples(single):
    problem, nlp, raw, ev = single
    assert raw.return_status == "Solve_Succeeded"
    # the NLP's first crossing is hundreds of rad/s, the exact one is inside the dip
    assert raw.omega_b > 500.0 and ev.design_point.bandwidth < 12.0
    assert ev.violated == ("bandwidth_min",)
    # every band sample holds the margin, to IPOPT's accuracy: it relaxes every inequality bound by
    # bound_relax_factor = 1e-8 (default), so an active band row ends up to ~1e-8 below BAND_MARGIN
    # (measured -1.1e-8; +1.4e-10 with the factor 0); 1e-7 allows ten times that
    samples = nlp.default_samples()["objective:band"] * raw.omega_b
    assert np.all(_half_power_excess(problem, ev.design, problem.loads[0], samples) >= BAND_MARGIN - 1e-7)


def test_dip_bottom_is_the_minimum_between_the_two_crossings(single):
    problem, _, raw, ev = single
    load = problem.loads[0]
    bottom = dip_bottom(problem.spec(), ev.design, load, raw.omega_b)
    assert bottom is not None
    down, up = crossings(lambda w: _half_power_excess(problem, ev.design, load, w),
                         np.geomspace(1.0, 40.0, 4001))
    assert down < bottom < up
    around = _half_power_excess(problem, ev.design, load, bottom * np.array([1 - 1e-4, 1.0, 1 + 1e-4]))
    assert around[1] < 0.0 and around[1] <= around.min()


def test_no_dip_below_a_plain_first_crossing(paper_path):
    problem = load_problem(paper_path)
    ev = evaluate(problem, Kp=REPORT_DESIGN.Kp, Kd=REPORT_DESIGN.Kd, wc=REPORT_DESIGN.wc, check=False)
    below = ev.design_point.bandwidth * 0.999
    assert dip_bottom(problem.spec(), REPORT_DESIGN, problem.loads[0], below) is None


def test_refined_moves_first_band_samples_onto_the_dip(single):
    problem, nlp, raw, ev = single
    new = refined(nlp, problem, raw, ev)
    default = nlp.default_samples()
    assert new is not None
    assert "effort_max_db:omega" not in default.values  # rule mode: the effort is an exact K_p bound
    assert_allclose(new["bandwidth_min:band"], default["bandwidth_min:band"], rtol=0)  # the design load's
    first = new["objective:band"]
    assert first.shape == default["objective:band"].shape and np.all(np.diff(first) >= 0.0)
    bottom = dip_bottom(problem.spec(), ev.design, problem.loads[0], raw.omega_b)
    assert np.min(np.abs(np.log(first * raw.omega_b / bottom))) < 1e-12


def test_refined_is_none_when_the_exact_check_finds_nothing(paper_path):
    problem = load_problem(paper_path)
    nlp, raw, ev = _first_solve(problem)
    assert ev.feasible
    assert refined(nlp, problem, raw, ev) is None


@pytest.mark.parametrize(("loads", "design_load", "moved"), [
    ((0.04,), 0.04, "objective:band"),
    ((0.04, 0.2), 0.2, "bandwidth_min:band"),  # the dip is at a load other than the design load
    ((0.01, 0.04), 0.01, "objective:band"),
])
def test_tune_exchanges_samples_without_rebuilding(paper_path, loads, design_load, moved):
    problem = _variant(paper_path, loads, design_load)
    nlp, raw, ev = _first_solve(problem)
    assert not ev.feasible
    new = refined(nlp, problem, raw, ev)
    default = nlp.default_samples()
    assert not np.array_equal(new[moved], default[moved])
    tuner = Tuner()
    result = tuner.tune(problem)
    assert result.status == "optimal", result.message
    assert tuner.builds == 1 and result.solver.refinements >= 1
    assert result.evaluation.check is not None and result.evaluation.check.agrees
    level = problem.requirements.active()["bandwidth_min"]
    assert all(m.bandwidth >= level for m in result.evaluation.scenarios)
    # the dip now stays above half power (strictly: the band rows keep BAND_MARGIN at their samples)
    for load in problem.loads:
        bottom = dip_bottom(problem.spec(), result.design, load, level)
        assert bottom is None or _half_power_excess(problem, result.design, load, bottom)[0] > 0.0


def test_samples_are_checked_against_the_nlp(single):
    _, nlp, _, _ = single
    d = nlp.default_samples()
    first = d["objective:band"]
    with pytest.raises(ValueError, match=r"`samples\['objective:band'\]` must have shape"):
        nlp.full_samples(Samples({"objective:band": first[:-1]}))
    with pytest.raises(ValueError, match=r"must lie in \(0, 1\]"):
        nlp.full_samples(Samples({"objective:band": np.where(np.arange(first.size) == 0, 1.5, first)}))
    with pytest.raises(ValueError, match="unknown samples"):
        nlp.full_samples(Samples({"effort": first}))
    filled = nlp.full_samples(Samples({"objective:band": first * 0.5}))
    assert_allclose(filled["objective:band"], first * 0.5, rtol=0)
    assert math.isclose(float(filled["bandwidth_min:band"].max()), 1.0)


def test_a_follower_restarts_from_the_entries_the_exchange_moved(paper_path):
    """A variable that follows a sample restarts at the log of its moved entries; nothing else moves."""
    base = load_problem(paper_path)
    problem = dataclasses.replace(base, loads=(Load(I_l=0.04), Load(I_l=1.5874)),
                                  requirements=base.requirements.replace(overshoot_max_pct=2.0))
    nlp, _ = Tuner().nlp(problem)
    at = nlp.builder.x_index("overshoot_max_pct:log_t")
    x = np.linspace(-3.0, 3.0, nlp.builder.variables[-1].index.stop)
    before = nlp.default_samples()
    t = before["overshoot_max_pct:t"].copy()
    t[1, 0] = 0.05
    after = before.replace("overshoot_max_pct:t", t)
    want = x.copy()
    want[at.start + 1] = math.log(0.05)
    assert_allclose(restarted(nlp, x, None, after), want, rtol=0, atol=0)
    assert_allclose(restarted(nlp, x, after, after), x, rtol=0, atol=0)  # nothing moved: nothing restarts


@pytest.mark.parametrize("at", [339.62, 342.0])
def test_a_drifting_worst_point_keeps_the_samples_it_had(at):
    """The gain margin's phase crossover drifts 342.87 -> 339.62 rad/s as the design moves: the
    samples around the old place stay, so the solves cannot alternate between the two designs."""
    values = moved(np.geomspace(1e-2, 1e5, 9), 342.87, math.inf)
    cluster = values[np.abs(np.log(values / 342.87)) < 2 * SPREAD]
    again = beside(values, at, math.inf)
    assert again.size == values.size
    assert np.isin(cluster, again).all()  # the old cluster is kept ...
    assert_allclose(np.sort(again[np.abs(np.log(again / at)) <= SPREAD * 1.01])[[0, -1]],
                    [at * (1 - SPREAD), at * (1 + SPREAD)], rtol=1e-12)  # ... and the new one added
    assert not np.isin(cluster, moved(values, at, math.inf)).all()  # what moved() alone would lose


def test_a_worst_point_far_from_every_sample_moves_the_nearest():
    values = np.geomspace(1e-2, 1e5, 9)
    assert_allclose(beside(values, 342.87, math.inf), moved(values, 342.87, math.inf), rtol=0)
