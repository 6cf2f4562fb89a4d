"""Plant model: parameters, loads, alpha polynomials, loaded plant, three-body model."""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest
from numpy.testing import assert_allclose

from seaopt.errors import SeaoptError, ValidationError
from seaopt.loop.model import (
    LOAD_RANGES,
    LOAD_TIME_CONSTANT_MAX,
    PLANT_RANGES,
    TABLE1,
    Load,
    ParamRange,
    SEAParams,
    alphas,
    check_load_friction,
    loaded_plant,
    log_spaced_loads,
    lumped_actuator,
    short,
    three_body_actuator,
    three_body_state_space,
)
from seaopt.loop.poly import real_coeffs

# Parameter sets. TABLE1: report Table 1. DAMPED: Table 1 with a damped torque sensor (d_gl > 0).
# CJT: CENTAURO medium joint of the Compliant Joint Toolbox (k_g = 25e3, d_mg = 300, formulation.md
# provenance note). SMALL: an arbitrary small joint with every damping term non-zero.
DAMPED = dataclasses.replace(TABLE1, d_gl=5.0)
CJT = SEAParams(n=80.0, k_tau=0.078, I_m=0.2952, d_m=2.2184, d_mg=300.0, d_gl=0.0, k_g=25e3, k_b=5714.0)
SMALL = SEAParams(n=10.0, k_tau=0.05, I_m=0.01, d_m=0.1, d_mg=1.5, d_gl=0.5, k_g=300.0, k_b=100.0)
PARAM_SETS = {"table1": TABLE1, "damped": DAMPED, "cjt": CJT, "small": SMALL}
PARAMS = pytest.mark.parametrize("p", list(PARAM_SETS.values()), ids=list(PARAM_SETS))
LOADS = [Load(I_l=0.04), Load(I_l=1.0, d_l=0.5), Load(I_l=10.0, d_l=3.0)]
OMEGA = np.logspace(-1, 5, 121)


def _fr(num, den, s):
    return np.polyval(num, s) / np.polyval(den, s)


def _hand(p: SEAParams, s):
    """P_n, P_ql and their pieces at complex ``s``, typed in from formulation.md section 1."""
    a = (
        p.I_m * (p.d_mg + p.d_gl) * s**3
        + (p.I_m * (p.k_g + p.k_b) + p.d_mg * (p.d_m + p.d_gl) + p.d_gl * p.d_m) * s**2
        + (p.k_g * (p.d_m + p.d_gl) + p.k_b * (p.d_mg + p.d_m)) * s
        + p.k_b * p.k_g
    )
    alpha5 = p.d_mg * s + p.k_g
    alpha6 = p.I_m * p.d_mg * s**3 + (p.I_m * p.k_g + p.d_m * p.d_mg) * s**2 + p.d_m * p.k_g * s
    spring = p.k_b + p.d_gl * s
    return spring * alpha5 / a, -spring * alpha6 / a


# --------------------------------------------------------------------------- SEAParams


def _table1_with(**changes):
    values = dataclasses.asdict(TABLE1)
    values.update(changes)
    return SEAParams(**values)


def test_table1_matches_report():
    # report Table 1 (formulation.md section 1)
    expected = dict(
        n=80.0, k_tau=0.078, I_m=0.295, d_m=2.22, d_mg=80.0, d_gl=0.0, k_g=1e4, k_b=5714.0, d_cm=3.54
    )
    assert dataclasses.asdict(TABLE1) == expected


def test_field_names_in_declaration_order():
    assert SEAParams.field_names() == ("n", "k_tau", "I_m", "d_m", "d_mg", "d_gl", "k_g", "k_b", "d_cm")


def test_d_cm_defaults_to_zero():
    values = dataclasses.asdict(TABLE1)
    del values["d_cm"]
    assert SEAParams(**values).d_cm == 0.0


def test_params_are_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        TABLE1.k_b = 1.0  # type: ignore[misc]


POSITIVE = ["n", "k_tau", "I_m", "k_g", "k_b"]
NONNEGATIVE = ["d_m", "d_mg", "d_gl", "d_cm"]


@pytest.mark.parametrize("name", POSITIVE)
@pytest.mark.parametrize("value", [-1.0, 0.0, -5714.0])
def test_positive_fields_reject_nonpositive(name, value):
    with pytest.raises(ValidationError) as info:
        _table1_with(**{name: value})
    msg = str(info.value)
    assert f"`plant.{name}`" in msg
    assert "must be positive" in msg
    assert repr(value) in msg


@pytest.mark.parametrize("name", NONNEGATIVE)
def test_nonnegative_fields_reject_negative(name):
    with pytest.raises(ValidationError) as info:
        _table1_with(**{name: -0.5})
    msg = str(info.value)
    assert f"`plant.{name}`" in msg
    assert "must be >= 0" in msg
    assert "-0.5" in msg


@pytest.mark.parametrize("name", NONNEGATIVE)
def test_nonnegative_fields_accept_zero(name):
    assert getattr(_table1_with(**{name: 0.0}), name) == 0.0


@pytest.mark.parametrize("name", POSITIVE + NONNEGATIVE)
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_fields_reject_nonfinite(name, value):
    with pytest.raises(ValidationError) as info:
        _table1_with(**{name: value})
    msg = str(info.value)
    assert f"`plant.{name}`" in msg
    assert "finite" in msg


@pytest.mark.parametrize("name", POSITIVE + NONNEGATIVE)
@pytest.mark.parametrize("value", [True, "5714", None, 1 + 2j])
def test_fields_reject_non_numbers(name, value):
    with pytest.raises(ValidationError) as info:
        _table1_with(**{name: value})
    msg = str(info.value)
    assert f"`plant.{name}`" in msg
    assert "real number" in msg


def test_validation_error_is_a_seaopt_value_error():
    with pytest.raises(SeaoptError):
        _table1_with(k_b=-1.0)
    with pytest.raises(ValueError):
        _table1_with(k_b=-1.0)


def test_numpy_float_is_accepted():
    assert _table1_with(k_b=np.float64(5714.0)).k_b == 5714.0


# --------------------------------------------------------------------------- alphas


@PARAMS
def test_alphas_match_formulation(p):
    # independent computation in this test, typed in from formulation.md section 1
    al = alphas(p)
    alpha1 = p.I_m * (p.d_mg + p.d_gl)
    alpha2 = p.I_m * (p.k_g + p.k_b) + p.d_mg * (p.d_m + p.d_gl) + p.d_gl * p.d_m
    alpha3 = p.k_g * (p.d_m + p.d_gl) + p.k_b * (p.d_mg + p.d_m)
    alpha4 = p.k_b * p.k_g
    assert_allclose([al.alpha1, al.alpha2, al.alpha3, al.alpha4], [alpha1, alpha2, alpha3, alpha4],
                    rtol=1e-15, atol=0.0)
    assert_allclose(al.a, [alpha1, alpha2, alpha3, alpha4], rtol=1e-15, atol=0.0)
    assert_allclose(al.alpha5, [p.d_mg, p.k_g], rtol=1e-15, atol=0.0)
    assert_allclose(al.alpha6, [p.I_m * p.d_mg, p.I_m * p.k_g + p.d_m * p.d_mg, p.d_m * p.k_g, 0.0],
                    rtol=1e-15, atol=0.0)


def test_alphas_table1_numbers():
    # by hand from report Table 1: alpha1 = 0.295 * 80, alpha2 = 0.295 * 15714 + 80 * 2.22,
    # alpha3 = 1e4 * 2.22 + 5714 * 82.22, alpha4 = 5714e4
    al = alphas(TABLE1)
    assert_allclose([al.alpha1, al.alpha2, al.alpha3, al.alpha4],
                    [23.6, 4635.63 + 177.6, 22200.0 + 469805.08, 5.714e7], rtol=1e-14, atol=0.0)


def test_alphas_with_sensor_damping_numbers():
    # by hand for DAMPED (d_gl = 5): alpha1 = 0.295 * 85, alpha2 = 0.295 * 15714 + 80 * 7.22 + 5 * 2.22,
    # alpha3 = 1e4 * 7.22 + 5714 * 82.22
    al = alphas(DAMPED)
    assert_allclose([al.alpha1, al.alpha2, al.alpha3, al.alpha4],
                    [25.075, 4635.63 + 577.6 + 11.1, 72200.0 + 469805.08, 5.714e7], rtol=1e-14, atol=0.0)


@PARAMS
def test_alphas_satisfy_the_torque_balances(p):
    # independent derivation in this test: with Z_m = I_m s^2 + d_m s, K1 = d_mg s + k_g,
    # K2 = d_gl s + k_b, the massless gear node gives a = Z_m (K1 + K2) + K1 K2 and alpha6 = K1 Z_m
    s = 1j * OMEGA
    Z_m, K1, K2 = p.I_m * s**2 + p.d_m * s, p.d_mg * s + p.k_g, p.d_gl * s + p.k_b
    al = alphas(p)
    assert_allclose(np.polyval(al.a, s), Z_m * (K1 + K2) + K1 * K2, rtol=1e-13, atol=0.0)
    assert_allclose(np.polyval(al.alpha6, s), K1 * Z_m, rtol=1e-13, atol=0.0)


# --------------------------------------------------------------------------- actuators and P_n


@PARAMS
def test_nominal_dc_gain_is_one(p):
    # formulation.md section 1: P_n(0) = 1 for every parameter set
    for act in (lumped_actuator(p), three_body_actuator(p, 0.1 * p.I_m, 0.1 * p.d_m)):
        assert_allclose(np.polyval(act.torque_num, 0.0) / np.polyval(act.den, 0.0), 1.0, rtol=1e-15, atol=0.0)


@PARAMS
def test_lumped_actuator_matches_formulation(p):
    s = 1j * OMEGA
    act = lumped_actuator(p)
    P_n, P_ql = _hand(p, s)
    assert_allclose(_fr(act.torque_num, act.den, s), P_n, rtol=1e-12, atol=0.0)
    # velocity_num / den multiplies s q_l, so P_ql = s velocity_num / den
    assert_allclose(s * _fr(act.velocity_num, act.den, s), P_ql, rtol=1e-12, atol=0.0)


# --------------------------------------------------------------------------- loaded plant


@PARAMS
@pytest.mark.parametrize("load", LOADS, ids=lambda ld: f"I_l={ld.I_l},d_l={ld.d_l}")
def test_loaded_plant_matches_formulation(p, load):
    # independent: P = P_n / (1 - P_ql P_L) in complex arithmetic, formulation.md section 1
    s = 1j * OMEGA
    P_n, P_ql = _hand(p, s)
    P_L = 1.0 / (load.I_l * s**2 + load.d_l * s)
    expected = P_n / (1.0 - P_ql * P_L)
    num, den = loaded_plant(lumped_actuator(p), load.I_l, load.d_l)
    assert_allclose(_fr(num, den, s), expected, rtol=1e-11, atol=0.0)


@PARAMS
@pytest.mark.parametrize("d_l", [0.3, 1.0, 25.0])
def test_loaded_plant_dc_gain(p, d_l):
    # formulation.md section 1: P(0) = d_l / (d_l + d_m)
    num, den = loaded_plant(lumped_actuator(p), 0.5, d_l)
    assert_allclose(num[-1] / den[-1], d_l / (d_l + p.d_m), rtol=1e-14, atol=0.0)


@PARAMS
def test_free_load_gives_exact_zero_at_origin(p):
    # d_l = 0: the numerator's constant term is exactly zero; the common factor s is already
    # cancelled, so the denominator's constant term is k_b k_g d_m != 0 (hand derivation:
    # den(0) = a(0) d_l + k_b k_g d_m)
    num, den = loaded_plant(lumped_actuator(p), 0.04, 0.0)
    assert num[-1] == 0.0
    assert num[-2] != 0.0
    assert_allclose(den[-1], p.k_b * p.k_g * p.d_m, rtol=1e-14, atol=0.0)


@PARAMS
def test_loaded_plant_degrees(p):
    # cancelled form: deg num = deg(torque_num) + 1, deg den = deg(a) + 1 = 4
    act = lumped_actuator(p)
    num, den = loaded_plant(act, 1.0, 0.0)
    assert len(num) == len(act.torque_num) + 1
    assert len(real_coeffs(den)) == 5


# --------------------------------------------------------------------------- three-body model


@pytest.mark.parametrize("p", [TABLE1, DAMPED, SMALL], ids=["table1", "damped", "small"])
def test_three_body_equals_lumped_at_zero_gear_inertia(p):
    lumped, three = lumped_actuator(p), three_body_actuator(p, 0.0)
    # same polynomials up to leading exact zeros and rounding of the coefficient sums
    for a, b in [(lumped.torque_num, three.torque_num), (lumped.velocity_num, three.velocity_num),
                 (lumped.den, three.den)]:
        assert_allclose(real_coeffs(b), real_coeffs(a), rtol=1e-15, atol=0.0)
    s = 1j * OMEGA
    assert_allclose(_fr(three.torque_num, three.den, s), _fr(lumped.torque_num, lumped.den, s),
                    rtol=1e-14, atol=0.0)
    assert_allclose(_fr(three.velocity_num, three.den, s), _fr(lumped.velocity_num, lumped.den, s),
                    rtol=1e-14, atol=0.0)


@pytest.mark.parametrize("p", [TABLE1, DAMPED], ids=["table1", "damped"])
@pytest.mark.parametrize("which", ["torque", "velocity"])
def test_three_body_converges_to_lumped(p, which):
    s = 1j * OMEGA
    lumped = lumped_actuator(p)
    key = "torque_num" if which == "torque" else "velocity_num"
    ref = _fr(getattr(lumped, key), lumped.den, s)
    gears = [1e-3, 1e-5, 1e-7]
    errors = []
    for I_g in gears:
        act = three_body_actuator(p, I_g)
        errors.append(np.max(np.abs(_fr(getattr(act, key), act.den, s) - ref) / np.abs(ref)))
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-3
    # roughly linear in I_g: error / I_g agrees within a factor 2 across four decades
    slopes = np.array(errors) / np.array(gears)
    assert slopes.max() / slopes.min() < 2.0


def _ss_response(A, B, C, D, omega):
    """``C (j omega I - A)^-1 B + D`` with one step of iterative refinement.

    A plain solve is only normwise accurate: at high frequency the load position is many orders
    smaller than the rotor's, and tau_m -> q_l came out 1e-5 off; one refinement step makes the
    small components accurate too.
    """
    n = A.shape[0]
    out = []
    for w in omega:
        M = 1j * w * np.eye(n) - A
        X = np.linalg.solve(M, B)
        X = X + np.linalg.solve(M, B - M @ X)
        out.append(C @ X + D)
    return np.array(out)


SS_CASES = [
    (TABLE1, 0.01, 0.0, Load(I_l=0.04)),
    (TABLE1, 0.1, 1.0, Load(I_l=10.0, d_l=2.0)),
    (DAMPED, 0.05, 0.5, Load(I_l=1.0)),
    (SMALL, 0.002, 0.05, Load(I_l=0.2, d_l=0.1)),
]


@pytest.mark.parametrize(("p", "I_g", "d_g", "load"), SS_CASES)
def test_three_body_state_space_matches_transfer_functions(p, I_g, d_g, load):
    A, B, C, D = three_body_state_space(p, I_g, load, d_g)
    assert A.shape == (6, 6) and B.shape == (6, 2) and C.shape == (2, 6) and D.shape == (2, 2)
    # grid from 1 rad/s: below it, for a free load, tau = k_b (q_g - q_l) cancels two positions of
    # order 1/omega^2 in the state-space output and loses ~1e-9 by itself
    omega = np.logspace(0, 5, 101)
    G = _ss_response(A, B, C, D, omega)  # (n_omega, outputs [tau, q_l], inputs [tau_m, tau_e])
    s = 1j * omega
    act = three_body_actuator(p, I_g, d_g)
    num, den = loaded_plant(act, load.I_l, load.d_l)
    # tau_m -> tau: the loaded plant
    assert_allclose(G[:, 0, 0], _fr(num, den, s), rtol=1e-9, atol=0.0)
    # The other three maps, derived in this test from tau = P_act tau_m + P_ql q_l,
    # q_l = P_L (tau + tau_e), P_ql = s vel / den_act, P_L = 1 / (s (I_l s + d_l)), with
    # Delta = den_act (I_l s + d_l) - vel (the loaded plant's denominator):
    #   tau_e -> tau = vel / Delta,  tau_m -> q_l = num_act / (s Delta),  tau_e -> q_l = den_act / (s Delta)
    delta = np.polyval(den, s)
    assert_allclose(G[:, 0, 1], np.polyval(act.velocity_num, s) / delta, rtol=1e-9, atol=0.0)
    assert_allclose(G[:, 1, 0], np.polyval(act.torque_num, s) / (s * delta), rtol=1e-9, atol=0.0)
    assert_allclose(G[:, 1, 1], np.polyval(act.den, s) / (s * delta), rtol=1e-9, atol=0.0)


def test_three_body_state_space_load_to_torque_at_low_frequency():
    # independent physical limit: with no friction to ground the whole chain accelerates as one
    # rigid body, acc = tau_e / (I_m + I_l); the load balance I_l acc = tau + tau_e then gives
    # tau = -I_m / (I_m + I_l) tau_e at low frequency
    p = dataclasses.replace(TABLE1, d_m=0.0)
    load = Load(I_l=0.5)
    A, B, C, D = three_body_state_space(p, 0.05, load)
    G = _ss_response(A, B, C, D, [1e-3])
    assert_allclose(G[0, 0, 1].real, -p.I_m / (p.I_m + load.I_l), rtol=1e-5, atol=0.0)


@pytest.mark.parametrize("I_g", [0.0, -0.01, math.nan])
def test_state_space_requires_positive_gear_inertia(I_g):
    with pytest.raises(ValidationError, match=r"`three_body\.I_g`"):
        three_body_state_space(TABLE1, I_g, Load(I_l=0.04))


@pytest.mark.parametrize("I_g", [TABLE1.I_m, 2 * TABLE1.I_m])
def test_gear_inertia_must_be_below_lumped_inertia(I_g):
    with pytest.raises(ValidationError, match=r"`three_body\.I_g` must be < I_m"):
        three_body_actuator(TABLE1, I_g)
    with pytest.raises(ValidationError, match=r"`three_body\.I_g`"):
        three_body_state_space(TABLE1, I_g, Load(I_l=0.04))


def test_gear_friction_must_not_exceed_lumped_friction():
    with pytest.raises(ValidationError, match=r"`three_body\.d_g` must be <= d_m"):
        three_body_actuator(TABLE1, 0.01, TABLE1.d_m + 0.1)
    with pytest.raises(ValidationError, match=r"`three_body\.d_g`"):
        three_body_state_space(TABLE1, 0.01, Load(I_l=0.04), TABLE1.d_m + 0.1)
    # the boundary d_g = d_m is allowed (docstring: 0 <= d_g <= d_m)
    three_body_actuator(TABLE1, 0.01, TABLE1.d_m)


@pytest.mark.parametrize(("I_g", "d_g", "field"), [(-0.01, 0.0, "I_g"), (0.01, -0.1, "d_g")])
def test_three_body_rejects_negative_split(I_g, d_g, field):
    with pytest.raises(ValidationError, match=rf"`three_body\.{field}`"):
        three_body_actuator(TABLE1, I_g, d_g)


# --------------------------------------------------------------------------- loads


def test_log_spaced_loads_scenario_set():
    # formulation.md section 5: robust variant, 7 loads log-spaced over 0.04 ... 10
    loads = log_spaced_loads(0.04, 10.0, 7)
    values = np.array([ld.I_l for ld in loads])
    assert len(loads) == 7
    assert values[0] == 0.04 and values[-1] == 10.0
    ratios = values[1:] / values[:-1]
    assert_allclose(ratios, (10.0 / 0.04) ** (1 / 6), rtol=1e-12, atol=0.0)
    assert all(isinstance(ld, Load) and ld.d_l == 0.0 for ld in loads)
    assert all(isinstance(ld.I_l, float) for ld in loads)


def test_log_spaced_loads_carry_friction_and_single_load():
    assert all(ld.d_l == 0.7 for ld in log_spaced_loads(0.04, 10.0, 3, d_l=0.7))
    assert log_spaced_loads(0.04, 10.0, 1) == (Load(I_l=0.04),)
    assert log_spaced_loads(2.0, 2.0, 2) == (Load(I_l=2.0), Load(I_l=2.0))


@pytest.mark.parametrize(
    ("lo", "hi", "num", "pattern"),
    [
        (10.0, 0.04, 7, "I_l_max"),
        (0.0, 10.0, 7, "I_l_min"),
        (0.04, math.nan, 7, "I_l_max"),
        (0.04, 10.0, 0, "must be >= 1"),
    ],
)
def test_log_spaced_loads_rejects_bad_input(lo, hi, num, pattern):
    with pytest.raises(ValidationError, match=pattern):
        log_spaced_loads(lo, hi, num)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"I_l": 0.0}, "loads.I_l"),
        ({"I_l": -0.04}, "loads.I_l"),
        ({"I_l": math.nan}, "loads.I_l"),
        ({"I_l": math.inf}, "loads.I_l"),
        ({"I_l": 0.04, "d_l": -1.0}, "loads.d_l"),
        ({"I_l": 0.04, "d_l": math.nan}, "loads.d_l"),
        ({"I_l": "0.04"}, "loads.I_l"),
    ],
)
def test_load_validation(kwargs, field):
    with pytest.raises(ValidationError) as info:
        Load(**kwargs)
    assert f"`{field}`" in str(info.value)


def test_load_defaults_to_free():
    assert Load(I_l=0.04).d_l == 0.0


# --------------------------------------------------------------------------- ranges (docs/ranges.md)


def _outside(r: ParamRange) -> list[float]:
    """Values just outside ``r`` (a decade beyond each end, a tiny positive value if 0 is separate)."""
    out = [r.hi * 10.0, 1e300]
    if r.lo > 0.0:
        out.append(r.lo / 10.0)
    return out


PLANT_OUTSIDE = [(n, v) for n, r in PLANT_RANGES.items() for v in _outside(r)]
PLANT_ENDS = [(n, v) for n, r in PLANT_RANGES.items() for v in (r.lo, r.hi) + ((0.0,) if r.zero else ())]


def test_every_plant_field_has_a_range():
    assert tuple(PLANT_RANGES) == SEAParams.field_names()


def test_ranges_widen_the_published_actuators_by_three_decades():
    # docs/ranges.md: the span of the published actuators (lumped: I_m + I_g, d_m + d_g),
    # three decades either side, except the two ends the python-control measurement cut
    published = {"n": (50, 160), "k_tau": (0.0236, 0.078), "I_m": (0.0295, 2.2084), "d_m": (0.8596, 8.8233),
                 "d_mg": (80.0, 300.0), "k_g": (6700.0, 32000.0), "k_b": (5714.0, 21000.0),
                 "d_cm": (3.54, 3.54)}
    cut = {("I_m", "hi"), ("k_b", "hi")}
    for name, (lo, hi) in published.items():
        r = PLANT_RANGES[name]
        assert r.lo <= lo / 1e3, name
        if (name, "hi") in cut:  # still above every published actuator, but less than three decades
            assert r.contains(hi) and r.hi < hi * 1e3, name
        else:
            assert r.hi >= hi * 1e3, name


@pytest.mark.parametrize(("name", "value"), PLANT_OUTSIDE, ids=[f"{n}={v:g}" for n, v in PLANT_OUTSIDE])
def test_plant_values_outside_their_range_are_refused(name, value):
    with pytest.raises(ValidationError) as info:
        _table1_with(**{name: value})
    msg = str(info.value)
    assert "\n" not in msg  # one line, as the CLI prints it
    assert msg.startswith(f"`plant.{name}` must be ")
    assert str(PLANT_RANGES[name]) in msg and msg.endswith(f"got {value!r}")


@pytest.mark.parametrize(("name", "value"), PLANT_ENDS, ids=[f"{n}={v:g}" for n, v in PLANT_ENDS])
def test_plant_range_ends_are_accepted(name, value):
    assert getattr(_table1_with(**{name: value}), name) == value


def test_huge_stiffness_message():
    # the message the problem file's user sees for `k_g = 1e300`
    with pytest.raises(ValidationError) as info:
        _table1_with(k_g=1e300)
    assert str(info.value) == "`plant.k_g` must be in [1, 1e8] N m/rad, got 1e+300"


@pytest.mark.parametrize(("name", "value", "phrase"), [
    ("d_mg", 1e-8, "must be 0 or in [0.01, 1e6] N m s/rad"),  # a tiny damping: use 0
    ("d_gl", -1.0, "must be >= 0 (0 or in [0.01, 1e4] N m s/rad)"),
    ("I_m", 0.0, "must be positive (in [1e-5, 1e3] kg m^2)"),
    ("d_m", 2e4, "must be in [0, 1e4] N m s/rad"),
    ("n", "80", "must be a real number (in [0.01, 1e6])"),
])
def test_range_messages(name, value, phrase):
    with pytest.raises(ValidationError, match=re.escape(phrase)):
        _table1_with(**{name: value})


@pytest.mark.parametrize(("r", "text"), [
    (ParamRange(1.0, 1e8, "N m/rad"), "in [1, 1e8] N m/rad"),
    (ParamRange(1e-2, 1e6, "N m s/rad", zero=True), "0 or in [0.01, 1e6] N m s/rad"),
    (ParamRange(0.0, 1e3, "-"), "in [0, 1e3]"),
])
def test_param_range_text(r, text):
    assert str(r) == text


def test_param_range_ends_allow_rounding():
    # a solver working in log w_c returns exp(log(end)), one ulp off the end
    r = ParamRange(1e-3, 1e6, "rad/s")
    assert r.contains(math.exp(math.log(1e-3))) and r.contains(math.exp(math.log(1e6)))
    assert r.contains(1e6 * (1 + 1e-15)) and not r.contains(1e6 * (1 + 1e-9))
    assert not r.contains(0.0) and ParamRange(0.0, 1.0, "-").contains(0.0)


def test_param_range_reason_is_appended():
    with pytest.raises(ValidationError, match=r"got 5\.0 \(because\)$"):
        ParamRange(0.0, 1.0, "-").check("x", "y", 5.0, "because")


def test_short_numbers():
    assert [short(v) for v in (1e8, 1e-3, 0.01, 1500.0, -1e6)] == ["1e8", "1e-3", "0.01", "1500", "-1e6"]


LOAD_OUTSIDE = [("I_l", 1e-6), ("I_l", 1e6), ("I_l", 1e300), ("d_l", 1e5), ("d_l", 1e300)]


@pytest.mark.parametrize(("name", "value"), LOAD_OUTSIDE)
def test_load_values_outside_their_range_are_refused(name, value):
    kwargs = {"I_l": 0.04, name: value}
    with pytest.raises(ValidationError) as info:
        Load(**kwargs)
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith(f"`loads.{name}` must be ") and str(LOAD_RANGES[name]) in msg


@pytest.mark.parametrize("kwargs", [{"I_l": 1e-5}, {"I_l": 1e5}, {"I_l": 0.04, "d_l": 1e4}])
def test_load_range_ends_are_accepted(kwargs):
    assert Load(**kwargs).I_l == kwargs["I_l"]


@pytest.mark.parametrize("I_l", [1e-5, 0.04, 10.0, 1e5])
def test_load_friction_time_constant(I_l):
    least = (I_l + TABLE1.I_m) / LOAD_TIME_CONSTANT_MAX
    check_load_friction(TABLE1, Load(I_l=I_l, d_l=least))  # at the limit
    check_load_friction(TABLE1, Load(I_l=I_l))  # a free load is exact
    with pytest.raises(ValidationError) as info:
        check_load_friction(TABLE1, Load(I_l=I_l, d_l=least / 3.0))
    msg = str(info.value)
    assert msg.startswith("`loads.d_l` must be 0 or at least") and f"{least:.4g} N m s/rad" in msg
    assert "\n" not in msg


@pytest.mark.parametrize("num", [7.0, "7", True, None])
def test_log_spaced_loads_count_must_be_an_integer(num):
    with pytest.raises(ValidationError, match=r"`loads\.count` must be an integer"):
        log_spaced_loads(0.04, 10.0, num)


@pytest.mark.parametrize(("lo", "hi", "field"), [(1e-6, 1.0, "I_l_min"), (0.04, 1e6, "I_l_max")])
def test_log_spaced_loads_ends_in_range(lo, hi, field):
    with pytest.raises(ValidationError, match=rf"`loads\.{field}` must be in \[1e-5, 1e5\] kg m\^2"):
        log_spaced_loads(lo, hi, 3)
