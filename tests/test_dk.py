"""D-K iteration: D-scale fit, scaled plant, verified K step, a textbook D-K example.

Textbook reference (Skogestad and Postlethwaite, "Multivariable Feedback Control", 2nd ed., 2005,
section 8.12.4, Table 8.2, p. 325): mu-synthesis of the distillation column
``G = 1/(75 s + 1) [[87.8, -86.4], [108.2, -109.6]]`` with input uncertainty ``W_I = (s + 0.2)/(0.5 s + 1)``
and performance weight ``W_P = 0.5 (10 s + 1)/(10 s + 1e-5)`` (``M = 2``, ``omega_B = 0.05``; dkpy's
transcription puts the almost-integrator at 1e-6 rad/s) (blocks: two complex scalars and a 2x2
performance block). Published: peak mu 1.1818 after the first (unscaled) H-infinity step, 1.0238 after
the second, 1.0189 after the third, with 4th-order D-scales (controller order 22). The generalised plant
is realised here from the book's block diagram (as in ``dkpy.example_skogestad2006_p325``); dkpy's
D-K example with the same settings reports mu = 1.0133 (dkpy docs, ``doc/examples.rst``) and gave 1.0360
when run here (dkpy 0.1.9, LMI mu bound, SLICOT D fit), an independent implementation.
"""

from __future__ import annotations

import time

import control as ct
import numpy as np
import pytest

from seaopt.errors import ValidationError
from seaopt.loop.systems import state_space_response
from seaopt.report.dk import dk_result_markdown
from seaopt.robust.dk import dk_iteration, hinf_bisection
from seaopt.robust.dk_scaling import fit_scaling, scaled_plant
from seaopt.robust.mu import mu_bounds
from seaopt.robust.norms import verified_norm

PUBLISHED_FIRST = 1.1818  # Skogestad & Postlethwaite Table 8.2, iteration 1 (D = I)
PUBLISHED_FINAL = 1.0189  # Table 8.2, iteration 3


def _distillation() -> ct.StateSpace:
    """SP05 Table 8.1 generalised plant: inputs ``[w_I (2), w_P (2), u (2)]``, outputs ``[z_I, z_P, v]``."""
    G0 = np.array([[87.8, -86.4], [108.2, -109.6]])
    lag = ct.tf([1.0], [75.0, 1.0])
    G = ct.ss(ct.append(lag, lag)) * ct.ss([], [], [], G0)
    Wi = ct.ss(ct.append(ct.tf([1.0, 0.2], [0.5, 1.0]), ct.tf([1.0, 0.2], [0.5, 1.0])))
    Wp = ct.ss(0.5 * ct.append(ct.tf([10.0, 1.0], [10.0, 1e-5]), ct.tf([10.0, 1.0], [10.0, 1e-5])))
    # z_I = W_I u, e = G (u + w_I) + w_P, z_P = W_P e, v = -e
    Gs = ct.ss(G.A, np.hstack([G.B, np.zeros((G.nstates, 2)), G.B]), G.C, np.hstack([G.D, np.eye(2), G.D]))
    Wi_u = ct.ss(Wi.A, np.hstack([np.zeros((Wi.nstates, 4)), Wi.B]), Wi.C,
                 np.hstack([np.zeros((2, 4)), Wi.D]))
    stack = ct.append(Wi_u, ct.series(Gs, Wp), ct.ss([], [], [], -np.eye(2)) * Gs)
    feed = np.vstack([np.eye(6), np.eye(6), np.eye(6)])  # all three blocks see the same 6 inputs
    # G appears twice in the stack: minreal removes the copy (6 states: G, W_I, W_P)
    return ct.minreal(ct.ss(stack.A, stack.B @ feed, stack.C, stack.D @ feed), verbose=False)


@pytest.fixture(scope="module")
def distillation_run():
    """Three D-K steps with 4th-order scalings on the book's grid (0.001 ... 1000 rad/s, 61 points),
    and the progress lines it sent, each with the time it arrived [s]."""
    lines: list[tuple[float, str]] = []
    res = dk_iteration(_distillation(), [(1, 1), (1, 1), (2, 2)], 2, 2, np.logspace(-3, 3, 61),
                       fit_order=4, max_iter=3, tol=0.0,
                       progress=lambda line: lines.append((time.perf_counter(), line)))
    return res, lines, time.perf_counter()


@pytest.fixture(scope="module")
def distillation_dk(distillation_run):
    return distillation_run[0]


def test_distillation_plant_matches_its_block_diagram():
    """Our realisation of Table 8.1 has the hand-derived channels."""
    P = _distillation()
    w = np.logspace(-3, 3, 13)
    H = state_space_response(P, 1j * w)
    # spot values computed by hand from the block diagram: v = -(G (u + w_I) + w_P), z_I = W_I u
    s = 1j * w
    g = 1.0 / (75.0 * s + 1.0)
    np.testing.assert_allclose(H[:, 4, 4], -87.8 * g, rtol=1e-10)
    np.testing.assert_allclose(H[:, 0, 4], (s + 0.2) / (0.5 * s + 1.0), rtol=1e-10)
    np.testing.assert_allclose(H[:, 2, 2], 0.5 * (10 * s + 1) / (10 * s + 1e-5), rtol=1e-10)


def test_distillation_dk_reaches_the_published_peak(distillation_dk):
    """First step within 0.5 % of the book's 1.1818; the final peak within 0.03 of its 1.0189.

    0.03 because the D-scale fits differ (the book's Matlab ``fitmag`` vs a log-magnitude least-squares
    fit here; dkpy's SLICOT fit ends at 1.036): the final peak depends on the fits, the first does not.
    Three iterations suffice: the book stops after three. The D steps do not reproduce to rounding
    either (which suboptimal controller the gamma bisection accepts, and the fit of its scalings, move
    with BLAS rounding): the third step gave 1.0297 with OpenBLAS's Haswell kernels and 1.0353 with
    OPENBLAS_CORETYPE=Sandybridge, where the second step's 1.0346 (equal in both) is kept as the best.
    """
    peaks = [it.mu_peak for it in distillation_dk.iterations]
    np.testing.assert_allclose(peaks[0], PUBLISHED_FIRST, rtol=5e-3)
    np.testing.assert_allclose(distillation_dk.mu_peak, PUBLISHED_FINAL, atol=0.03)
    assert peaks[-1] < peaks[0] - 0.1  # the D steps pay off
    assert [it.controller_order for it in distillation_dk.iterations] == [6, 22, 22]  # 6 + 2 * 2 * 4


def test_progress_reports_each_iteration_as_it_ends(distillation_run):
    """A line as each iteration starts and one with its gamma, mu peak and time as it ends, sent live:
    the first iteration's end line arrives at least the later iterations' time before the return."""
    res, lines, returned = distillation_run
    text = [line for _, line in lines]
    expected = []
    for k, it in enumerate(res.iterations):
        expected += [f"D-K iteration {k + 1}/3: K step (SB10AD) and D step ...",
                     f"D-K iteration {k + 1}/3: gamma {it.gamma:.4g}, mu peak {it.mu_peak:.4g}, "
                     f"{it.elapsed_s:.1f} s"]
    expected.append(f"D-K stopped: {res.stop_reason}; kept the controller of mu peak {res.mu_peak:.4g}")
    assert text == expected
    first_end = lines[1][0]
    assert returned - first_end >= 0.9 * sum(it.elapsed_s for it in res.iterations[1:])


def test_upper_bound_never_below_lower_bound(distillation_dk):
    """Every iteration: lower <= upper pointwise, and the lower bound is a genuine rho(M Delta) here
    (three complex full blocks: the bounds coincide to rounding, Doyle 1982)."""
    for bound in distillation_dk.mu:
        assert np.all(bound.lower <= bound.upper * (1 + 1e-12))
        np.testing.assert_allclose(bound.lower, bound.upper, rtol=1e-3)


def test_returned_controller_is_stabilising_and_its_mu_recomputes(distillation_dk):
    cl = distillation_dk.closed_loop
    assert np.max(np.linalg.eigvals(cl.A).real) < 0.0
    again = mu_bounds(state_space_response(cl, 1j * distillation_dk.omega), [(1, 1), (1, 1), (2, 2)])
    np.testing.assert_allclose(again.peak, distillation_dk.mu_peak, rtol=1e-9)
    table = distillation_dk.table()
    assert len(table) == 3 and set(table[0]) >= {"gamma", "mu_peak", "fit_order", "controller_order"}
    assert "| 2 " in dk_result_markdown(distillation_dk)
    assert distillation_dk.to_dict()["controller_order"] == 22


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_fit_scaling_recovers_a_stable_minimum_phase_function(order):
    """Data from a known stable min-phase function of the same order is fitted to 1e-4 in log magnitude."""
    w = np.logspace(-2, 2, 121)
    s = 1j * w
    true = 2.0 * np.ones_like(s)
    zeros, poles = [0.05, 0.8, 3.0, 20.0][:order], [0.2, 0.1, 10.0, 40.0][:order]
    for z, p in zip(zeros, poles, strict=True):
        true = true * (s + z) / (s + p)
    fit = fit_scaling(w, np.abs(true), order)
    np.testing.assert_allclose(np.log(np.abs(state_space_response(fit, s)[:, 0, 0])), np.log(np.abs(true)),
                               atol=1e-4)
    assert np.all(np.linalg.eigvals(fit.A).real < 0)
    assert np.all(np.linalg.eigvals(fit.A - fit.B @ np.linalg.solve(fit.D, fit.C)).real < 0)


@pytest.mark.parametrize(("order", "d"), [(13, np.ones(5)), (-1, np.ones(5)), (2, -np.ones(5)),
                                          (2, np.full(5, np.nan)), (2, np.ones(4))])
def test_fit_scaling_validation(order, d):
    with pytest.raises(ValidationError):
        fit_scaling(np.logspace(0, 1, 5), d, order)


def test_scaled_plant_scales_each_block():
    """``diag(d, I) P diag(1/d, I)``: row z_1 gains ``d``, column w_1 loses it, the rest stays."""
    P = ct.ss([], [], [], np.arange(1.0, 17.0).reshape(4, 4))  # blocks (1,1), (1,1); nmeas = ncon = 2
    d = ct.ss(ct.tf([1.0, 3.0], [1.0, 1.0]))
    Ps = scaled_plant(P, [d], [(1, 1), (1, 1)], 2, 2)
    s = 2j
    dv = (s + 3) / (s + 1)
    ratio = state_space_response(Ps, np.array([s]))[0] / P.D
    expect = np.ones((4, 4), dtype=complex)
    expect[0, 1:] = dv
    expect[1:, 0] = 1 / dv
    expect[0, 0] = 1.0
    np.testing.assert_allclose(ratio, expect, rtol=1e-12)


def test_hinf_bisection_verifies_its_norm():
    """The K step's gamma is the verified norm of its own stable closed loop (first-order example)."""
    # P: z = [x; u], y = x + w, x' = -x + w + u (a classic mixed-sensitivity shape)
    P = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]], [[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    k = hinf_bisection(P, 1, 1, rtol=1e-4)
    assert np.max(np.linalg.eigvals(k.closed_loop.A).real) < 0
    np.testing.assert_allclose(k.gamma, verified_norm(P.lft(k.controller)), rtol=1e-9)
    assert k.gamma <= verified_norm(P.lft(ct.ss([], [], [], [[0.0]]))) + 1e-9  # no worse than K = 0


def test_dk_iteration_rejects_inconsistent_sizes():
    with pytest.raises(ValidationError, match="outputs"):
        dk_iteration(_distillation(), [(1, 1), (2, 2)], 2, 2, np.logspace(-1, 1, 5))
    with pytest.raises(ValidationError, match="max_iter"):
        dk_iteration(_distillation(), [(1, 1), (1, 1), (2, 2)], 2, 2, np.logspace(-1, 1, 5), max_iter=0)


def test_balanced_truncation_is_recorded_with_its_mu(capsys):
    """One K step on the distillation plant (6 states), truncated to 4: order and mu recorded; the mu of
    the reduced loop is recomputed here from its own closed loop. Without ``progress`` it prints nothing."""
    P, w = _distillation(), np.logspace(-3, 3, 61)
    res = dk_iteration(P, [(1, 1), (1, 1), (2, 2)], 2, 2, w, max_iter=1, reduce_to=4)
    assert capsys.readouterr() == ("", "")
    assert res.reduced_controller is not None and res.reduced_mu is not None
    assert res.reduced_controller.nstates == 4 and res.to_dict()["reduced_order"] == 4
    reduced_loop = P.lft(res.reduced_controller, 2, 2)
    again = mu_bounds(state_space_response(reduced_loop, 1j * w), [(1, 1), (1, 1), (2, 2)])
    np.testing.assert_allclose(res.reduced_mu.upper, again.upper, rtol=1e-9)
    assert "Balanced truncation to 4 states" in dk_result_markdown(res)
