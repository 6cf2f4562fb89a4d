"""The previous H-infinity DOB design (docs/formulation.md section 6) and the full-order synthesis."""

import functools
import math

import casadi
import control as ct
import numpy as np
import pytest

from seaopt.errors import SeaoptError, ValidationError
from seaopt.loop.controller import BUTTERWORTH2
from seaopt.robust.hinf import hinf_dob_design
from seaopt.robust.hinf_control import mixed_sensitivity_systems
from seaopt.robust.hinf_nlp import branch_function
from seaopt.robust.hinf_synthesis import SynthesisPlant, fixed_structure_cost, full_order_synthesis
from seaopt.robust.mixed_sensitivity import (
    REPORT_WEIGHTS,
    MixedSensitivityWeights,
    branch_responses,
    mixed_sensitivity_peak,
)

# docs/formulation.md section 6 (the report's previous H-infinity design): w_c = 105.40 rad/s, peak ~0.857
REF_WC = 105.40
REF_PEAK = 0.857
# the report prints w_c = 105.4: agree to 0.1 %; it prints the peak to three decimals: half a unit of 1e-3
WC_RTOL = 1e-3
PEAK_ATOL = 5e-4


def test_ipopt_is_available():
    assert casadi.has_nlpsol("ipopt")  # so the route-(a) tests cannot skip silently


@pytest.fixture(scope="module")
def design():
    return hinf_dob_design()


@pytest.fixture(scope="module")
def full():
    return full_order_synthesis()


@functools.cache
def _brute_force(reading):
    """Independent of seaopt: plain numpy on 40001 log points, bounded Brent search over w_c."""
    from scipy.optimize import minimize_scalar

    w = np.logspace(-1, 5, 40001)
    s = 1j * w
    ws, zeta = 2 * math.pi * 15, 1 / math.sqrt(2)
    WT = 47.37 * s**2 / ((s + 1885) * (s + 251.3))
    WS = ws**2 / (s**2 + 2 * zeta * ws * s + ws**2)

    def cost(wc):
        Q = wc**2 / (s**2 + math.sqrt(2) * wc * s + wc**2)
        a, b = np.abs(WT * Q), np.abs(WS * (1 - Q))
        return np.max(np.maximum(a, b) if reading == "max" else np.hypot(a, b))

    res = minimize_scalar(cost, bounds=(10, 1000), method="bounded", options={"xatol": 1e-8})
    return res.x, res.fun


def test_norm_reading_diag_reproduces_reference_and_column_does_not():
    wc, peak = _brute_force("max")
    assert wc == pytest.approx(REF_WC, rel=WC_RTOL)
    assert peak == pytest.approx(REF_PEAK, abs=PEAK_ATOL)
    wc_col, peak_col = _brute_force("column")
    assert abs(wc_col / REF_WC - 1) > 0.04  # 100.13 rad/s
    assert peak_col == pytest.approx(1.0503, abs=1e-3)


def test_baseline_reproduces_reference(design):
    assert design.reading == "max"
    assert design.wc == pytest.approx(REF_WC, rel=WC_RTOL)
    assert design.peak == pytest.approx(REF_PEAK, abs=PEAK_ATOL)
    # this module's own, tighter values (brute force above: 40001 points, so ~1e-6 of grid error)
    wc_bf, peak_bf = _brute_force("max")
    assert design.wc == pytest.approx(wc_bf, rel=1e-5)
    assert design.peak == pytest.approx(peak_bf, rel=1e-6)


def test_routes_agree(design):
    # measured 2e-9: the python-control norm (Hamiltonian bisection) is accurate to ~1e-9 relative,
    # and at the minimax kink a peak error moves the minimiser by the same relative amount
    assert design.wc_rdiff <= 1e-6
    assert design.peak_rdiff <= 1e-6
    assert design.ipopt_outcome == "solved"
    assert design.success


def test_optimum_balances_the_two_branches(design):
    peak_t, peak_s = design.branch_peaks
    assert peak_t == pytest.approx(peak_s, rel=1e-8)
    assert design.omega_peaks == pytest.approx((162.33, 81.13), rel=1e-4)


def test_refinement_resolves_the_peak_and_does_not_increase_it(design):
    first, last = design.history[0], design.history[-1]
    assert 1 <= design.refinements <= 5 and design.converged
    assert last.peak <= first.peak + 1e-12
    # the sampled maximum is a lower bound of the exact peak, but gamma is IPOPT's variable: at tol 1e-12
    # the barrier keeps gamma^2 above the active samples by ~tol / multiplier (measured 2e-13 relative in
    # the last solve, varying with the iterates), so allow hinf_dob_design's refine_rtol of 1e-10
    for step in design.history:
        assert step.gamma <= step.peak * (1 + 1e-10)
    assert last.peak == pytest.approx(last.gamma, rel=1e-10)
    assert design.wc_change < 1e-8
    assert last.n_grid > first.n_grid


def test_column_reading_route():
    res = hinf_dob_design(reading="column", max_refinements=2)
    # 100.1304 rad/s, 1.0502862: bounded Brent search of mixed_sensitivity_peak(reading="column") at
    # 400 points per decade, run once while writing this test. The column minimum is smooth, not a kink:
    # refinement converges only linearly, so two re-solves leave route (a) 2e-3 off (99.93 rad/s)
    assert res.wc == pytest.approx(100.1304, rel=5e-3)
    # route (b) minimises python-control's Hamiltonian-bisection norm (tol=1e-12, but its imaginary-axis
    # test is isclose(re, 0) with atol 1e-8 on LAPACK eigenvalues: ~1e-8 relative at worst); near a
    # smooth minimum a value error eps moves the argmin by O(sqrt(eps)), so its location is known to
    # about 1e-3 (two machines gave 100.1304 and 100.1305), its value to the norm's own accuracy
    assert res.control_wc == pytest.approx(100.1304, rel=2e-3)
    # res.peak is route (a)'s exact peak at its wc, 2e-3 off the smooth minimum: above it by curvature x
    # (2e-3)^2, measured 5.1e-6 (an offset of the grid sequence, not noise: IPOPT's wc moves it < 1e-8)
    assert res.peak == pytest.approx(1.0502862, rel=1e-5)
    assert res.refinements == 2 and not res.converged and not res.success


@pytest.mark.parametrize("wc", [50.0, 105.4, 300.0])
def test_peak_matches_python_control_norm(wc):
    a, b = mixed_sensitivity_systems(wc, BUTTERWORTH2, omega_scale=100.0)
    diag = ct.norm(ct.append(a, b), "inf", method="scipy", tol=1e-12)
    assert mixed_sensitivity_peak(wc)[0] == pytest.approx(diag, rel=1e-7)
    # column: python-control's scipy norm needs a square system; pad the 2x1 column with a zero input
    col = ct.series(ct.ss([], [], [], [[1.0], [1.0]]), ct.append(a, b))
    padded = ct.ss(col.A, np.hstack([col.B, np.zeros_like(col.B)]), col.C,
                   np.hstack([col.D, np.zeros_like(col.D)]))
    column = ct.norm(padded, "inf", method="scipy", tol=1e-12)
    assert mixed_sensitivity_peak(wc, reading="column")[0] == pytest.approx(column, rel=1e-7)


def test_systems_match_closed_form():
    w = np.logspace(0, 4, 7)
    for scale in (1.0, 100.0):
        a, b = mixed_sensitivity_systems(105.4, BUTTERWORTH2, omega_scale=scale)
        wtq, wss = branch_responses(105.4, BUTTERWORTH2, w)
        # physical-frequency realisations (scale 1) are badly scaled: 7e-10 at 1 rad/s, where |W_T Q| ~ 1e-4
        np.testing.assert_allclose(a(1j * w / scale).ravel(), wtq, rtol=1e-8)
        np.testing.assert_allclose(b(1j * w / scale).ravel(), wss, rtol=1e-8)


def test_casadi_branches_match_numpy_and_finite_differences():
    fn = branch_function(BUTTERWORTH2, REPORT_WEIGHTS)
    w = np.array([30.0, 81.1, 162.3, 900.0])
    lwc = math.log(105.4)
    a2, b2 = (np.asarray(v).ravel() for v in fn.map(w.size)(casadi.DM(w).T, lwc))
    wtq, wss = branch_responses(105.4, BUTTERWORTH2, w)
    np.testing.assert_allclose(a2, np.abs(wtq) ** 2, rtol=1e-12)
    np.testing.assert_allclose(b2, np.abs(wss) ** 2, rtol=1e-12)
    x = casadi.SX.sym("x")
    jac = casadi.Function("j", [x], [casadi.jacobian(casadi.vertcat(*fn(162.3, x)), x)])
    h = 1e-6
    fd = (np.asarray(casadi.vertcat(*fn(162.3, lwc + h))) - np.asarray(casadi.vertcat(*fn(162.3, lwc - h))))
    np.testing.assert_allclose(np.asarray(jac(lwc)), fd / (2 * h), rtol=1e-6)


def test_full_order_gamma_bounded_by_fixed_structure(design, full):
    # the Butterworth Q is one achievable T of the synthesis loop, so the optimum is at most its cost
    assert full.gamma <= fixed_structure_cost(design.wc)
    assert full.gamma <= fixed_structure_cost(100.1304)  # the column-reading optimum of the fixed structure
    # not a theorem (different per-frequency norm, no Q(0) = 1), but measured: 0.6257 < 0.8567
    assert full.gamma < design.peak
    assert full.gamma == pytest.approx(0.6257, abs=1e-3)


def test_full_order_bracket_and_orders(full):
    assert full.gamma_lower < full.gamma_synthesis
    assert full.gamma_synthesis - full.gamma_lower <= 1e-4 * full.gamma_synthesis
    assert full.gamma <= full.gamma_synthesis * (1 + 1e-4)
    assert full.controller_order == 6  # states of the generalised plant: G, W_S, W_T have two each
    assert full.q_order <= full.controller_order + 2
    assert full.q_relative_degree >= 2  # Q P_n^-1 proper
    # the relaxation shows: the optimal T is not a DOB filter, Q(0) = 0.37 instead of 1
    assert abs(full.q_dc_gain - 1) > 0.5


def test_full_order_closed_loop_rebuilt_from_controller(full):
    """Rebuild [W_S S; W_2 K S; W_T T] from K and G (physical frequency) and compare with gamma."""
    p = full.plant
    w = np.logspace(-2, 6, 8001)
    s = 1j * w
    G = p.omega_g**2 / ((s + p.eps) * (s + p.omega_g))
    K = full.controller(s).ravel()
    S = 1 / (1 + G * K)
    WT = 47.37 * s**2 / ((s + 1885) * (s + 251.3))
    WS = (2 * math.pi * 15) ** 2 / (s**2 + math.sqrt(2) * 2 * math.pi * 15 * s + (2 * math.pi * 15) ** 2)
    cost = np.sqrt(np.abs(WS * S) ** 2 + np.abs(p.w2 * K * S) ** 2 + np.abs(WT * G * K * S) ** 2)
    assert np.max(cost) == pytest.approx(full.gamma, rel=1e-3)
    # K has a zero at -eps cancelling G's almost integrator; evaluating K near it loses digits
    # (3.6e-5 relative at 0.01 rad/s), so compare Q = G K S pointwise from 1 rad/s up. At 1 rad/s that
    # loss is still 1e-7: it scales with the conditioning of SB10AD's realisation of K (LAPACK Riccati
    # solutions, BLAS-dependent): measured 0.9e-7 ... 3.6e-7 with three OPENBLAS_CORETYPE kernel sets
    high = w >= 1.0
    np.testing.assert_allclose(full.q(s[high]).ravel(), (G * K * S)[high], rtol=1e-5, atol=1e-12)


def test_mixsyn_answer_is_recorded_not_trusted(full):
    # control.mixsyn (SB10AD, job=3, from gamma = 1e100) is not asserted on: on this plant it reported
    # 0.625618 here with an unstable closed loop, and 0.025618 (closed-loop norm 59.7) for the same
    # generalised plant perturbed by 2e-16 in one entry. Only the bookkeeping is tested.
    assert full.mixsyn_norm >= 0.0 or math.isnan(full.mixsyn_norm)
    expected = abs(full.mixsyn_norm / full.mixsyn_gamma - 1) <= 1e-3 and full.mixsyn_gamma >= full.gamma_lower
    assert full.mixsyn_consistent == expected


def test_full_order_fails_loudly():
    with pytest.raises(SeaoptError, match="gamma_max"):
        full_order_synthesis(gamma_max=0.5, run_mixsyn=False)  # below the optimum 0.6256


def test_ipopt_failure_raises():
    with pytest.raises(SeaoptError, match="IPOPT stopped with Maximum_Iterations_Exceeded"):
        hinf_dob_design(ipopt_options={"ipopt.max_iter": 1})


@pytest.mark.parametrize("make", [
    lambda: SynthesisPlant(w2=0.0),
    lambda: SynthesisPlant(eps=0.0),
    lambda: MixedSensitivityWeights(wt_gain=-1.0),
    lambda: hinf_dob_design(reading="frobenius"),
    lambda: hinf_dob_design(wc_bounds=(1000.0, 10.0)),
    lambda: mixed_sensitivity_peak(-1.0),
])
def test_bad_arguments(make):
    with pytest.raises(ValidationError):
        make()
