"""Exact step responses (seaopt.loop.step), their CasADi form (step_cx) and python-control route.

Closed forms: first order ``1 / (tau s + 1)`` (rise ``tau ln 9``, 2 % settling ``tau ln 50``, IAE
``tau``), second order ``w^2 / (s^2 + 2 zeta w s + w^2)`` (overshoot ``q = e^{-pi zeta / sqrt(1 - zeta^2)}``
at ``pi / w_d``; IAE ``(2 zeta + 2 e^{-sigma t_0} / (1 - q)) / w`` with ``t_0`` the first zero of
``y - 1``; settling and rise as roots of the closed-form ``y(t)`` on the lobe that holds them) and the
band-pass ``w^2 s / (...)`` (peak ``w e^{-sigma t*}``). The exact method is rounding-limited (~1e-12);
the tolerances leave a factor of ~100 for lightly damped cases.
"""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.optimize import brentq

from seaopt.errors import ValidationError
from seaopt.evaluate import evaluate
from seaopt.goals.step import IAE, Overshoot
from seaopt.goals.step_base import STATIONARY, lively_maximum
from seaopt.goals.step_control import ControlStep
from seaopt.loop.batch_responses import batch_step
from seaopt.loop.controller import Design
from seaopt.loop.model import Load
from seaopt.loop.responses import frequency_response
from seaopt.loop.step import TAIL, StepResponse, step_polynomials, step_response
from seaopt.loop.step_cx import StepChain, doubling_grid
from seaopt.problem import load_problem
from seaopt.references import PREVIOUS_DESIGN
from seaopt.robust.robust_tune import corner_variants
from seaopt.tuning.guess import grid_guess
from seaopt.tuning.nlp import TuningNLP
from seaopt.tuning.solve import Tuner

RTOL = 1e-10  # exact method: rounding ~1e-12
ZETAS = [0.05, 0.2, 0.5, 0.8]
OMEGAS = [1.0, 1e3]


def _second(zeta: float, w: float) -> dict[str, float]:
    """Closed forms (roots of the closed-form response where no formula exists) of the unit step."""
    sigma, wd = zeta * w, w * math.sqrt(1.0 - zeta * zeta)
    phi = math.atan2(sigma, wd)
    q = math.exp(-sigma * math.pi / wd)

    def e(t: float) -> float:  # y - 1
        return -(w / wd) * math.exp(-sigma * t) * math.cos(wd * t - phi)

    t0 = (0.5 * math.pi + phi) / wd  # first zero of y - 1
    lobes = math.floor(math.log(50.0) / (-math.log(q)))  # last extremum k pi / w_d with |e| >= 0.02
    settle = brentq(lambda t: abs(e(t)) - 0.02, lobes * math.pi / wd, t0 + lobes * math.pi / wd, xtol=1e-15)
    rise = [brentq(lambda t, lv=lv: 1.0 + e(t) - lv, 0.0, math.pi / wd, xtol=1e-15) for lv in (0.1, 0.9)]
    iae = (2 * zeta + 2 * math.exp(-sigma * t0) / (1 - q)) / w
    return {"overshoot": q, "peak_time": math.pi / wd, "iae": iae, "settle": settle,
            "rise": rise[1] - rise[0]}


@pytest.mark.parametrize("w", OMEGAS)
@pytest.mark.parametrize("zeta", ZETAS)
def test_second_order_closed_forms(zeta, w):
    r = StepResponse([w * w], [1.0, 2 * zeta * w, w * w])
    ref = _second(zeta, w)
    peak, at = r.peak()
    assert_allclose(peak - 1.0, ref["overshoot"], rtol=RTOL)
    assert_allclose(at, ref["peak_time"], rtol=1e-7)  # a maximum: its time is found to sqrt(eps)
    assert_allclose(r.iae(), ref["iae"], rtol=RTOL)
    assert_allclose(r.last_outside(1.0, 0.02), ref["settle"], rtol=RTOL)
    assert_allclose(r.first_crossing(0.9) - r.first_crossing(0.1), ref["rise"], rtol=RTOL)
    assert r.final == 1.0


@pytest.mark.parametrize("tau", [1e-3, 1.0, 30.0])
def test_first_order_closed_forms(tau):
    r = StepResponse([1.0], [tau, 1.0])
    assert_allclose(r.first_crossing(0.9) - r.first_crossing(0.1), tau * math.log(9.0), rtol=RTOL)
    assert_allclose(r.last_outside(1.0, 0.02), tau * math.log(50.0), rtol=RTOL)
    assert_allclose(r.iae(), tau, rtol=RTOL)
    assert r.peak()[0] <= 1.0


@pytest.mark.parametrize("zeta", [1.5, 4.0])
def test_overdamped_second_order(zeta):
    w = 20.0
    r = StepResponse([w * w], [1.0, 2 * zeta * w, w * w])
    assert r.peak()[0] <= 1.0 + 1e-15
    assert_allclose(r.iae(), 2 * zeta / w, rtol=RTOL)  # no sign change: IAE = -H'(0)


@pytest.mark.parametrize("zeta", [0.1, 0.6])
def test_band_pass_peak_and_recovery(zeta):
    w = 300.0
    sigma, wd = zeta * w, w * math.sqrt(1.0 - zeta * zeta)
    r = StepResponse([w * w, 0.0], [1.0, 2 * zeta * w, w * w])

    def y(t: float) -> float:
        return (w * w / wd) * math.exp(-sigma * t) * math.sin(wd * t)

    t_star = math.atan2(wd, sigma) / wd
    assert r.final == 0.0
    assert_allclose(r.peak_abs()[0], w * math.exp(-sigma * t_star), rtol=RTOL)
    band = 0.02 * w
    # extrema at t* + k pi / w_d, where |y| = w e^{-sigma t}: the last one at or above the band
    lobes = math.floor((math.log(50.0) / sigma - t_star) * wd / math.pi)
    a, b = t_star + lobes * math.pi / wd, (lobes + 1) * math.pi / wd
    settle = brentq(lambda t: abs(y(t)) - band, a, b, xtol=1e-15)
    assert_allclose(r.last_outside(0.0, band), settle, rtol=RTOL)


def test_horizon_bounds_the_tail():
    r = StepResponse([1e4], [1.0, 20.0, 1e4])
    bound = float(np.sum(np.abs(r.r) * np.exp(r.poles.real * r.horizon)))
    assert bound <= TAIL and abs(r.at(r.horizon)[0] - 1.0) <= TAIL


def test_unstable_loop_has_no_metric():
    r = StepResponse([1.0], [1.0, -1.0, 1.0])
    assert not r.stable and math.isnan(r.peak()[0]) and math.isnan(r.iae())
    assert math.isnan(Overshoot(5.0).metric(r))


LOADS = [Load(I_l=0.04), Load(I_l=10.0), Load(I_l=0.5, d_l=3.0)]


@pytest.mark.parametrize("name", ["H_ry", "H_dy"])
@pytest.mark.parametrize("load", LOADS, ids=lambda ld: f"I_l={ld.I_l:g},d_l={ld.d_l:g}")
def test_step_polynomials_are_the_map(spec, name, load):  # spec: every loop of conftest.SPECS
    d = PREVIOUS_DESIGN
    num, den = step_polynomials(spec, name, d.Kp, d.Kd, d.wc, load.I_l, load.d_l)
    w = np.geomspace(0.1, 1e5, 60)
    h = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    assert_allclose(h, frequency_response(spec, name, d, w, load), rtol=1e-10)


PAPER = load_problem("problems/paper.toml")
DESIGNS = [PREVIOUS_DESIGN, Design(Kp=10.0, Kd=0.036, wc=600.0), Design(Kp=0.5, Kd=0.01, wc=3.0)]
_BOX = load_problem("problems/paper_uncertain.toml")
#: a corner of a parameter box: its actuator's polynomials lead with an exact 0
VARIANT = dataclasses.replace(_BOX, uncertainty=_BOX.uncertainty.with_variants(
    corner_variants(_BOX.uncertainty.box))).variant_specs()[0]
SPECS = pytest.mark.parametrize("spec", [PAPER.spec(), VARIANT], ids=["nominal", "variant"])


@SPECS
@pytest.mark.parametrize("load", LOADS[::2], ids=lambda ld: f"d_l={ld.d_l:g}")
@pytest.mark.parametrize("name", ["H_ry", "H_dy"])
def test_symbolic_chain_is_the_exact_response(name, load, spec):
    """The CasADi discretisation on the doubling grid and at parametric times, to 1e-10 of the step;
    on a plant variant too, whose ``0 * s^7`` was a division by 0 (every row nan, IPOPT stopped)."""
    Kp, Kd, wc, I_l, t = (ca.SX.sym(s) for s in ("Kp", "Kd", "wc", "I_l", "t"))
    grid = doubling_grid(1.0, 1e5)
    chain = StepChain(spec, name, Kp, Kd, wc, I_l, load.d_l, grid)
    f = ca.Function("f", [Kp, Kd, wc, I_l, t], [chain.y, chain.q, *chain.at(t), chain.final, chain.q_inf])
    for d in DESIGNS:
        r = step_response(spec, name, d, load)
        for at in (3.3e-3, 0.71):
            values = f(d.Kp, d.Kd, d.wc, load.I_l, at)
            y, q, y_at, q_at, final, q_inf = (np.asarray(v).ravel() for v in values)
            exact = np.array([r.at(float(tk)) for tk in grid.times])
            assert_allclose(y, exact[:, 0], rtol=0.0, atol=1e-10)
            assert_allclose(q, exact[:, 2], rtol=0.0, atol=1e-10)
            assert_allclose([y_at[0], q_at[0]], [r.at(at)[0], r.at(at)[2]], rtol=0.0, atol=1e-10)
            assert_allclose([final[0], q_inf[0]], [r.final, r.q_inf], rtol=1e-12, atol=1e-15)


def test_parametric_time_is_differentiable():
    """``at(t)`` through ``floor(t / h0)``: its derivative in ``t`` is the impulse response (rise time)."""
    spec, load, d = PAPER.spec(), Load(I_l=0.04), DESIGNS[1]
    t = ca.SX.sym("t")
    chain = StepChain(spec, "H_ry", d.Kp, d.Kd, d.wc, load.I_l, load.d_l, doubling_grid(1.0, 1e5))
    y = chain.at(t)[0]
    f = ca.Function("f", [t], [y, ca.jacobian(y, t)])
    r = step_response(spec, "H_ry", d, load)
    for at in (1e-4, 2.7e-3, 0.05):
        h0 = chain.grid.h0
        for tt in (at, h0 * round(at / h0)):  # inside a step and on a multiple of h0
            value, slope = (float(v) for v in f(tt))
            assert_allclose([value, slope], r.at(tt)[:2], rtol=1e-9, atol=1e-10)


def test_chain_slope_is_the_impulse_response():
    """``slope(t)``: ``y`` and ``y'`` of the exact response at a parametric time."""
    spec, load, d = PAPER.spec(), Load(I_l=0.04), DESIGNS[1]
    chain = StepChain(spec, "H_ry", d.Kp, d.Kd, d.wc, load.I_l, load.d_l, doubling_grid(1.0, 1e5))
    t = ca.SX.sym("t")
    f = ca.Function("f", [t], list(chain.slope(t)))
    r = step_response(spec, "H_ry", d, load)
    for at in (2.7e-3, 0.05):
        assert_allclose([float(v) for v in f(at)], r.at(at)[:2], rtol=1e-9, atol=1e-10)


def _first_solve(problem, log_t=None):
    """The tuner's first solve of ``problem`` from its gridded guess (``log_t``: the peak time's start)."""
    tuner = Tuner()
    nlp, _ = tuner.nlp(problem)
    x0 = tuner.start(nlp, problem, grid_guess(problem, tuner.kd_of(problem), (10, 10)).starts[0])
    at = nlp.builder.x_index("overshoot_max_pct:log_t")
    if log_t is not None:
        x0[at] = log_t
    return tuner, nlp, x0, at


def test_the_peak_time_ends_on_the_exact_peak():
    """One solve of paper_step: the peak time sits on the exact maximum, its row on the exact overshoot."""
    problem = load_problem("problems/paper_step.toml")
    tuner, nlp, x0, at = _first_solve(problem)
    solved = tuner.solve_checked(nlp, problem, [x0])
    assert len(solved.solves) == 1 and solved.evaluation.feasible
    r = step_response(problem.spec(), "H_ry", solved.evaluation.design, problem.loads[0])
    top, when = r.peak()
    t_p = float(np.exp(solved.raw.x[at][0]))
    # |y' t / y_f| <= STATIONARY (+ IPOPT's 1e-8 bound relaxation) at curvature b = y'' t^2 / y_f
    h = 1e-4 * when
    b = (r.at(when + h)[1] - r.at(when - h)[1]) / (2.0 * h) * when**2 / r.final
    gap = (STATIONARY + 1e-8) / abs(b)  # measured: 7e-8 of a bound of 9e-7
    assert abs(math.log(t_p / when)) <= gap
    assert -RTOL <= (top - r.at(t_p)[0]) / r.final <= gap**2 * abs(b) / 2.0 + RTOL


def test_paper_step_solves_once():
    """The peak time follows the peak inside the solve: no exchange (before it: one, and two before that)."""
    result = Tuner().tune(load_problem("problems/paper_step.toml"))
    assert result.status == "optimal"
    assert result.solver.solves == 1


def test_no_overshoot_at_all_is_met():
    """``overshoot_max_pct = 0``: the tail rows sit at ``e -> 0-``; a shift of RELAX there made every design
    infeasible (500 iterations, then "feasible" from the exact check, in 6 s)."""
    problem = dataclasses.replace(PAPER, requirements=PAPER.requirements.replace(overshoot_max_pct=0.0))
    result = Tuner().tune(problem)
    assert result.status == "optimal", result.message
    r = step_response(problem.spec(), "H_ry", result.design, problem.loads[0])
    assert r.peak()[0] <= r.final  # met exactly: the response never exceeds its final value


def _settling(level):
    step = load_problem("problems/paper_step.toml")
    return dataclasses.replace(step, requirements=step.requirements.replace(settling_time_max_s=level))


@pytest.mark.parametrize("level", [20.0, 1000.0])
def test_a_settling_level_past_the_grid_is_a_loose_goal(level):
    """T_s beyond the symbolic grid's last time (5.2 s here): the follower's t_e >= T_s row is freed, not
    pinned on the follower's own bound (that tuned to a worse 'optimal' w_c = 167 in 7 solves)."""
    loose, result = Tuner().tune(_settling(0.5)), Tuner().tune(_settling(level))
    assert result.status == "optimal", result.message
    assert_allclose([result.design.Kp, result.design.wc], [loose.design.Kp, loose.design.wc], rtol=1e-8)


def test_a_settling_level_of_zero_is_infeasible_without_a_numerical_failure():
    """|y - y_f| <= 2 % from t = 0 cannot hold (y(0) = 0); the t_e >= T_s row must not take log 0."""
    result = Tuner().tune(_settling(0.0))
    assert result.status == "infeasible"
    assert result.solver.return_status != "Invalid_Number_Detected"


def test_a_peak_time_off_the_peak_is_restarted_on_it():
    """Started in the flat tail, the peak time stays there; the exchange restarts it on the exact peak."""
    problem = load_problem("problems/paper_step.toml")
    tuner, nlp, x0, at = _first_solve(problem, log_t=math.log(2.0))
    solved = tuner.solve_checked(nlp, problem, [x0])
    first, last = solved.solves[0], solved.solves[-1]
    design = Design(Kp=first.Kp, Kd=first.Kd, wc=first.wc)
    when = step_response(problem.spec(), "H_ry", design, problem.loads[0]).peak()[1]
    assert abs(math.log(float(np.exp(first.x[at][0])) / when)) > 0.5  # the first solve missed the peak
    assert len(solved.solves) == 2 and solved.evaluation.feasible
    assert_allclose(solved.samples["overshoot_max_pct:t"], [[when]], rtol=1e-12)
    assert last.return_status == "Solve_Succeeded"
    best = tuner.solve_checked(nlp, problem, [_first_solve(problem)[2]]).evaluation.design
    assert_allclose([last.Kp, last.wc], [best.Kp, best.wc], rtol=1e-8)  # IPOPT's tolerance, two paths


def test_the_settling_follower_ends_on_the_worst_excursion_after_the_level():
    """The settling time binds at I_l = 1.5874: one solve, the follower on the exact extremum of ``e``."""
    load = Load(I_l=1.5874)
    problem = dataclasses.replace(PAPER, loads=(load,),
                                  objective=dataclasses.replace(PAPER.objective, design_load=load),
                                  requirements=PAPER.requirements.replace(settling_time_max_s=0.02))
    tuner = Tuner()
    nlp, _ = tuner.nlp(problem)
    x0 = tuner.start(nlp, problem, grid_guess(problem, tuner.kd_of(problem)).starts[0])
    solved = tuner.solve_checked(nlp, problem, [x0])
    assert len(solved.solves) == 1 and solved.evaluation.feasible  # three exchanges before the follower
    r = step_response(problem.spec(), "H_ry", solved.evaluation.design, load)
    after = np.flatnonzero(r.t >= 0.02)
    worst = after[np.argmax(np.abs(r.y[after] / r.final - 1.0))]
    assert 0 < worst < r.t.size - 1  # an interior extremum of e, at the band's edge: the goal binds there
    assert_allclose(abs(r.y[worst] / r.final - 1.0), 0.02, rtol=1e-6)
    t_e = float(np.exp(solved.raw.x[nlp.builder.x_index("settling_time_max_s:log_t")][0]))
    # |e' t| <= (STATIONARY + IPOPT's 1e-8 relaxation) BAND at curvature b = e'' t^2, as for the peak
    when = float(r.t[worst])
    h = 1e-4 * when
    b = (r.at(when + h)[1] - r.at(when - h)[1]) / (2.0 * h) * when**2 / r.final
    assert abs(math.log(t_e / when)) <= (STATIONARY + 1e-8) * 0.02 / abs(b)  # 1.2e-9; measured 1.5e-11


@pytest.mark.parametrize(("after", "expected"), [(0.0, 1.0), (1.5, 3.0), (3.5, 10.0)])
def test_lively_maximum_skips_earlier_maxima_and_the_tail(after, expected):
    """Maxima at t = 1 (0.5) and 3 (0.3), a 1e-9 ripple at 7 (the tail): the highest one after ``after``."""
    t = np.linspace(0.0, 10.0, 10001)
    v = 0.5 * np.exp(-(t - 1.0) ** 2 * 8) + 0.3 * np.exp(-(t - 3.0) ** 2 * 8) + 1e-9 * np.exp(-(t - 7.0) ** 2)
    assert lively_maximum(t, v, after) == pytest.approx(expected, abs=1e-3)


@pytest.mark.parametrize(("load", "design", "expected"), [
    # an underdamped loop: its overshoot peak
    (Load(I_l=0.04), Design(Kp=4.62340354059874, Kd=0.023769370245264695, wc=452.3410830919885), "global"),
    # a DOB near off: the first peak stays 3 % below y_f; the later maxima are 1e-10 ripples of the tail
    (Load(I_l=10.0, d_l=0.5), Design(Kp=0.0, Kd=0.01575051502883764, wc=1.5), "first"),
    # a monotone response: no interior maximum, the horizon
    (Load(I_l=0.04), Design(Kp=2.2222222222222223, Kd=0.019966407513082284, wc=168.0), "horizon"),
])
def test_a_peak_time_starts_on_the_maximum_that_can_grow(load, design, expected):
    r = step_response(PAPER.spec(), "H_ry", design, load)
    y = r.y
    interior = np.flatnonzero((y[1:-1] > y[:-2]) & (y[1:-1] >= y[2:])) + 1
    want = {"global": r.peak()[1], "first": r.t[interior[0]] if interior.size else math.nan,
            "horizon": r.t[-1]}[expected]
    if expected == "first":
        assert r.t[interior].size > 1 and np.max(y[interior[1:]]) > y[interior[0]]  # not the highest
    if expected == "horizon":
        assert not interior.size
    assert Overshoot(1.0).peak_start(r) == want


@SPECS
def test_batch_step_is_the_exact_response(spec):
    """Every design, a plant variant's too (its leading 0 made numpy's eigvals raise: a traceback)."""
    load = Load(I_l=0.04)
    t = np.array([1e-3, 5e-3, 2e-2, 0.3])
    y, final = batch_step(spec, "H_ry", np.array([d.Kp for d in DESIGNS]), np.array([d.Kd for d in DESIGNS]),
                          np.array([d.wc for d in DESIGNS]), load, t)
    for row, f, d in zip(y, final, DESIGNS, strict=True):
        r = step_response(spec, "H_ry", d, load)
        assert_allclose(row, [r.at(float(tk))[0] for tk in t], atol=1e-8)
        assert_allclose(f, r.final, rtol=1e-12)


@pytest.mark.parametrize("zeta", [0.1, 0.5])
def test_python_control_route_meets_its_tolerance(zeta):
    w = 800.0
    sys = ct.ss(ct.tf([w * w], [1.0, 2 * zeta * w, w * w]))
    sys = ct.ss(sys.A, sys.B, sys.C, sys.D, inputs="r", outputs="y")
    c, ref = ControlStep(sys, "y", "r", 1.0), _second(zeta, w)
    assert_allclose(c.peak()[0] - 1.0, ref["overshoot"], rtol=1e-6, atol=1e-7)
    assert_allclose(c.last_outside(1.0, 0.02), ref["settle"], rtol=1e-6)
    assert_allclose(c.iae(), ref["iae"], rtol=1e-6)
    assert_allclose(c.first_crossing(0.9) - c.first_crossing(0.1), ref["rise"], rtol=1e-6)


def test_iae_needs_viscous_loads_and_step_goals_no_delay():
    with pytest.raises(ValidationError, match="loads.d_l"):
        IAE(0.01).validate((Load(I_l=0.04),))
    IAE(0.01).validate((Load(I_l=0.04, d_l=0.5),))
    from seaopt.goals.context import Scenario
    from seaopt.loop.metrics import scenario_metrics
    from seaopt.loop.responses import LoopSpec

    spec = PAPER.spec()
    delayed = LoopSpec(spec.actuator, spec.nominal, spec.filt, 1e-4)
    load = Load(I_l=0.04)
    s = Scenario(delayed, PREVIOUS_DESIGN, load, scenario_metrics(delayed, PREVIOUS_DESIGN, load))
    assert math.isnan(Overshoot(5.0).exact(s))

    problem = dataclasses.replace(PAPER, loop_delay_s=1e-4,
                                  requirements=PAPER.requirements.replace(overshoot_max_pct=5.0))
    with pytest.raises(ValidationError, match="loop_delay_s"):
        TuningNLP(problem, "rule", Tuner().fit(problem))


SLOW_TAIL = Design(Kp=0.0, Kd=0.0, wc=1e-3)  # swings to ~1.7e4 y_f, then crosses the band on a 1000 s tail


@pytest.mark.parametrize("design", [SLOW_TAIL, PREVIOUS_DESIGN, Design(Kp=1.0, Kd=0.01, wc=10.0)],
                         ids=["slow tail", "previous", "slow DOB"])
@pytest.mark.parametrize("key", ["settling_time_max_s", "disturbance_recovery_max_s"])
def test_a_last_exit_agrees_within_what_the_route_resolves(design, key):
    """python-control's last exit moves by its y error over the slope there: on the slow tail the two
    routes were 3.3 ms apart at T_s = 2766 s, against a fixed 1e-6 of T_s (a false disagreement).
    On ordinary responses the tolerance stays within 1e-5 of T_s."""
    problem = dataclasses.replace(load_problem("problems/paper_step.toml"),
                                  requirements=PAPER.requirements.replace(**{key: 0.035}))
    check = evaluate(problem, design).check
    (c,) = [c for c in check.comparisons if c.metric == key]
    assert c.agrees, c
    if design != SLOW_TAIL:
        assert c.tolerance <= 1e-5 * max(c.seaopt, 1e-3)
