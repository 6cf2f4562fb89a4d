"""Pole-placement goals (damping_min, decay_rate_min): exact metrics, the Hermite rows of the NLP, delay.

The generated tests of tests/test_goals.py cover the protocol (independent route, binding problem,
infeasible level, wrong metric); these check the pieces by hand and the NLP's rows against the exact
metric on random designs.
"""

from __future__ import annotations

import dataclasses
import math
from functools import cache

import casadi as ca
import numpy as np
import pytest
from conftest import SPECS, lumped_spec
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from seaopt import Design, Load, tune
from seaopt.errors import ValidationError
from seaopt.evaluate import evaluate
from seaopt.goals.poles import DampingMin, DecayRateMin
from seaopt.loop import poles as P
from seaopt.loop.characteristic import characteristic_coefficients, characteristic_polynomial
from seaopt.loop.controller import NO_DOB
from seaopt.loop.metrics import stability
from seaopt.loop.model import TABLE1
from seaopt.loop.systems import closed_loop_poles
from seaopt.problem import load_problem
from seaopt.tuning.solve import Tuner

PAPER = "problems/paper.toml"
PROPERTY = settings(derandomize=True, database=None, deadline=None, max_examples=300,
                    suppress_health_check=[HealthCheck.too_slow])


def _sin_cos(zeta: float) -> tuple:
    theta = math.asin(zeta)
    return (lambda k: math.cos(k * theta)), (lambda k: math.sin(k * theta))


# ----------------------------------------------------------------------------- by hand
@pytest.mark.parametrize("zeta, wn", [(0.3, 2.0), (0.707, 50.0), (0.05, 1e3)])
def test_second_order_pair_by_hand(zeta, wn):
    p = [1.0, 2 * zeta * wn, wn * wn]  # poles -zeta wn +- j wn sqrt(1 - zeta^2)
    poles = np.roots(p)
    assert_allclose(P.least_damping(poles), zeta, rtol=1e-12)
    assert_allclose(P.least_decay(poles), zeta * wn, rtol=1e-12)
    for level, holds in ((0.99 * zeta, True), (1.01 * zeta, False)):
        assert bool(min(P.damping_rows(p, *_sin_cos(level))) > 0.0) is holds
    for rate, holds in ((0.99 * zeta * wn, True), (1.01 * zeta * wn, False)):
        assert bool(min(P.decay_rows(p, rate)) > 0.0) is holds


def test_real_poles_have_damping_one_and_the_slowest_decides_the_decay():
    p = np.poly([-1.0, -10.0, -100.0])  # overdamped
    assert P.least_damping(np.roots(p)) == pytest.approx(1.0)
    assert P.least_decay(np.roots(p)) == pytest.approx(1.0)
    assert min(P.decay_rows(list(p), 0.999)) > 0.0 > min(P.decay_rows(list(p), 1.001))
    assert min(P.damping_rows(list(p), *_sin_cos(0.9999))) > 0.0


def test_a_pole_at_the_origin_counts_zero():
    assert P.least_damping(np.array([0.0, -1.0 + 1.0j, -1.0 - 1.0j])) == 0.0
    assert P.least_decay(np.array([0.0, -3.0])) == 0.0
    assert P.least_damping(np.array([1.0 + 1.0j, 1.0 - 1.0j])) == pytest.approx(-math.sqrt(0.5))
    assert P.least_damping(np.zeros(0)) == math.inf


def test_hermite_matrix_by_hand():
    # f = s + a: H = [2 Re a]; f = s^2 + a1 s + a0 (real): diag(2 a0 a1, 2 a1)
    Hr, Hi = P.hermite_matrix([1.0, 3.0], [0.0, -2.0])
    assert Hr == [[6.0]] and Hi == [[0.0]]
    Hr, Hi = P.hermite_matrix([1.0, 3.0, 5.0], [0.0, 0.0, 0.0])
    assert_allclose(np.array(Hr), [[30.0, 0.0], [0.0, 6.0]])
    # cubic: positive definite iff a0, a1, a2 > 0 and a2 a1 > a0 (Routh)
    for a2, a1, a0 in ((2.0, 3.0, 5.0), (2.0, 3.0, 7.0)):
        Hr, _ = P.hermite_matrix([1.0, a2, a1, a0], [0.0] * 4)
        assert bool(np.linalg.eigvalsh(np.array(Hr)).min() > 0.0) is (a2 * a1 > a0)


# ----------------------------------------------------------------------------- the loop's poles
@pytest.mark.parametrize("load", [Load(I_l=0.04), Load(I_l=10.0, d_l=0.5)], ids=["free", "viscous"])
def test_structural_origin_pole_is_left_out_as_stability_explains_it(spec, load):
    design = Design(Kp=4.0, Kd=0.02, wc=300.0)
    chi = characteristic_polynomial(spec, design, load)
    poles = P.minimal_poles(spec, design, load)
    st_ = stability(spec, design, load)
    dropped = 1 if (load.d_l == 0.0 and spec.filt.active) else 0
    assert poles.size == chi.size - 1 - dropped and np.all(poles != 0.0)
    assert int(np.count_nonzero(np.asarray(st_.poles) == 0.0)) == dropped
    assert P.least_decay(poles) == pytest.approx(-st_.spectral_abscissa, rel=1e-12)
    block = P.control_poles(spec, load, closed_loop_poles(spec, design, load))
    assert_allclose(P.least_damping(block), P.least_damping(poles), rtol=1e-8)
    assert_allclose(P.least_decay(block), P.least_decay(poles), rtol=1e-8)


def test_characteristic_coefficients_are_generic(spec):
    load, design = Load(I_l=0.3), Design(Kp=2.0, Kd=0.01, wc=200.0)
    chi = characteristic_polynomial(spec, design, load)
    arrays = characteristic_coefficients(spec, np.array([2.0, 5.0]), np.array([0.01, 0.03]),
                                         np.array([200.0, 50.0]), (0.3, 0.0))
    first = np.array([np.broadcast_to(c, (2,))[0] for c in arrays], dtype=float)
    assert_allclose(first[np.flatnonzero(first)[0]:], chi, rtol=1e-15)
    x = ca.SX.sym("x", 3)
    sym = characteristic_coefficients(spec, x[0], x[1], x[2], (0.3, 0.0))
    f = ca.Function("chi", [x], [ca.vertcat(*[ca.SX(c) for c in sym])])
    value = np.array(f([2.0, 0.01, 200.0])).ravel()
    assert_allclose(value[np.flatnonzero(value)[0]:], chi, rtol=1e-14)


def test_batch_poles_give_the_exact_metrics():
    spec = load_problem(PAPER).spec()
    rng = np.random.default_rng(0)
    Kp, Kd, wc = rng.uniform(0, 20, 30), rng.uniform(0, 0.2, 30), 10 ** rng.uniform(0, 3.2, 30)
    for load in (Load(I_l=0.04), Load(I_l=3.0, d_l=2.0)):
        batch = P.batch_poles(spec, Kp, Kd, wc, load)
        for i in range(Kp.size):
            exact = P.minimal_poles(spec, Design(Kp=Kp[i], Kd=Kd[i], wc=wc[i]), load)
            assert_allclose(P.least_damping(batch[i]), P.least_damping(exact), rtol=1e-9, atol=1e-12)
            assert_allclose(P.least_decay(batch[i]), P.least_decay(exact), rtol=1e-9, atol=1e-12)


# ----------------------------------------------------------------------------- the NLP rows
@cache
def _rows(spec_id: str, d_l: float) -> ca.Function:
    """The goals' NLP rows (their own ``conditions``) as a function of ``(Kp, Kd, wc, I_l, level)``."""
    Kp, Kd, wc, I_l, level = (ca.SX.sym(n) for n in ("Kp", "Kd", "wc", "I_l", "level"))
    p, _ = P.reduced_coefficients(SPECS[spec_id], Kp, Kd, wc, I_l, d_l)
    damping = ca.vertcat(*DampingMin(0.5).conditions(p, level))
    decay = ca.vertcat(*DecayRateMin(1.0).conditions(p, level))
    return ca.Function("rows", [Kp, Kd, wc, I_l, level], [damping, decay])


LOADS = st.sampled_from([0.0, 0.5, 20.0]).flatmap(
    lambda d_l: st.tuples(st.just(d_l), st.floats(-3.0, 2.0)))


@PROPERTY
@given(spec_id=st.sampled_from(sorted(SPECS)), load=LOADS, log_kp=st.floats(-2.0, 1.5),
       kd=st.floats(0.0, 0.2), log_wc=st.floats(0.0, 3.5), zeta=st.floats(0.0, 0.95),
       rate_share=st.floats(0.0, 1.5))
def test_the_rows_hold_iff_the_exact_requirement_holds(spec_id, load, log_kp, kd, log_wc, zeta, rate_share):
    d_l, log_il = load
    ld = Load(I_l=10 ** log_il, d_l=d_l)
    design = Design(Kp=10 ** log_kp, Kd=kd, wc=10 ** log_wc)
    poles = P.minimal_poles(SPECS[spec_id], design, ld)
    damping, decay = P.least_damping(poles), P.least_decay(poles)
    rate = rate_share * max(decay, 1e-3)  # levels on both sides of the design's own value
    rows_z, _ = _rows(spec_id, d_l)(design.Kp, kd, design.wc, ld.I_l, zeta)
    _, rows_a = _rows(spec_id, d_l)(design.Kp, kd, design.wc, ld.I_l, rate)
    for rows, value, level in ((rows_z, damping, zeta), (rows_a, decay, rate)):
        rows = np.array(rows).ravel()
        assert np.all(np.isfinite(rows))
        if np.all(rows >= P.HERMITE_MARGIN):  # the rows imply the requirement, strictly
            assert value > level
        if value > level + 1e-6 * max(level, 1.0):  # and (Hermite's theorem) are implied by it
            assert np.all(rows > 0.0)


def test_only_the_last_row_vanishes_at_the_boundary():
    # along w_c at the paper's K_p the least damping crosses 0.5 (a complex pair) and the least decay
    # rate 118 1/s (a complex pair) and 36 1/s (a real pole); every other row keeps its sign and size
    spec = load_problem(PAPER).spec()
    kd_of = Tuner().kd_of(load_problem(PAPER))

    def rows(kp: float, wc: float, damping: bool, level: float) -> np.ndarray:
        p, _ = P.reduced_coefficients(spec, kp, float(kd_of(np.array([kp]))[0]), wc, 0.04, 0.0)
        return np.array(P.damping_rows(p, *_sin_cos(level)) if damping else P.decay_rows(p, level))

    slices = ((4.6234, True, 0.5, (165.0, 181.0)), (4.6234, False, 118.0, (455.0, 475.0)),
              (3.0, False, 36.0, (100.0, 112.0)))
    for kp, damping, level, wcs in slices:
        before, after = (rows(kp, wc, damping, level) for wc in wcs)
        changed = np.flatnonzero(np.sign(before) != np.sign(after))
        assert changed.size == 1, (before, after)
        others = np.delete(np.stack([before, after]), changed, axis=1)
        assert np.all(others > 0.0) and np.all(np.abs(np.log(others[1] / others[0])) < math.log(2.0))


def test_the_level_is_a_parameter():
    base = load_problem(PAPER)
    tuner = Tuner()
    for levels, built in (({"damping_min": 0.4, "decay_rate_min": 10.0}, True),
                          ({"damping_min": 0.6, "decay_rate_min": 80.0}, False)):
        problem = dataclasses.replace(base, requirements=base.requirements.replace(**levels))
        assert tuner.nlp(problem)[1] is built


# ----------------------------------------------------------------------------- delay
@pytest.mark.parametrize("key", ["damping_min", "decay_rate_min"])
def test_a_loop_delay_is_refused_naming_both_keys(key):
    base = load_problem(PAPER)
    req = base.requirements.replace(**{key: 0.1})
    problem = dataclasses.replace(base, loop_delay_s=1e-4, requirements=req)
    with pytest.raises(ValidationError, match=rf"`requirements\.{key}` needs `controller\.loop_delay_s` = 0"):
        tune(problem)
    with pytest.raises(ValidationError, match="loop_delay_s"):
        evaluate(problem, Kp=3.0, wc=100.0, check=False)


def test_levels_outside_the_range_are_refused():
    with pytest.raises(ValidationError, match="requirements.damping_min"):
        DampingMin(1.0)
    with pytest.raises(ValidationError, match="requirements.decay_rate_min"):
        DecayRateMin(-1.0)


def test_a_pole_at_the_origin_of_every_design_is_a_row_of_its_own():
    # no DOB, a free load and no motor friction: chi(0) = k_b k_g d_m = 0 whatever the gains
    spec = lumped_spec(dataclasses.replace(TABLE1, d_m=0.0), filt=NO_DOB)
    p, at_origin = P.reduced_coefficients(spec, 3.0, 0.02, 1.0, 0.04, 0.0)
    assert at_origin == 1 and float(p[-1]) > 0.0
    poles = P.minimal_poles(spec, Design(Kp=3.0, Kd=0.02, wc=1.0), Load(I_l=0.04))
    assert P.least_decay(poles) == 0.0 and P.least_damping(poles) == 0.0
    base = load_problem(PAPER)
    problem = dataclasses.replace(base, plant=dataclasses.replace(base.plant, d_m=0.0), filt=NO_DOB,
                                  requirements=base.requirements.replace(decay_rate_min=1.0))
    result = tune(problem)
    assert result.status == "infeasible" and "decay_rate_min" in result.message


@pytest.mark.parametrize("name", sorted(SPECS))
@pytest.mark.parametrize("load", [None, Load(I_l=0.04), Load(I_l=0.5, d_l=0.3)],
                         ids=["nominal", "free", "viscous"])
def test_batch_stable_is_the_exact_verdict_design_by_design(name, load):
    from seaopt.loop.characteristic import batch_stable

    spec = dataclasses.replace(SPECS[name], delay=0.0)
    rng = np.random.default_rng(0)
    # exact zeros (K_p = 0 is on the guess grid), then log-uniform designs
    kp = np.concatenate([[0.0, 0.0, 20.0], 10.0 ** rng.uniform(-1.0, 3.0, 200)])
    kd = np.concatenate([[0.0, 0.02, 0.0], 10.0 ** rng.uniform(-5.0, 0.0, 200)])
    wc = np.concatenate([[1e-3, 100.0, 1500.0], 10.0 ** rng.uniform(0.0, 5.0, 200)])
    want = np.array([stability(spec, Design(Kp=a, Kd=b, wc=c), load).stable
                     for a, b, c in zip(kp, kd, wc, strict=True)])
    got = batch_stable(spec, kp, kd, wc, load)
    assert got.dtype == bool and got.shape == kp.shape
    assert np.array_equal(got, want)
    if name == "three_body" and load is not None:  # the loop the lumped plants never destabilise
        assert 20 < np.count_nonzero(~want) < 180  # both verdicts occur, so the comparison has teeth


def _from_roots(roots: np.ndarray) -> np.ndarray:
    return np.real(np.poly(roots))


_MAGNITUDE = st.floats(1e-3, 1e3)  # an actuator loop's poles span about six decades [rad/s]


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.sampled_from([-1.0, 1.0]), _MAGNITUDE, st.one_of(st.just(0.0), _MAGNITUDE)),
                min_size=1, max_size=5), st.floats(1e-6, 1e3))
def test_routh_agrees_with_the_roots_wherever_it_decides(signed, scale):
    from seaopt.loop.characteristic import routh_hurwitz

    pairs = [(sign * a, b) for sign, a, b in signed]
    # every root clear of the axis (relative to the largest), so rounding the coefficients keeps its side
    size = max(abs(complex(a, b)) for a, b in pairs)
    assume(all(abs(a) > 1e-6 * size for a, _ in pairs))
    roots = np.concatenate([[complex(a, b), complex(a, -b)] if b > 0.0 else [complex(a, 0.0)]
                            for a, b in pairs])
    c = np.stack([scale * _from_roots(roots), -scale * _from_roots(roots)])
    hurwitz, decided = routh_hurwitz(c)
    want = all(a < 0.0 for a, _ in pairs)
    for row in range(2):  # the sign of the leading coefficient does not matter
        if decided[row]:
            assert hurwitz[row] == want


@pytest.mark.parametrize(("roots", "want"), [
    ([-1.0, -2.0 + 3.0j, -2.0 - 3.0j], True),
    ([-1.0, 0.5 + 3.0j, 0.5 - 3.0j], False),
    ([-1.0, -2.0, -3.0, -4.0, -5.0, -6.0, -7.0], True),   # the guess's 7th degree
    ([-1.0, -2.0, -3.0, -4.0, -5.0, -6.0, 7.0], False),
    ([-1e-2, -1e4 + 1e5j, -1e4 - 1e5j, -3e3], True),      # an actuator's spread of scales
])
def test_routh_decides_clear_cases(roots, want):
    from seaopt.loop.characteristic import routh_hurwitz

    hurwitz, decided = routh_hurwitz(_from_roots(np.array(roots))[None, :])
    assert decided[0]
    assert hurwitz[0] == want


@pytest.mark.parametrize("damping", [0.0, 1e-13, -1e-13])
def test_routh_leaves_a_pole_on_the_axis_to_the_eigenvalues(damping):
    from seaopt.loop.characteristic import routh_hurwitz

    # (s^2 + 2 d s + 1)(s + 1): a pivot within rounding of zero, whose sign rounding may have set
    c = np.polymul([1.0, 2.0 * damping, 1.0], [1.0, 1.0])[None, :]
    hurwitz, decided = routh_hurwitz(c)
    assert not decided[0]
    assert not hurwitz[0]  # never claimed stable without a decision


def test_batch_stable_decides_marginal_rows_by_their_roots(monkeypatch):
    from seaopt.loop import characteristic as ch

    spec = dataclasses.replace(SPECS[sorted(SPECS)[0]], delay=0.0)
    kp, kd, wc = np.array([5.0, 12.0]), np.array([0.02, 0.03]), np.array([100.0, 400.0])
    load = Load(I_l=0.5, d_l=0.3)
    want = ch.batch_stable(spec, kp, kd, wc, load)
    # Routh undecided everywhere: the companion eigenvalues give the same verdicts
    def nothing(c):
        return np.zeros(c.shape[0], bool), np.zeros(c.shape[0], bool)

    monkeypatch.setattr(ch, "routh_hurwitz", nothing)
    calls = []
    original = ch.companion_roots
    monkeypatch.setattr(ch, "companion_roots", lambda c: calls.append(c.shape[0]) or original(c))
    assert np.array_equal(ch.batch_stable(spec, kp, kd, wc, load), want)
    assert calls == [2]
