"""The block-diagram route (seaopt.loop.systems, python-control) against the closed forms.

Three evaluators of the same maps must agree pointwise: the state-space
interconnection built here from the blocks, the numpy closed forms and the
CasADi closed forms of seaopt.loop.responses. Measured with this suite (max over
the 48 scenarios below, 300 points on 0.1 ... 1e5 rad/s, against numpy,
CasADi and an 80-bit extended-precision evaluation alike): H_ry 4.3e-12,
H_dy 3.1e-11, H_ny 4.5e-12, H_ru 4.4e-12, L 3.9e-11, all at 0.1 rad/s, and
H_qly 1.3e-10 at 0.13 rad/s (it vanishes like s^2 there; a state-space
realisation has no structural zero at the origin, so the value comes from a
cancellation). The closed forms agree with the extended-precision values to
~1e-15, so the state-space route is the limited one; 1e-9 holds with a
margin of about 8 on H_qly and 25 elsewhere.
"""

from __future__ import annotations

import dataclasses
import functools

import control as ct
import numpy as np
import pytest
from scipy.linalg import matrix_balance
from scipy.optimize import linear_sum_assignment

from seaopt.loop import systems
from seaopt.loop.characteristic import characteristic_polynomial
from seaopt.loop.controller import BUTTERWORTH2, Design, QFilter
from seaopt.loop.maps import MAPS
from seaopt.loop.model import TABLE1, Actuator, Load, lumped_actuator, three_body_actuator
from seaopt.loop.poly import real_coeffs
from seaopt.loop.responses import LoopSpec, frequency_response
from seaopt.loop.responses_cx import casadi_map

OMEGA = np.logspace(-1, 5, 300)  # rad/s
RTOL = 1e-9

LUMPED = lumped_actuator(TABLE1)  # report Table 1, lumped gearbox
DAMPED = lumped_actuator(dataclasses.replace(TABLE1, d_gl=5.0))  # P_n of relative degree 1
THREE_BODY = three_body_actuator(TABLE1, I_g=0.0789)  # gear inertia split out of I_m

#: (plant, model inside the DOB)
PLANTS = {
    "table1": (LUMPED, LUMPED),
    "d_gl=5": (DAMPED, DAMPED),
    "three_body": (THREE_BODY, LUMPED),
}
FILTERS = {"butterworth2": BUTTERWORTH2, "binomial3": QFilter(kind="binomial", order=3)}
DESIGNS = {
    "hinf": Design(Kp=3.0, Kd=0.019, wc=105.4),  # report: previous H-infinity design
    "report_opt": Design(Kp=10.25, Kd=0.0365, wc=596.34),  # report: its optimum
}
LOADS = {
    "nominal": None,
    "I_l=0.04": Load(I_l=0.04),
    "I_l=10": Load(I_l=10.0),
    "d_l=3": Load(I_l=0.5, d_l=3.0),
}


def _spec(plant: str, filt: str) -> LoopSpec:
    act, nom = PLANTS[plant]
    return LoopSpec(act, nom, FILTERS[filt])


@functools.cache
def _casadi(spec: LoopSpec, name: str, nominal: bool):
    return casadi_map(spec, name, nominal=nominal)


def _casadi_response(spec: LoopSpec, name: str, design: Design, load: Load | None) -> np.ndarray:
    ld = load if load is not None else Load(I_l=1.0)  # unused for nominal maps
    re, im = _casadi(spec, name, load is None)(OMEGA, design.Kp, design.Kd, design.wc, ld.I_l, ld.d_l)
    return np.asarray(re).ravel() + 1j * np.asarray(im).ravel()


def _worst(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """Largest ``|a - b| / max(|a|, |b|)`` and the frequency where it occurs."""
    err = np.abs(a - b) / np.maximum(np.abs(a), np.abs(b))
    k = int(np.argmax(err))
    return float(err[k]), float(OMEGA[k])


scenario = pytest.mark.parametrize(
    ("plant", "filt", "design", "load"),
    [
        pytest.param(p, f, d, ld, id=f"{p}-{f}-{d}-{ld}")
        for p in PLANTS
        for f in FILTERS
        for d in DESIGNS
        for ld in LOADS
    ],
)


@scenario
@pytest.mark.parametrize("name", MAPS)
def test_maps_match_numpy_and_casadi(name: str, plant: str, filt: str, design: str, load: str):
    spec, des, ld = _spec(plant, filt), DESIGNS[design], LOADS[load]
    got = systems.map_response(spec, name, des, OMEGA, ld)
    assert got.shape == OMEGA.shape
    for label, want in (
        ("numpy", frequency_response(spec, name, des, OMEGA, ld)),
        ("casadi", _casadi_response(spec, name, des, ld)),
    ):
        err, where = _worst(got, want)
        assert err <= RTOL, f"{name} vs {label}: relative error {err:.2e} at {where:.4g} rad/s"


def test_nominal_transparency_of_three_body_spec_is_the_nominal_loop():
    spec, des = _spec("three_body", "butterworth2"), DESIGNS["hinf"]
    got = systems.map_response(spec, "H_qly", des, OMEGA, None)
    err, _ = _worst(got, frequency_response(spec, "H_qly", des, OMEGA, None))
    assert err <= RTOL


def _assert_same_poles(p: np.ndarray, q: np.ndarray, rtol: float = 1e-6) -> None:
    """Equal as sets: best one-to-one pairing, relative to ``max(|p|, |q|, 1 rad/s)``.

    A k-fold root is only determined to about eps**(1/k) by any method (the
    nominal loop with a binomial Q has the triple root -wc: both eig and
    np.roots scatter it by ~5e-5 relative), so a pair that misses ``rtol``
    passes only if it sits in a cluster whose *mean* (well conditioned) matches.
    """
    rows, cols = linear_sum_assignment(np.abs(p[:, None] - q[None, :]))
    a, b = p[rows], q[cols]
    scale = np.maximum.reduce([np.abs(a), np.abs(b), np.ones(a.shape)])
    for i in np.flatnonzero(np.abs(a - b) > rtol * scale):
        members = np.abs(a - a[i]) <= 1e-3 * scale[i]
        assert members.sum() >= 2, f"simple pole {a[i]} vs root {b[i]}"
        err = abs(a[members].mean() - b[members].mean()) / scale[i]
        assert err <= rtol, f"cluster of {members.sum()} at {a[i]}: means differ by {err:.1e}"


@scenario
def test_poles_are_roots_of_the_characteristic_polynomial(plant, filt, design, load):
    spec, des, ld = _spec(plant, filt), DESIGNS[design], LOADS[load]
    poles = systems.closed_loop_poles(spec, des, ld)
    roots = np.roots(characteristic_polynomial(spec, des, ld))
    assert poles.size == roots.size  # every block minimal: no extra states
    _assert_same_poles(poles, roots)


def _degree(p) -> int:
    return len(real_coeffs(p)) - 1


def _expected_order(act: Actuator, nominal: Actuator, filt: QFilter, loaded: bool) -> int:
    """Plant states (+ 1 for the load) + filter order + deg num(P_n)."""
    plant = act if loaded else nominal
    return _degree(plant.den) + int(loaded) + filt.order + _degree(nominal.torque_num)


@pytest.mark.parametrize("plant", PLANTS)
@pytest.mark.parametrize("filt", FILTERS)
def test_pole_counts(plant: str, filt: str):
    spec, des = _spec(plant, filt), DESIGNS["hinf"]
    nominal = systems.closed_loop_poles(spec, des, None).size
    loaded = systems.closed_loop_poles(spec, des, Load(I_l=0.04)).size
    assert nominal == _expected_order(spec.actuator, spec.nominal, spec.filt, loaded=False)
    assert loaded == _expected_order(spec.actuator, spec.nominal, spec.filt, loaded=True)


def test_pole_counts_table1_by_hand():
    # a(s) cubic, Butterworth Q of order 2, num(P_n) = k_b (d_mg s + k_g) of degree 1
    spec, des = _spec("table1", "butterworth2"), DESIGNS["hinf"]
    assert systems.closed_loop_poles(spec, des, None).size == 3 + 2 + 1
    assert systems.closed_loop_poles(spec, des, Load(I_l=0.04)).size == 3 + 1 + 2 + 1


@scenario
def test_origin_pole_only_for_a_free_load(plant, filt, design, load):
    # formulation.md section 3: the DOB integrator cancels the free load's zero
    ld = LOADS[load]
    poles = systems.closed_loop_poles(_spec(plant, filt), DESIGNS[design], ld)
    at_origin = np.abs(poles) <= 1e-9 * np.abs(poles).max()
    free = ld is not None and ld.d_l == 0.0
    assert int(at_origin.sum()) == (1 if free else 0)


def _direct_loop(act: Actuator, design: Design, load: Load) -> ct.StateSpace:
    """The closed loop by plain control.interconnect, the PD reading ydot_m directly."""
    spec = LoopSpec(act, act, BUTTERWORTH2)
    blocks = [
        systems.actuator_block(act),
        systems.load_block(load),
        systems.pd_block(spec, design),
        systems.dob_block(spec, design.wc),
        ct.summing_junction(["u_c", "-dhat"], "u", name="u_sum"),
        ct.summing_junction(["u", "d"], "tau_m", name="tau_m_sum"),
        ct.summing_junction(["tau", "n"], "y_m", name="y_sum"),
        ct.summing_junction(["tau_dot", "n_dot"], "ydot_m", name="ydot_sum"),
    ]
    return ct.interconnect(
        blocks, inplist=["pd.r", "tau_m_sum.d", "y_sum.n", "ydot_sum.n_dot"],
        inputs=["r", "d", "n", "n_dot"], outlist=["actuator.tau", "u_sum.u"], outputs=["y", "u"],
    )


def test_interconnect_alone_rejects_the_algebraic_loop():
    # d_gl > 0 and K_d > 0: tau_m -> tau_dot -> u_c -> u -> tau_m has no dynamics
    with pytest.raises(RuntimeError, match="algebraic loop"):
        _direct_loop(DAMPED, DESIGNS["hinf"], Load(I_l=0.04))


def _balanced(sys: ct.StateSpace) -> ct.StateSpace:
    """Exact power-of-two state scaling (plain interconnect leaves ``A`` badly scaled)."""
    _, (sc, _) = matrix_balance(sys.A, permute=False, separate=True)
    return ct.ss(
        sys.A * sc[None, :] / sc[:, None], sys.B / sc[:, None], sys.C * sc[None, :], sys.D,
        inputs=sys.input_labels, outputs=sys.output_labels,
    )


def test_lft_closure_equals_plain_interconnect_without_algebraic_loop():
    des, ld = DESIGNS["report_opt"], Load(I_l=0.04)
    direct = _balanced(_direct_loop(LUMPED, des, ld))
    ours = systems.closed_loop(LoopSpec(LUMPED, LUMPED, BUTTERWORTH2), des, ld)
    s = 1j * OMEGA
    for out in ("y", "u"):
        for inp in ("r", "d", "n", "n_dot"):
            a, b = ours[out, inp](s), direct[out, inp](s)
            err, where = _worst(a, b)
            assert err <= RTOL, f"{inp}->{out}: {err:.2e} at {where:.4g} rad/s"


def test_closed_loop_signals():
    spec, des = _spec("d_gl=5", "butterworth2"), DESIGNS["hinf"]
    sys = systems.closed_loop(spec, des, Load(I_l=0.04))
    assert sys.input_labels == ["r", "d", "n", "n_dot"]
    assert sys.output_labels == ["y", "u"]
    tr = systems.transparency_loop(spec, des)
    assert tr.input_labels == ["q_l_dot", "q_l_ddot"] and tr.output_labels == ["y"]
    lg = systems.loop_gain_system(spec, des, None)
    assert lg.input_labels == ["tau_m"] and lg.output_labels == ["u_return"]


@pytest.mark.parametrize("load", ["I_l=0.04", "d_l=3"])
def test_loop_gain_is_consistent_with_the_closed_loop(load: str):
    # two diagrams, one identity: 1 + L = D / (1 - Q) = H_ry / (H_dy H_ru)
    spec, des, ld = _spec("three_body", "binomial3"), DESIGNS["report_opt"], LOADS[load]
    L, h_ry, h_dy, h_ru = (
        systems.map_response(spec, name, des, OMEGA, ld) for name in ("L", "H_ry", "H_dy", "H_ru")
    )
    err, where = _worst(1.0 + L, h_ry / (h_dy * h_ru))
    assert err <= RTOL, f"{err:.2e} at {where:.4g} rad/s"


def test_realise_rate_output():
    den = [1.0, 2.0, 5.0]
    sys = systems.realise(
        [[1.0, 3.0], [2.0, 0.0, 1.0]], den, ["u1", "u2"], "y",
        rate_output="ydot", rate_inputs=[None, "u2dot"],
    )
    assert sys.nstates == 2
    assert sys.input_labels == ["u1", "u2", "u2dot"] and sys.output_labels == ["y", "ydot"]
    s = 1j * np.array([0.3, 1.0, 7.0])
    g1 = np.polyval([1.0, 3.0], s) / np.polyval(den, s)
    g2 = np.polyval([2.0, 0.0, 1.0], s) / np.polyval(den, s)
    resp = sys(s)
    np.testing.assert_allclose(resp[0, 0], g1, rtol=1e-13)
    np.testing.assert_allclose(resp[0, 1], g2, rtol=1e-13)
    np.testing.assert_allclose(resp[1, 0], s * g1, rtol=1e-13)
    np.testing.assert_allclose(resp[1, 1], s * (g2 - 2.0), rtol=1e-13)  # D udot carries the rest
    np.testing.assert_allclose(resp[1, 2], 2.0 + 0.0 * s, rtol=1e-13)


def test_realise_rejects_improper_and_unnamed_feedthrough():
    with pytest.raises(ValueError, match="improper"):
        systems.realise([[1.0, 0.0, 0.0]], [1.0, 1.0], ["u"], "y")
    with pytest.raises(ValueError, match="feedthrough"):
        systems.realise([[1.0, 0.0]], [1.0, 1.0], ["u"], "y", rate_output="ydot", rate_inputs=[None])


def test_block_orders():
    spec, des = _spec("three_body", "binomial3"), DESIGNS["hinf"]
    assert systems.actuator_block(THREE_BODY).nstates == _degree(THREE_BODY.den) == 4
    assert systems.load_block(Load(I_l=0.04)).nstates == 1
    assert systems.dob_block(spec, des.wc).nstates == 3 + _degree(LUMPED.torque_num)
    assert systems.pd_block(spec, des).nstates == 0


def test_unknown_map_rejected():
    with pytest.raises(ValueError, match="unknown map"):
        systems.map_response(_spec("table1", "butterworth2"), "H_xy", DESIGNS["hinf"], OMEGA)
