"""Damping rule K_d(K_p) and its Chebyshev fit (formulation.md section 5)."""

from __future__ import annotations

import dataclasses
import math

import casadi
import numpy as np
import pytest
from numpy.testing import assert_allclose

from seaopt.errors import SeaoptError, ValidationError
from seaopt.loop.damping import DampingFit, fit_damping_rule, kd_for_damping, least_damping
from seaopt.loop.model import TABLE1, SEAParams, alphas, lumped_actuator

ZETA = 0.875  # report's damping ratio
DAMPED = dataclasses.replace(TABLE1, d_gl=5.0)


def _closed_loop_poly(p: SEAParams, Kp: float, Kd: float) -> np.ndarray:
    """a(s) + (k_b + d_gl s) alpha5(s) (K_p + K_d s), built here from the alphas with numpy."""
    al = alphas(p)
    loop = np.polymul(np.polymul([p.d_gl, p.k_b], list(al.alpha5)), [Kd, Kp])
    return np.polyadd(al.a, loop)


def _least_damping(p: SEAParams, Kp: float, Kd: float) -> float:
    """Independent: least damping ratio over the complex pairs, via numpy.roots (1 if none)."""
    roots = np.roots(_closed_loop_poly(p, Kp, Kd))
    pairs = roots[np.abs(roots.imag) > 1e-9 * np.abs(roots)]
    return float(np.min(-pairs.real / np.abs(pairs))) if pairs.size else 1.0


@pytest.fixture(scope="module")
def table1_act():
    return lumped_actuator(TABLE1)


@pytest.fixture(scope="module")
def fit(table1_act):
    return fit_damping_rule(table1_act)  # default: degree 8 over K_p in [0, 20] (report Fig. 5)


def test_reference_kd_at_kp3(table1_act):
    # formulation.md section 5: K_d(3) = 0.0197 (report: 0.019)
    assert_allclose(kd_for_damping(table1_act, 3.0), 0.0197, rtol=1e-3, atol=0.0)


@pytest.mark.parametrize("p", [TABLE1, DAMPED], ids=["table1", "damped"])
@pytest.mark.parametrize("Kp", [0.0, 1.0, 2.5, 3.0, 10.25, 20.0])
def test_kd_gives_target_damping(p, Kp):
    # independent root-finding in this test (numpy.roots on the hand-built characteristic polynomial)
    kd = kd_for_damping(lumped_actuator(p), Kp)
    assert kd > 0.0
    roots = np.roots(_closed_loop_poly(p, Kp, kd))
    assert np.all(roots.real < 0.0)
    assert_allclose(_least_damping(p, Kp, kd), ZETA, rtol=0.0, atol=1e-8)


@pytest.mark.parametrize("Kp", [0.0, 1.0, 1.5, 2.0, 2.5, 3.0, 10.25, 20.0])
def test_kd_is_smallest_on_branch(table1_act, Kp):
    # no smaller K_d on a fine scan reaches the target (independent roots in this test)
    kd = kd_for_damping(table1_act, Kp)
    scan = np.linspace(0.0, kd, 801)[:-1]
    assert max(_least_damping(TABLE1, Kp, k) for k in scan) < ZETA


@pytest.mark.parametrize("Kp", [0.0, 3.0, 12.0])
@pytest.mark.parametrize("Kd", [0.0, 0.005, 0.02, 0.1])
def test_least_damping_matches_independent_roots(table1_act, Kp, Kd):
    assert_allclose(least_damping(table1_act, Kp, Kd), _least_damping(TABLE1, Kp, Kd), rtol=0.0, atol=1e-10)


def test_least_damping_vectorised(table1_act):
    kd = np.array([0.0, 0.01, 0.02, 0.05])
    batch = least_damping(table1_act, 3.0, kd)
    assert batch.shape == (4,)
    assert_allclose(batch, [least_damping(table1_act, 3.0, float(k)) for k in kd], rtol=0.0, atol=1e-12)


def test_zero_kd_when_already_damped(table1_act):
    # a zeta below the Kd = 0 damping is reached at K_d = 0 already
    zeta0 = least_damping(table1_act, 3.0, 0.0)
    assert kd_for_damping(table1_act, 3.0, zeta=0.5 * zeta0) == 0.0


def test_unreachable_damping_raises(table1_act):
    with pytest.raises(SeaoptError, match="no K_d"):
        kd_for_damping(table1_act, 3.0, zeta=0.99, kd_max=0.001)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"Kp": -1.0}, "damping.Kp"),
        ({"Kp": math.nan}, "damping.Kp"),
        ({"zeta": 1.0}, "controller.damping_ratio"),
        ({"zeta": 0.0}, "controller.damping_ratio"),
        ({"kd_max": 0.0}, "damping.kd_max"),
    ],
)
def test_kd_for_damping_validation(table1_act, kwargs, field):
    args = {"Kp": 3.0}
    args.update(kwargs)
    with pytest.raises(ValidationError, match=rf"`{field}`"):
        kd_for_damping(table1_act, **args)


# --------------------------------------------------------------------------- fit


def test_fit_metadata(fit):
    assert isinstance(fit, DampingFit)
    assert fit.degree == 8 and len(fit.coef) == 9
    assert (fit.lo, fit.hi, fit.zeta) == (0.0, 20.0, ZETA)
    assert math.isfinite(fit.max_error) and fit.max_error > 0.0


def test_fit_within_its_max_error_on_check_grid(fit, table1_act):
    # the fit's own check grid (3 x 41 points over [0, 20]), exact values from kd_for_damping one K_p at
    # a time: the batched bisection and eigenvalue calls give the same numbers, so max_error is the
    # maximum here to rounding (measured equal); 1e-12 is rounding, not a fit tolerance
    check = np.linspace(0.0, 20.0, 3 * 41)
    errs = [abs(fit(float(kp)) - kd_for_damping(table1_act, float(kp))) for kp in check]
    assert max(errs) == pytest.approx(fit.max_error, rel=1e-12)


@pytest.mark.parametrize("Kp", [3.0, 7.7, 10.25, 16.0])
def test_fit_within_its_max_error_between_grid_points(fit, table1_act, Kp):
    assert abs(fit(Kp) - kd_for_damping(table1_act, Kp)) <= fit.max_error


def test_fit_evaluation_matches_numpy_chebyshev(fit):
    # independent: numpy's Chebyshev series on the same domain
    kp = np.linspace(0.0, 20.0, 57)
    ref = np.polynomial.Chebyshev(fit.coef, domain=[fit.lo, fit.hi])(kp)
    assert_allclose(fit(kp), ref, rtol=1e-12, atol=1e-15)


def test_fit_evaluates_on_casadi_symbol(fit):
    x = casadi.SX.sym("Kp")
    f = casadi.Function("kd_fit", [x], [fit(x)])
    for kp in [0.0, 3.0, 10.25, 20.0]:
        assert_allclose(float(f(kp)), fit(kp), rtol=1e-13, atol=1e-16)
    # and on a whole row of values at once
    row = np.array([[0.5, 4.0, 19.0]])
    assert_allclose(np.asarray(f.map(3)(row)).ravel(), fit(row.ravel()), rtol=1e-13, atol=1e-16)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [({"lo": 20.0, "hi": 0.0}, "bounds.Kp"), ({"degree": 81}, "controller.damping_fit_degree")],
)
def test_fit_validation(table1_act, kwargs, field):
    with pytest.raises(ValidationError, match=rf"`{field}`"):
        fit_damping_rule(table1_act, **kwargs)
