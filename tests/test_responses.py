"""The closed-loop maps: numpy, CasADi and rational evaluators against each other and the formulation."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from conftest import SPECS, lumped_spec
from numpy.testing import assert_allclose

from seaopt.loop.characteristic import characteristic_polynomial
from seaopt.loop.controller import Design
from seaopt.loop.maps import MAPS, return_difference
from seaopt.loop.model import Load
from seaopt.loop.responses import (
    build_factors,
    dc_value,
    frequency_response,
    frequency_responses,
    response_function,
)
from seaopt.loop.responses_cx import casadi_map
from seaopt.references import PREVIOUS_DESIGN as PREVIOUS
from seaopt.references import REPORT_DESIGN as REPORT

OMEGA = np.logspace(-1, 5, 240)
LOADS = [None, Load(I_l=0.04), Load(I_l=10.0), Load(I_l=0.5, d_l=3.0)]
LOAD_IDS = ["nominal", "I_l=0.04", "I_l=10", "d_l=3"]
DESIGNS = [PREVIOUS, REPORT]


def _direct(spec, name, design, omega, load):
    """The maps straight from formulation.md section 3, in the report's delta form."""
    s = 1j * omega
    act, nom, filt = spec.actuator, spec.nominal, spec.filt
    Pn = np.polyval(nom.torque_num, s) / np.polyval(nom.den, s)
    Pact = np.polyval(act.torque_num, s) / np.polyval(act.den, s)
    Pql = s * np.polyval(act.velocity_num, s) / np.polyval(act.den, s)
    if load is None:  # the nominal loop: the design model's own P_n and P_ql
        P, Pact = Pn, Pn
        Pql = s * np.polyval(nom.velocity_num, s) / np.polyval(nom.den, s)
    else:
        P = Pact / (1.0 - Pql / (load.I_l * s**2 + load.d_l * s))
    Q = np.polyval(filt.num(design.wc), s) / np.polyval(filt.den(design.wc), s)
    C = design.Kp + design.Kd * s
    lam = nom.den[-1] / nom.torque_num[-1]
    D = 1.0 + (P / Pn - 1.0) * Q + P * C
    L = P * (C + Q / Pn) / (1 - Q)
    return {
        "H_ry": (lam + design.Kp) * P / D,
        "H_dy": (1 - Q) * P / D,
        "H_ny": -P * (C + Q / Pn) / D,
        "H_ru": (lam + design.Kp) / D,
        "H_qly": (1 - Q) * Pql / (1.0 + (Pact / Pn - 1.0) * Q + Pact * C),
        "L": L,
        "S": 1.0 / (1.0 + L),
        "T": L / (1.0 + L),
        "H_nu": -(C + Q / Pn) / D,
    }[name]


def _rel(a, b):
    return np.max(np.abs(a - b) / np.maximum(np.abs(a), np.abs(b)))


@pytest.mark.parametrize("load", LOADS, ids=LOAD_IDS)
@pytest.mark.parametrize("design", DESIGNS, ids=["previous", "report"])
@pytest.mark.parametrize("name", MAPS)
def test_numpy_matches_formulation(spec, name, design, load):
    # 1e-9 relative: the delta form cancels at low frequency, so start the grid at 0.1 rad/s
    h = frequency_response(spec, name, design, OMEGA, load)
    assert h.shape == OMEGA.shape
    assert _rel(h, _direct(spec, name, design, OMEGA, load)) < 1e-9


@pytest.mark.parametrize("delay", [0.0, 2.5e-4])
@pytest.mark.parametrize("load", LOADS, ids=LOAD_IDS)
@pytest.mark.parametrize("name", MAPS)
def test_one_frequency_at_a_time_matches_the_grid(spec, name, load, delay):
    """The scalar paths of response_function (Python complex numbers) against the array path.

    A one-element array gets the value in an array; a float (what root finding asks for,
    seaopt.loop.refine) gets the same number, to the bit, as a ``complex``.
    """
    spec = dataclasses.replace(spec, delay=delay)
    h = response_function(spec, name, REPORT, load)
    grid = h(OMEGA[::7])
    one_by_one = np.array([h(np.array([w]))[0] for w in OMEGA[::7]])
    assert _rel(one_by_one, grid) < 1e-13
    assert h(np.array([3.0])).shape == (1,) and h(np.array([[3.0]])).shape == (1, 1)
    for w in [*OMEGA[::31].tolist(), 1e12]:
        value = h(w)
        assert type(value) is complex
        assert value == h(np.array([w]))[0]  # the same complex arithmetic
    with np.errstate(invalid="ignore", divide="ignore"):  # a free load is 0/0 -> nan at DC
        at_dc = h(np.array([0.0, 1.0]))[:1]  # the raw formulas (frequency_response puts the limit there)
        assert_allclose(h(np.array([0.0])), at_dc)  # the array path, not a ZeroDivisionError
        for w in (0.0, math.inf):  # a float there: the array path's value
            np.testing.assert_array_equal(np.array([h(w)]), h(np.array([w])))


@pytest.mark.parametrize("delay", [0.0, 2.5e-4])
@pytest.mark.parametrize("load", LOADS, ids=LOAD_IDS)
def test_maps_on_one_grid_share_their_factors_to_the_bit(spec, load, delay):
    """``grid_responses`` evaluates the factors once; each map is still response_function's, exactly."""
    from seaopt.loop.responses import grid_responses

    spec = dataclasses.replace(spec, delay=delay)
    for omega in (OMEGA, OMEGA[7:8]):  # a grid, and one frequency (the scalar route)
        got = grid_responses(spec, MAPS, REPORT, omega, load)
        for name in MAPS:
            np.testing.assert_array_equal(got[name], response_function(spec, name, REPORT, load)(omega))


@pytest.mark.parametrize("load", LOADS, ids=LOAD_IDS)
@pytest.mark.parametrize("name", MAPS)
def test_casadi_matches_numpy(spec, name, load):
    f = casadi_map(spec, name, nominal=load is None)
    ld = load or Load(I_l=1.0)
    for design in DESIGNS:
        re, im = f(OMEGA, design.Kp, design.Kd, design.wc, ld.I_l, ld.d_l)
        hc = np.asarray(re).ravel() + 1j * np.asarray(im).ravel()
        assert _rel(hc, frequency_response(spec, name, design, OMEGA, load)) < 1e-9


def test_casadi_map_is_symbolic_in_tunables_and_load():
    import casadi as ca

    f = casadi_map(SPECS["table1"], "H_ry")
    x = ca.SX.sym("x", 4)
    re, im = f(100.0, x[0], x[1], x[2], x[3], 0.0)
    jac = ca.Function("j", [x], [ca.jacobian(ca.vertcat(re, im), x)])
    J = np.asarray(jac([3.0, 0.019, 105.4, 0.04]))
    assert J.shape == (2, 4) and np.all(np.isfinite(J)) and np.any(J != 0.0, axis=0).all()


@pytest.mark.parametrize("load", LOADS, ids=LOAD_IDS)
@pytest.mark.parametrize("name", ["H_ry", "H_dy", "H_ny", "H_qly", "L"])
def test_dc_value_is_the_limit(spec, name, load):
    # tiny-frequency evaluation of the cancellation-free numpy form as the independent limit
    dc = dc_value(spec, name, PREVIOUS, load)
    near = frequency_response(spec, name, PREVIOUS, np.array([1e-7]), load)[0]
    if np.isinf(dc):
        assert abs(near) > 1e5
    else:
        assert_allclose(near.real, dc, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("load", [Load(I_l=0.04), Load(I_l=10.0)], ids=["0.04", "10"])
def test_free_load_dc_values(load):
    spec = lumped_spec()
    # nominal tracking is exact at DC (lambda = 1/P_n(0)); the loaded effort is unbounded
    assert dc_value(spec, "H_ry", PREVIOUS, None) == pytest.approx(1.0, rel=1e-15)
    assert dc_value(spec, "H_ru", PREVIOUS, load) == np.inf
    assert dc_value(spec, "H_dy", PREVIOUS, load) == 0.0
    assert 0.0 < dc_value(spec, "H_ry", PREVIOUS, load) < 1.0


def test_viscous_load_dc_values():
    spec = lumped_spec()
    load = Load(I_l=0.5, d_l=3.0)
    # with d_l > 0 the DOB integrator gives exact tracking and a finite effort at DC
    assert dc_value(spec, "H_ry", PREVIOUS, load) == pytest.approx(1.0, rel=1e-12)
    p0 = 3.0 / (3.0 + 2.22)  # P(0) = d_l / (d_l + d_m), formulation.md section 1
    assert dc_value(spec, "H_ru", PREVIOUS, load) == pytest.approx(1.0 / p0, rel=1e-12)


@pytest.mark.parametrize("load", LOADS, ids=LOAD_IDS)
def test_characteristic_polynomial_is_return_difference_numerator(spec, load):
    design = REPORT
    s = 1j * OMEGA

    def ratio(num, den):
        return np.polyval(num, s) / np.polyval(den, s) + 0.0 * s

    D = return_difference(build_factors(spec, ratio, design.Kp, design.Kd, design.wc,
                                        None if load is None else (load.I_l, load.d_l)))
    from seaopt.loop.model import loaded_plant

    if load is None:
        Dp = spec.nominal.den
    else:
        Dp = loaded_plant(spec.actuator, load.I_l, load.d_l)[1]
    scale = np.polyval(spec.filt.den(design.wc), s) * np.polyval(Dp, s)
    if spec.filt.active:  # the DOB's Q P_n^-1 brings num(P_n) into the denominator
        scale = scale * np.polyval(spec.nominal.torque_num, s)
    chi = np.polyval(characteristic_polynomial(spec, design, load), s)
    assert _rel(chi, D * scale) < 1e-9


def test_transparency_identity():
    # formulation.md section 3: H_qly = (P_ql / P_n) H^n_dy for the lumped model
    spec = lumped_spec()
    act = spec.actuator
    s = 1j * OMEGA
    ratio = (s * np.polyval(act.velocity_num, s)) / np.polyval(act.torque_num, s)
    h_dy_n = frequency_response(spec, "H_dy", PREVIOUS, OMEGA, None)
    assert _rel(frequency_response(spec, "H_qly", PREVIOUS, OMEGA, None), ratio * h_dy_n) < 1e-12


def test_loop_gain_identity():
    # 1 + L = D / (1 - Q): H_ru (1 + L) (1 - Q) = lambda + K_p
    spec = lumped_spec()
    load = Load(I_l=0.04)
    L = frequency_response(spec, "L", REPORT, OMEGA, load)
    h_ru = frequency_response(spec, "H_ru", REPORT, OMEGA, load)
    s = 1j * OMEGA
    one_minus_q = 1.0 - np.polyval(spec.filt.num(REPORT.wc), s) / np.polyval(spec.filt.den(REPORT.wc), s)
    assert_allclose(h_ru * (1.0 + L) * one_minus_q, 1.0 + REPORT.Kp, rtol=1e-9)


def test_shapes_over_loads():
    spec = lumped_spec()
    loads = [Load(I_l=v) for v in (0.04, 0.2, 1.0)]
    h = frequency_responses(spec, "H_ry", PREVIOUS, OMEGA, loads)
    assert h.shape == (3, OMEGA.size)
    assert_allclose(h[1], frequency_response(spec, "H_ry", PREVIOUS, OMEGA, loads[1]), rtol=0, atol=0)


def test_unknown_map_is_rejected():
    with pytest.raises(ValueError, match="unknown map"):
        frequency_response(lumped_spec(), "H_xx", PREVIOUS, OMEGA)


def test_design_validation_reaches_evaluators():
    with pytest.raises(ValueError, match="design.wc"):
        Design(Kp=1.0, Kd=0.0, wc=0.0)


@pytest.mark.parametrize("name", ["H_ry", "H_dy", "H_ny", "H_ru", "L"])
def test_frequency_response_at_zero_is_the_dc_limit(name):
    spec, design, load = SPECS["table1"], Design(Kp=3.0, Kd=0.019, wc=105.4), Load(I_l=0.04)
    h = frequency_response(spec, name, design, np.array([0.0, 1e-6]), load)
    assert h[0] == dc_value(spec, name, design, load)  # the limit itself, not 0/0
    if np.isfinite(h[0]):  # and the response tends to it (H_dy vanishes like s at a free load's DC)
        assert_allclose(h[1], h[0], rtol=1e-5, atol=1e-8)


@pytest.mark.parametrize("load", LOADS, ids=LOAD_IDS)
@pytest.mark.parametrize("name", sorted(SPECS))
def test_dc_values_are_each_maps_dc_value(name, load):
    from seaopt.loop.responses import dc_values

    spec = SPECS[name]
    got = dc_values(spec, MAPS, PREVIOUS, load)
    assert list(got) == list(MAPS)
    want = [dc_value(spec, m, PREVIOUS, load) for m in MAPS]
    # one assembly of the leading terms for all: the same limits, to the bit
    np.testing.assert_array_equal([got[m] for m in MAPS], want)
