"""The IAE goal's NLP form (seaopt.goals.step_iae): followers on the zeros of ``y - y_f``.

The row's model is a lower bound of the exact IAE for any follower positions and signs. With the
active followers on the first zeros it is exact (to rounding) when the lobes after the fifth are
below SMALL of the IAE; a response with more lobes than followers loses what those lobes cancel
of each other (3 % and 25 % for the 11- and 15-zero designs below), and the exact check rejects a
design there.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from numpy.testing import assert_allclose

from seaopt.goals.sampling import Samples
from seaopt.goals.step_iae import SMALL
from seaopt.loop.controller import Design
from seaopt.loop.model import Load
from seaopt.loop.step import step_response
from seaopt.problem import load_problem
from seaopt.tuning.guess import grid_guess
from seaopt.tuning.solve import Tuner

LOAD = Load(I_l=0.04, d_l=0.5)
PAPER = load_problem("problems/paper.toml")
#: the IAE binds here (the case of tests/test_goals.py)
PROBLEM = dataclasses.replace(PAPER, loads=(LOAD,),
                              objective=dataclasses.replace(PAPER.objective, design_load=LOAD),
                              requirements=PAPER.requirements.replace(iae_max=0.0061, effort_max_db=None))
IAE_MAX = PROBLEM.requirements.get("iae_max")
#: the symbolic chain's q is exact to rounding of the matrix products (measured: 1.1e-11 of the IAE)
ROUND = 1e-9
#: designs ``(K_p, K_d [s], w_c [rad/s])`` with 1 to 4 zeros of ``y - y_f`` (mode "free": any K_d)
DAMPED = [Design(Kp=kp, Kd=kd, wc=wc)
          for kp, kd, wc in [(11.8, 0.0398, 355.8), (5.0, 0.0, 50.0), (2.0, 0.003, 10.0), (10.0, 0.01, 100)]]
#: 11 and 15 zeros, with the model's measured loss
OSCILLATING = [(Design(Kp=30.0, Kd=0.01, wc=300.0), 0.034), (Design(Kp=20.0, Kd=0.002, wc=100.0), 0.247)]
DESIGNS = DAMPED + [d for d, _ in OSCILLATING]
#: the bound's loss on a ripple then a slow creep back (7 zeros): 0.82 without the tail's sign flip
LOSS_CREEP = 0.330


@pytest.fixture(scope="module")
def free():
    """The IAE problem's NLP in mode "free" (``K_d`` a variable) and its goal."""
    tuner = Tuner(mode="free")
    return tuner.nlp(PROBLEM)[0], PROBLEM.requirements.get("iae_max")


def _model(nlp, goal, design, zeros=None, pattern=None):
    """The row's IAE bound at ``design`` [N m s per N m], followers at ``zeros`` (default: the exact ones)."""
    r = step_response(PROBLEM.spec(), "H_ry", design, LOAD)
    times = nlp.builder.state["step:H_ry"][0].grid.times
    on, scale, tail = goal.pattern(r) if pattern is None else pattern
    m = goal.followers
    z = np.array((list(goal.zeros(r) if zeros is None else zeros) + [times[-1]] * m)[:m])
    samples = Samples({"iae_max:t": z[None, :], "iae_max:on": on[None, :], "iae_max:scale": scale[None, :],
                       "iae_max:tail": tail[None, :]})
    x = np.zeros(nlp.solvers.function(nlp.plugin).size_in(0)[0])
    x[nlp.builder.x_index("Kp")], x[nlp.builder.x_index("Kd")] = design.Kp, design.Kd
    x[nlp.builder.x_index("log_wc")] = np.log(design.wc)
    x[nlp.builder.x_index("iae_max:log_t")] = np.log(z)
    g = np.asarray(nlp.functions["g"](x, nlp.parameters(PROBLEM, samples))).ravel()
    row = next(b.index for b in nlp.builder.rows if b.name == "iae_max[0]")
    return (float(g[row][0]) + 1.0) * (goal.level + 1e-12), r


@pytest.mark.parametrize("design", DAMPED)
def test_the_bound_is_the_iae_with_the_followers_on_the_zeros(free, design):
    """Exact but for the lobes below SMALL that count as one (loss at most twice their sum, a few SMALL
    here: measured up to 7.6e-10); never above the IAE beyond rounding."""
    model, r = _model(*free, design)
    assert len(r.crossings(r.final)) >= 1
    assert r.iae() * (1.0 - 4.0 * SMALL) <= model <= r.iae() * (1.0 + ROUND)


@pytest.mark.parametrize(("design", "loss"), OSCILLATING)
def test_lobes_past_the_followers_are_only_bounded(free, design, loss):
    """More lobes than followers: a lower bound, low by what the intervals cannot separate."""
    model, r = _model(*free, design)
    assert_allclose(1.0 - model / r.iae(), loss, atol=0.002)


@pytest.mark.parametrize("design", DESIGNS)
@pytest.mark.parametrize("shift", [0.9, 1.1])
def test_the_bound_is_below_the_iae_anywhere_else(free, design, shift):
    """Followers off their zeros, or every follower parked: still a lower bound."""
    nlp, goal = free
    d = design
    r = step_response(PROBLEM.spec(), "H_ry", d, LOAD)
    moved, _ = _model(nlp, goal, d, zeros=[z * shift for z in goal.zeros(r)])
    m = goal.followers
    parked, _ = _model(nlp, goal, d, pattern=(np.ones(m), np.ones(m), np.ones(1)))
    assert moved <= r.iae() * (1.0 + ROUND) and parked <= r.iae() * (1.0 + ROUND)
    assert parked < r.iae() * (1.0 - 1e-3)  # a real loss: the lobes above y_f count negatively


def _solved(samples=None):
    tuner = Tuner()
    nlp, _ = tuner.nlp(PROBLEM)
    context = tuner.context(PROBLEM, grid_guess(PROBLEM, tuner.kd_of(PROBLEM)).starts[0])
    start = nlp.start_samples(context) if samples is None else samples
    return nlp, tuner.solve_checked(nlp, PROBLEM, [nlp.start(context)], samples=start)


def test_the_iae_solves_once_with_its_followers_on_the_zeros():
    """Started on the start design's zeros and signs, the followers follow: one solve (three before)."""
    nlp, solved = _solved()
    assert len(solved.solves) == 1 and solved.evaluation.feasible
    r = step_response(PROBLEM.spec(), "H_ry", solved.evaluation.design, LOAD)
    # the goal binds at its backed-off level, RELAX = 2e-8 inside it (less IPOPT's 1e-8 bound relaxation)
    assert_allclose(r.iae(), IAE_MAX.nlp_level(), rtol=5e-8)
    zero = r.crossings(r.final)[0]
    z = float(np.exp(solved.raw.x[nlp.builder.x_index("iae_max:log_t")][0]))
    # |y - y_f| <= (STATIONARY + IPOPT's 1e-8) times the start design's |y' z|: the offset over the slope
    scale = float(solved.samples["iae_max:scale"][0, 0])
    assert abs(z - zero) <= 2e-8 * scale / abs(r.at(zero)[1])  # bound 4.7e-10 s, measured 4e-14


def test_parked_followers_are_put_on_the_zeros_by_the_exchange():
    """All followers parked at the start: the first solve misses the lobe over y_f; the exchange wakes one."""
    parked = Samples({"iae_max:on": np.ones((1, IAE_MAX.followers))})
    nlp, solved = _solved(parked)
    assert len(solved.solves) == 2 and solved.evaluation.feasible
    assert_allclose(solved.samples["iae_max:on"], [[2.0, 1.0, 1.0, 1.0, 1.0]])
    r = step_response(PROBLEM.spec(), "H_ry", solved.evaluation.design, LOAD)
    assert_allclose(r.iae(), IAE_MAX.nlp_level(), rtol=5e-8)
    _, once = _solved()
    assert_allclose([solved.raw.Kp, solved.raw.wc], [once.raw.Kp, once.raw.wc], rtol=1e-7)


def test_the_lobes_after_the_followers_count_with_the_sign_of_their_sum(free):
    """A ripple, then a slow creep back (7 zeros): the lumped lobes' sum has the other sign than the first."""
    nlp, goal = free
    creep = Design(Kp=30.0, Kd=0.003, wc=30.0)
    r = step_response(PROBLEM.spec(), "H_ry", creep, LOAD)
    on, scale, tail = goal.pattern(r)
    assert tail[0] == 2.0
    flipped, _ = _model(nlp, goal, creep)
    kept, _ = _model(nlp, goal, creep, pattern=(on, scale, np.ones(1)))
    assert kept < flipped <= r.iae() * (1.0 + ROUND)
    assert_allclose(1.0 - flipped / r.iae(), LOSS_CREEP, atol=0.002)


def test_the_view_draws_the_error_whose_area_is_the_iae():
    """``|y - y_f|`` up to where 99.9 % of its area is reached; the title gives the exact IAE."""
    design = DAMPED[0]
    (view,) = IAE_MAX.view(PROBLEM.spec(), design, (LOAD,))
    r = step_response(PROBLEM.spec(), "H_ry", design, LOAD)
    (curve,) = view.curves
    assert f"{r.iae():.4g} N m s/N m (limit 0.0061 N m s/N m)" in view.title
    assert_allclose(curve.y, np.abs(r.y - r.final)[:curve.y.size])
    # the knots' trapezoids are within 1e-3 of the exact area; the window holds at least 99.9 % of it
    assert 0.998 * r.iae() <= np.trapezoid(curve.y, curve.x) <= 1.001 * r.iae()
    assert curve.x[-1] < r.t[-1]
