"""The solvers behind a built NLP: the SQP's optimum, IPOPT where the SQP does not converge."""

from __future__ import annotations

import time
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from seaopt.campaign import catalogue, draw_case, run_case
from seaopt.problem import load_problem
from seaopt.tuning.backends import SQP_OPTIONS, Evaluation, Solvers, ipopt_options
from seaopt.tuning.guess import grid_guess
from seaopt.tuning.nlp import TuningNLP
from seaopt.tuning.solve import Tuner, backed_off
from seaopt.tuning.status import outcome

PAPER = load_problem("problems/paper.toml")
FIT = Tuner().fit(PAPER)


@pytest.fixture(scope="module")
def start() -> np.ndarray:
    tuner = Tuner()
    nlp, _ = tuner.nlp(PAPER)
    return tuner.start(nlp, PAPER, grid_guess(PAPER, FIT).best)


def _solve(start: np.ndarray, **kw):
    nlp = TuningNLP(PAPER, "rule", FIT, **kw)
    return nlp, nlp.solve(start, backed_off(PAPER), stated=PAPER)


def test_the_sqp_lands_on_the_optimum_ipopt_reaches_without_its_bound_relaxation(start):
    """IPOPT stops inside its bound_relax_factor (1e-8) of the active rows; the SQP does not.

    Measured: the SQP and IPOPT with ``bound_relax_factor = 0`` agree to 1.5e-9 in K_p and 5e-10
    in w_c; IPOPT as configured is 1.3e-8 away in w_c. Both stop at a KKT tolerance of 1e-10.
    """
    _, sqp = _solve(start)
    _, exact = _solve(start, plugin="ipopt", ipopt_options={"bound_relax_factor": 0.0})
    assert sqp.solver == "sqpmethod+qpoases" and exact.solver == "ipopt"
    assert outcome(sqp.return_status) == outcome(exact.return_status) == "solved"
    np.testing.assert_allclose([sqp.Kp, sqp.wc], [exact.Kp, exact.wc], rtol=1e-8)
    assert sqp.max_violation <= 1e-10


def test_ipopt_takes_over_where_the_sqp_does_not_converge(start):
    _, raw = _solve(start, plugin_options={**SQP_OPTIONS, "max_iter": 1})
    _, alone = _solve(start, plugin="ipopt")
    assert raw.solver == "ipopt" and outcome(raw.return_status) == "solved"
    np.testing.assert_allclose([raw.Kp, raw.wc], [alone.Kp, alone.wc], rtol=1e-12)


def test_ipopt_is_built_on_first_use_and_counted_as_build_time(start):
    nlp = TuningNLP(PAPER, "rule", FIT, plugin_options={**SQP_OPTIONS, "max_iter": 1})
    before = nlp.build_s
    t0 = time.perf_counter()
    raw = nlp.solve(start, backed_off(PAPER), stated=PAPER)
    wall = time.perf_counter() - t0
    assert raw.solver == "ipopt"
    built = nlp.build_s - before
    assert built > 0.0
    assert raw.solve_s + built <= wall  # the build is not part of the solve's time


def test_without_fallback_the_sqps_own_failure_is_the_verdict(start):
    _, raw = _solve(start, plugin_options={**SQP_OPTIONS, "max_iter": 1}, fallback=False)
    assert raw.solver == "sqpmethod+qpoases"
    assert raw.return_status == "Maximum_Iterations_Exceeded"
    assert outcome(raw.return_status) == "failure"


def test_a_solver_that_raises_hands_over_to_the_next():
    x = ca.SX.sym("x", 2)
    nlp = {"x": x, "f": ca.sumsqr(x - 1.0), "g": x[0] + x[1]}
    # qrqp told to raise on failure, with no iterations to succeed in
    raising = {**SQP_OPTIONS, "qpsol": "qrqp", "qpsol_options": {"max_iter": 0, "error_on_fail": True,
                                                                   "print_iter": False, "print_header": False,
                                                                   "print_info": False}}
    alone = Solvers(nlp, "sqpmethod", ipopt_options("rule", {}), raising, fallback=False)
    with pytest.raises(RuntimeError):
        alone.solve(x0=[0.0, 0.0], lbg=-1.0, ubg=1.0)
    paired = Solvers(nlp, "sqpmethod", ipopt_options("rule", {}), raising)
    solved = paired.solve(x0=[0.0, 0.0], lbg=-1.0, ubg=1.0)
    assert solved.solver == "ipopt" and solved.stats["success"]
    np.testing.assert_allclose(np.asarray(solved.solution["x"]).ravel(), [0.5, 0.5], atol=1e-8)


QRQP = {"qpsol": "qrqp", "qpsol_options": {"print_iter": False, "print_header": False, "print_info": False},
        "print_iteration": False, "print_header": False, "print_status": False}


@pytest.mark.parametrize("options", [None, QRQP], ids=["default", "qrqp without print_time"])
def test_building_and_solving_print_nothing(capsys, start, options):
    """qpOASES prints its licence banner on every build, CasADi its timings unless told not to."""
    nlp = TuningNLP(PAPER, "rule", FIT, plugin_options=options)
    raw = nlp.solve(start, backed_off(PAPER), stated=PAPER)
    assert outcome(raw.return_status) == "solved"
    assert capsys.readouterr().out == ""


@pytest.mark.parametrize("plugin, name", [("sqpmethod", "sqpmethod+qpoases (rule)"),
                                          ("ipopt", "ipopt (rule)")])
def test_the_result_names_the_solver_that_produced_it(plugin, name):
    result = Tuner(plugin=plugin).tune(PAPER)
    assert result.status == "optimal"
    assert result.solver.name == name


@pytest.mark.parametrize("make", [lambda: Tuner(plugin="snopt"),  # type: ignore[arg-type]
                                  lambda: Solvers({}, "snopt", {})])  # type: ignore[arg-type]
def test_an_unknown_plugin_is_refused(make):
    with pytest.raises(ValueError, match="plugin must be 'sqpmethod' or 'ipopt'"):
        make()


def test_a_solve_whose_sqp_leaves_no_status_ends_as_ipopts():
    """Campaign seed 925: a NaN in a callback ends the SQP without a status (its stats() raises)."""
    case = draw_case(np.random.default_rng(925), catalogue(Path("problems")))
    outcome = run_case(case)
    assert outcome.broken == (), outcome.message
    assert outcome.status == "infeasible"  # as with IPOPT alone: locally infeasible from every start


def test_a_buffered_call_reads_numbers_arrays_and_defaults():
    """The buffer evaluates what the function's own call does, to the bit, and fills inputs alike."""
    x, y = ca.SX.sym("x", 3), ca.SX.sym("y", 3)
    f = ca.Function("f", [x, y], [x * y + ca.sin(x), ca.sum1(x)], ["x", "y"], ["xy", "total"],
                    {"default_in": [0.0, 2.0]})
    ev = Evaluation(f)
    a = np.array([0.3, -1.2, 4.5])
    got = ev(x=a, y=0.5)
    want = f(x=a, y=0.5)
    np.testing.assert_array_equal(got["xy"], np.asarray(want["xy"]).ravel())
    np.testing.assert_array_equal(got["total"], np.asarray(want["total"]).ravel())
    np.testing.assert_array_equal(ev(x=a)["xy"], np.asarray(f(x=a)["xy"]).ravel())  # y's default, 2
    first = ev(x=a)["xy"]
    ev(x=2.0 * a)
    np.testing.assert_array_equal(first, np.asarray(f(x=a)["xy"]).ravel())  # outputs are copies
    with pytest.raises(ValueError, match="`x` has 2 entries, expected 3"):
        ev(x=[1.0, 2.0])
    with pytest.raises(ValueError, match="not an input"):
        ev(z=1.0)


def test_the_solvers_report_the_statistics_of_their_last_solve():
    x = ca.SX.sym("x", 2)
    solvers = Solvers({"x": x, "f": ca.sumsqr(x - 1.0) + x[0] ** 4, "g": x[0] + x[1]}, "sqpmethod",
                      ipopt_options("rule", {}))
    solved = solvers.solve(x0=[0.0, 0.0], lbg=-1.0, ubg=0.5)
    assert solvers.stats("sqpmethod") == solved.stats and solved.stats["success"]
    again = solvers.solve(x0=[0.0, 0.0], lbg=-1.0, ubg=0.5)  # the buffer counts on; stats are per solve
    assert again.stats["n_call_nlp_hess_l"] == solved.stats["n_call_nlp_hess_l"] == solved.stats["iter_count"]
    direct = solvers.function("sqpmethod")(x0=[0.0, 0.0], lbg=-1.0, ubg=0.5)  # the function's own memory
    np.testing.assert_allclose(solved.solution["x"], np.asarray(direct["x"]).ravel(), rtol=1e-12)
