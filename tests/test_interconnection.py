"""The robust-performance interconnection: M of the PD + DOB loop and of any LTI controller."""

from __future__ import annotations

import dataclasses
import math

import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose

from seaopt.errors import ValidationError
from seaopt.loop.controller import BUTTERWORTH2, NO_DOB, Design
from seaopt.loop.model import TABLE1, Load, lumped_actuator
from seaopt.loop.responses import LoopSpec, frequency_response
from seaopt.loop.systems import actuator_block, dob_block, pd_block
from seaopt.references import PREVIOUS_DESIGN, REPORT_DESIGN
from seaopt.robust.interconnection import (
    PerformanceWeight,
    controller_rp_matrix,
    nominal_factors,
    own_reference,
    robust_setup,
)
from seaopt.robust.uncertainty import DEFAULT_RANGE

ACT = lumped_actuator(TABLE1)
SPEC = LoopSpec(ACT, ACT, BUTTERWORTH2)
SETUP = robust_setup(ACT)
WEIGHT = SETUP.weight
DESIGNS = [PREVIOUS_DESIGN, REPORT_DESIGN, Design(Kp=0.5, Kd=0.01, wc=30.0)]


def _fu(M: np.ndarray, delta: np.ndarray) -> np.ndarray:
    return M[None, :, 1, 1] + M[None, :, 1, 0] * delta * M[None, :, 0, 1] / (1.0 - M[None, :, 0, 0] * delta)


@pytest.mark.parametrize("model", ["lft", "multiplicative"])
@pytest.mark.parametrize("design", DESIGNS)
@pytest.mark.parametrize("reference", [None, PREVIOUS_DESIGN])
@pytest.mark.parametrize("filt", [BUTTERWORTH2, NO_DOB])
def test_fu_of_each_load_is_its_weighted_tracking_error(model: str, design: Design, reference: Design | None,
                                                        filt: object) -> None:
    # F_u(M, Delta(I_l)) = W_e (H_ry(I_l) - W_f) exactly: the interconnection is the loaded loop
    spec = dataclasses.replace(SPEC, filt=filt)
    setup = dataclasses.replace(SETUP, reference=reference)
    w = np.geomspace(1e-2, 1e5, 200)
    loads = DEFAULT_RANGE.inertias(5)
    M = setup.matrix(spec, design, w, model)  # type: ignore[arg-type]
    Wf = own_reference(nominal_factors(spec, design, w)) if reference is None else \
        frequency_response(SPEC, "H_ry", reference, w, None)
    exact = np.array([SETUP.perf.response(w) * (frequency_response(spec, "H_ry", design, w, Load(I_l=i)) - Wf)
                      for i in loads])
    got = _fu(M, setup.deltas(ACT, loads, w, model))  # type: ignore[arg-type]
    assert_allclose(got, exact, rtol=1e-9, atol=1e-12 * np.max(np.abs(exact)))


@pytest.mark.parametrize("design", DESIGNS)
def test_multiplicative_entries_are_nominal_maps(design: Design) -> None:
    w = np.geomspace(1e-1, 1e5, 100)
    M = SETUP.matrix(SPEC, design, w, "multiplicative")
    W, We = WEIGHT.response(w), SETUP.perf.response(w)
    maps = {n: frequency_response(SPEC, n, design, w, None) for n in ("H_ny", "H_ru", "H_dy")}
    assert_allclose(M[:, 0, 0], W * maps["H_ny"], rtol=1e-11)
    assert_allclose(M[:, 0, 1], W * maps["H_ru"], rtol=1e-11)
    assert_allclose(M[:, 1, 0], We * maps["H_dy"], rtol=1e-11)
    assert_allclose(M[:, 1, 1], 0.0, atol=1e-12)


def _interconnection(design: Design) -> ct.StateSpace:
    """Nominal plant with an input injection ``w`` and the PD + DOB blocks, wired by name."""
    blocks = [
        actuator_block(ACT, load_input=False), pd_block(SPEC, design), dob_block(SPEC, design.wc),
        ct.summing_junction(["u_c", "-dhat"], "u", name="u_sum"),
        ct.summing_junction(["u", "w"], "tau_m", name="in_sum"),
    ]
    return ct.interconnect(
        blocks, connections=[["actuator.tau_m", "in_sum.tau_m"], ["pd.y_m", "actuator.tau"],
                             ["pd.ydot_m", "actuator.tau_dot"], ["dob.y_m", "actuator.tau"],
                             ["dob.u", "u_sum.u"], ["u_sum.u_c", "pd.u_c"], ["u_sum.dhat", "dob.dhat"],
                             ["in_sum.u", "u_sum.u"]],
        inplist=["in_sum.w", "pd.r"], inputs=["w", "r"],
        outlist=["u_sum.u", "actuator.tau"], outputs=["u", "y"],
    )


@pytest.mark.parametrize("design", DESIGNS)
def test_multiplicative_matrix_matches_python_control_interconnection(design: Design) -> None:
    w = np.geomspace(1e-1, 1e4, 80)
    G = np.asarray(_interconnection(design)(1j * w))  # (outputs u, y) x (inputs w, r)
    W, We = WEIGHT.response(w), SETUP.perf.response(w)
    Wf = frequency_response(SPEC, "H_ry", design, w, None)
    expected = np.stack([np.stack([W * G[0, 0], W * G[0, 1]], -1),
                         np.stack([We * G[1, 0], We * (G[1, 1] - Wf)], -1)], -2)
    M = SETUP.matrix(SPEC, design, w, "multiplicative")
    assert_allclose(M, expected, rtol=1e-9, atol=1e-9 * np.max(np.abs(expected)))


@pytest.mark.parametrize("model", ["lft", "multiplicative"])
def test_controller_route_matches_pd_dob_route(model: str) -> None:
    # the PD + DOB law as a generic LTI controller u = K1 r + K2 y (an improper tf is fine on j omega)
    d = REPORT_DESIGN
    filt, nom = SPEC.filt, ACT
    c = [d.Kd, d.Kp]
    Nn, Dn, Nq, Dq, Sq = nom.torque_num, nom.den, filt.num(d.wc), filt.den(d.wc), filt.complement_num(d.wc)
    k1 = ct.tf(np.polymul([SPEC.lam + d.Kp], Dq), Sq)
    k2 = ct.tf(-np.polyadd(np.polymul(np.polymul(c, Nn), Dq), np.polymul(Nq, Dn)), np.polymul(Nn, Sq))
    K = ct.tf([[k1.num[0][0], k2.num[0][0]]], [[k1.den[0][0], k2.den[0][0]]])
    w = np.geomspace(1e-1, 1e4, 60)
    plant = SETUP.plant(ACT, w, model=model)  # type: ignore[arg-type]
    Wf = own_reference(nominal_factors(SPEC, d, w))
    expected = SETUP.matrix(SPEC, d, w, model)  # type: ignore[arg-type]
    # m22 vanishes for the multiplicative model with the own reference: compare it absolutely
    assert_allclose(controller_rp_matrix(K, plant, SETUP.perf, w, Wf), expected, rtol=1e-8, atol=1e-12)


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"dc_error": 0.0}, "dc_error"), ({"omega": -1.0}, "omega"),
    ({"dc_error": 3.0}, "dc_error"), ({"hf_error": math.nan}, "hf_error"),
])
def test_performance_weight_rejects_bad_values(kwargs: dict[str, float], field: str) -> None:
    with pytest.raises(ValidationError, match=field):
        PerformanceWeight(**kwargs)


def test_performance_weight_levels() -> None:
    pw = PerformanceWeight(dc_error=0.1, hf_error=2.0, omega=40.0)
    assert_allclose(np.abs(pw.response(np.array([1e-6, 1e9]))), [10.0, 0.5], rtol=1e-6)


def test_robust_setup_rejects_an_unknown_model() -> None:
    with pytest.raises(ValidationError, match="uncertainty.model"):
        robust_setup(ACT, model="additive")  # type: ignore[arg-type]
