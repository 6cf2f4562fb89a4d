"""Controller pieces: Q filters, properness of Q P_n^-1, Design validation, feedforward gain."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.signal
from numpy.testing import assert_allclose

from seaopt.errors import ValidationError
from seaopt.loop.controller import (
    BUTTERWORTH2,
    DESIGN_RANGES,
    KD_MAX,
    KP_MAX,
    WC_MAX,
    WC_MIN,
    Design,
    QFilter,
    check_proper,
    feedforward_gain,
    relative_degree,
)
from seaopt.loop.model import TABLE1, lumped_actuator, three_body_actuator
from seaopt.loop.poly import polyadd

DAMPED = dataclasses.replace(TABLE1, d_gl=5.0)  # Table 1 with a damped torque sensor
ORDERS = [1, 2, 3, 4, 5, 8]
CUTOFFS = [1.0, 105.4, 596.34, 1500.0]  # 105.4: report's H-infinity design, 596.34: report's optimum


@pytest.mark.parametrize("m", ORDERS)
def test_butterworth_normalised_matches_scipy(m):
    # reference: scipy.signal.butter(m, 1, analog=True), whose denominator is monic with a[-1] = 1
    b, a = scipy.signal.butter(m, 1.0, analog=True)
    assert_allclose(QFilter(kind="butterworth", order=m).normalised(), a / a[0], rtol=1e-13, atol=1e-13)
    assert_allclose(b, [1.0], rtol=1e-14, atol=0.0)


@pytest.mark.parametrize("m", ORDERS)
@pytest.mark.parametrize("wc", CUTOFFS)
def test_butterworth_at_cutoff_matches_scipy(m, wc):
    # reference: scipy.signal.butter(m, wc, analog=True) = wc^m / B_m(s)
    b, a = scipy.signal.butter(m, wc, analog=True)
    q = QFilter(kind="butterworth", order=m)
    assert_allclose(q.den(wc), a, rtol=1e-12, atol=0.0)
    assert_allclose(q.num(wc), b, rtol=1e-12, atol=0.0)


def test_butterworth2_docstring_values():
    # sqrt(2) wc and wc^2 at wc = 100, by hand
    assert_allclose(BUTTERWORTH2.den(100.0), [1.0, 100.0 * math.sqrt(2.0), 1e4], rtol=1e-15, atol=0.0)
    assert BUTTERWORTH2 == QFilter()


@pytest.mark.parametrize("m", ORDERS)
def test_binomial_coefficients(m):
    # reference: math.comb, (s + 1)^m
    assert QFilter(kind="binomial", order=m).normalised() == [float(math.comb(m, k)) for k in range(m + 1)]


@pytest.mark.parametrize("m", ORDERS)
@pytest.mark.parametrize("wc", CUTOFFS)
def test_binomial_is_power_of_first_order_lag(m, wc):
    # independent: (wc / (s + wc))^m in complex arithmetic
    q = QFilter(kind="binomial", order=m)
    s = 1j * np.logspace(-1, 5, 31)
    Q = np.polyval(q.num(wc), s) / np.polyval(q.den(wc), s)
    assert_allclose(Q, (wc / (s + wc)) ** m, rtol=1e-11, atol=1e-300)


@pytest.mark.parametrize("kind", ["butterworth", "binomial"])
@pytest.mark.parametrize("m", ORDERS)
@pytest.mark.parametrize("wc", CUTOFFS)
def test_unit_dc_gain_exactly(kind, m, wc):
    q = QFilter(kind=kind, order=m)
    num, den = q.num(wc), q.den(wc)
    assert len(num) == 1 and len(den) == m + 1
    assert num[0] / den[-1] == 1.0
    assert np.polyval(num, 0.0) / np.polyval(den, 0.0) == 1.0


@pytest.mark.parametrize("m", ORDERS)
@pytest.mark.parametrize("wc", CUTOFFS)
def test_butterworth_is_3db_down_at_cutoff(m, wc):
    # Butterworth definition: |Q(j wc)| = 1 / sqrt(2) for every order
    q = QFilter(kind="butterworth", order=m)
    value = np.polyval(q.num(wc), 1j * wc) / np.polyval(q.den(wc), 1j * wc)
    assert_allclose(abs(value), 1.0 / math.sqrt(2.0), rtol=1e-12, atol=0.0)


@pytest.mark.parametrize("m", ORDERS)
def test_binomial_magnitude_at_cutoff(m):
    # |wc / (j wc + wc)|^m = 2^(-m/2), by hand
    q = QFilter(kind="binomial", order=m)
    value = np.polyval(q.num(50.0), 50j) / np.polyval(q.den(50.0), 50j)
    assert_allclose(abs(value), 2.0 ** (-m / 2), rtol=1e-12, atol=0.0)


@pytest.mark.parametrize("kind", ["butterworth", "binomial"])
@pytest.mark.parametrize("m", ORDERS)
@pytest.mark.parametrize("wc", CUTOFFS)
def test_complement_plus_q_is_one(kind, m, wc):
    q = QFilter(kind=kind, order=m)
    comp = q.complement_num(wc)
    assert len(comp) == m + 1
    assert comp[-1] == 0.0  # 1 - Q has an exact zero at the origin (the DOB integrator)
    assert_allclose(polyadd(comp, q.num(wc)), q.den(wc), rtol=0.0, atol=0.0)


def test_filter_den_accepts_casadi_symbol():
    import casadi

    wc = casadi.SX.sym("wc")
    f = casadi.Function("den", [wc], [casadi.vertcat(*BUTTERWORTH2.den(wc))])
    assert_allclose(np.asarray(f(105.4)).ravel(), BUTTERWORTH2.den(105.4), rtol=1e-15, atol=0.0)


@pytest.mark.parametrize("kind", ["chebyshev", "Butterworth", "", None, 2])
def test_invalid_kind(kind):
    with pytest.raises(ValidationError, match=r"`controller\.filter`"):
        QFilter(kind=kind, order=2)


@pytest.mark.parametrize("order", [0, -1, 9, 2.0, True, "2", None, math.nan])
def test_invalid_order(order):
    with pytest.raises(ValidationError, match=r"`controller\.filter_order`"):
        QFilter(kind="butterworth", order=order)


# --------------------------------------------------------------------------- properness


def test_relative_degree_of_nominal_plant():
    # P_n = (k_b + d_gl s) alpha5 / a: relative degree 3 - 1 = 2 for d_gl = 0, 3 - 2 = 1 for d_gl > 0
    for p, r in [(TABLE1, 2), (DAMPED, 1)]:
        act = lumped_actuator(p)
        assert relative_degree(act.torque_num, act.den) == r


def test_first_order_q_is_improper_without_sensor_damping():
    with pytest.raises(ValidationError) as info:
        check_proper(QFilter(kind="butterworth", order=1), lumped_actuator(TABLE1))
    msg = str(info.value)
    assert "`controller.filter_order`" in msg
    assert ">= 2" in msg


@pytest.mark.parametrize("kind", ["butterworth", "binomial"])
def test_first_order_q_is_proper_with_sensor_damping(kind):
    check_proper(QFilter(kind=kind, order=1), lumped_actuator(DAMPED))


@pytest.mark.parametrize("m", [2, 3, 8])
def test_higher_orders_are_proper(m):
    check_proper(QFilter(kind="binomial", order=m), lumped_actuator(TABLE1))
    check_proper(QFilter(kind="butterworth", order=m), three_body_actuator(TABLE1, 0.0))


# --------------------------------------------------------------------------- Design


def test_design_as_dict():
    d = Design(Kp=3.0, Kd=0.019, wc=105.4)  # report: previous H-infinity design
    assert d.as_dict() == {"Kp": 3.0, "Kd": 0.019, "wc": 105.4}
    assert Design(Kp=0.0, Kd=0.0, wc=1e-3).Kp == 0.0


@pytest.mark.parametrize(
    ("kwargs", "field", "phrase"),
    [
        ({"Kp": -1.0}, "design.Kp", ">= 0"),
        ({"Kd": -0.01}, "design.Kd", ">= 0"),
        ({"wc": 0.0}, "design.wc", "positive"),
        ({"wc": -105.4}, "design.wc", "positive"),
        ({"Kp": math.nan}, "design.Kp", "finite"),
        ({"Kd": math.nan}, "design.Kd", "finite"),
        ({"wc": math.nan}, "design.wc", "finite"),
        ({"wc": math.inf}, "design.wc", "finite"),
        ({"Kp": "3"}, "design.Kp", "real number"),
        ({"Kd": True}, "design.Kd", "real number"),
    ],
)
def test_design_validation(kwargs, field, phrase):
    values = {"Kp": 3.0, "Kd": 0.019, "wc": 105.4}
    values.update(kwargs)
    with pytest.raises(ValidationError) as info:
        Design(**values)
    msg = str(info.value)
    assert f"`{field}`" in msg
    assert phrase in msg


DESIGN_OUTSIDE = [("Kp", 1e4), ("Kp", 1e300), ("Kd", 100.0), ("Kd", 1e300), ("wc", 1e7), ("wc", 1e9),
                  ("wc", 1e-4), ("wc", 1e300)]


def test_design_ranges():
    # docs/ranges.md: where the exact metrics and python-control agree on Table 1
    assert tuple(DESIGN_RANGES) == ("Kp", "Kd", "wc")
    assert (KP_MAX, KD_MAX, WC_MIN, WC_MAX) == (1e3, 10.0, 1e-3, 1e6)
    assert str(DESIGN_RANGES["wc"]) == "in [1e-3, 1e6] rad/s"


@pytest.mark.parametrize(("name", "value"), DESIGN_OUTSIDE, ids=[f"{n}={v:g}" for n, v in DESIGN_OUTSIDE])
def test_design_values_outside_their_range_are_refused(name, value):
    values = {"Kp": 3.0, "Kd": 0.019, "wc": 105.4, name: value}
    with pytest.raises(ValidationError) as info:
        Design(**values)
    msg = str(info.value)
    assert "\n" not in msg
    assert msg == f"`design.{name}` must be {DESIGN_RANGES[name]}, got {value!r}"


@pytest.mark.parametrize(("name", "value"), [("Kp", 0.0), ("Kp", 1e3), ("Kd", 0.0), ("Kd", 10.0),
                                             ("wc", 1e-3), ("wc", 1e6)])
def test_design_range_ends_are_accepted(name, value):
    values = {"Kp": 3.0, "Kd": 0.019, "wc": 105.4, name: value}
    assert getattr(Design(**values), name) == value


def test_design_accepts_an_end_up_to_rounding():
    # the tuner works in log w_c: exp(log(w)) may be an ulp above w
    for wc in (WC_MIN, WC_MAX, np.nextafter(WC_MAX, math.inf)):
        assert Design(Kp=0.0, Kd=0.0, wc=math.exp(math.log(wc))).wc == pytest.approx(wc, rel=1e-14)


def test_design_is_keyword_only_and_frozen():
    with pytest.raises(TypeError):
        Design(3.0, 0.019, 105.4)  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        Design(Kp=3.0, Kd=0.019, wc=105.4).Kp = 1.0  # type: ignore[misc]


# --------------------------------------------------------------------------- feedforward


@pytest.mark.parametrize(
    "act",
    [lumped_actuator(TABLE1), lumped_actuator(DAMPED), three_body_actuator(TABLE1, 0.05, 0.5)],
    ids=["table1", "damped", "three_body"],
)
def test_feedforward_gain_is_one(act):
    # formulation.md section 2: lambda = 1 / P_n(0) = 1
    assert feedforward_gain(act) == 1.0


def test_no_dob_filter():
    from seaopt.loop.controller import NO_DOB

    # PD only: Q = 0, 1 - Q = 1, always proper, and an order other than 0 is refused
    assert NO_DOB.num(100.0) == [0.0] and NO_DOB.complement_num(100.0) == [1.0] and NO_DOB.den(1.0) == [1.0]
    assert not NO_DOB.active
    check_proper(NO_DOB, lumped_actuator(TABLE1))
    with pytest.raises(ValidationError, match=r"`controller\.filter_order` must be 0"):
        QFilter(kind="none", order=2)
