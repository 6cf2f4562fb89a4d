"""Discrete controllers (seaopt.timedomain.discretize) against independent constructions.

The continuous controller is rebuilt here from its blocks (python-control
interconnection of C, Q P_n^-1 and Q, written from docs/formulation.md section 2
with numpy's own polynomial routines), and each discretisation is checked
against python-control's ``sample_system`` on that system, pointwise on the
unit circle.

Measured on the seaopt optimum (Kp = 4.6234, Kd = 0.02377, wc = 542.25, TABLE1
lumped spec, Ts = 0.25 ms, omega_d = 2 / Ts = 8000 rad/s), mean +- std of the
absolute error over 400 log-spaced points on 1 ... 0.9 pi / Ts rad/s
(``compare``), channels u/r | u/y_m:

    method           |dB| u/r           |dB| u/y_m       |deg| u/r         |deg| u/y_m
    zoh              0.068 +- 0.12      2.50 +- 2.81     0.51 +- 0.49      7.74 +- 9.83
    tustin           0.0064 +- 0.0093   0.169 +- 0.403   0.027 +- 0.041    1.02 +- 3.49
    tustin_prewarp   0.0137 +- 0.0058   0.173 +- 0.399   0.023 +- 0.029    1.03 +- 3.48
    matched          0.00035 +- 0.0011  0.031 +- 0.095   0.00033 +- 0.00075 2.58 +- 5.06
    backward_euler   0.108 +- 0.163     0.372 +- 0.753   0.63 +- 0.63      4.91 +- 8.02
    least_squares    0.0225 +- 0.0173   0.164 +- 0.367   0.132 +- 0.140    0.79 +- 0.77

The report found least squares the most accurate. Here that holds only for the
phase of the feedback channel u/y_m (and for its spread): in magnitude, matched
pole-zero is best on both channels. The unconstrained same-order least-squares
optimum wants an unstable pole near z = -1.3 to mimic the continuous phase near
Nyquist; reflected into the unit circle (what ``fit_discrete_tf`` does) the fit
loses most of its advantage. ``test_least_squares_on_the_controller`` pins
these findings.
"""

from __future__ import annotations

import math
import time

import control as ct
import numpy as np
import pytest
from conftest import ROOT, SPECS

from seaopt.errors import SeaoptError, ValidationError
from seaopt.loop.controller import NO_DOB, Design, QFilter
from seaopt.loop.model import TABLE1, lumped_actuator
from seaopt.loop.responses import LoopSpec
from seaopt.problem import load_problem
from seaopt.timedomain import discretize as dz

TS = 2.5e-4  # s, the module default (4 kHz)
OPT = Design(Kp=4.6234, Kd=0.02377, wc=542.25)  # seaopt optimum of problems/paper.toml
HINF = Design(Kp=3.0, Kd=0.019, wc=105.4)  # report: previous H-infinity design
PAPER = load_problem(ROOT / "problems" / "paper.toml").spec()
OMEGA = np.geomspace(1.0, 0.9 * math.pi / TS, 300)  # rad/s
SAMPLED = ("zoh", "tustin", "tustin_prewarp", "backward_euler")


def direct_response(spec: LoopSpec, d: Design, omega: np.ndarray, omega_d: float) -> np.ndarray:
    """u/r and u/y_m evaluated factor by factor at s = j omega (docs/formulation.md section 2)."""
    s = 1j * omega
    C = d.Kp + d.Kd * s / (1 + s / omega_d)
    if spec.filt.active:
        Q = np.polyval(spec.filt.num(d.wc), s) / np.polyval(spec.filt.den(d.wc), s)
        Pn = np.polyval(spec.nominal.torque_num, s) / np.polyval(spec.nominal.den, s)
        QPinv = Q / Pn
    else:
        Q = QPinv = np.zeros_like(s)
    lam = spec.nominal.den[-1] / spec.nominal.torque_num[-1]
    return np.vstack([(lam + d.Kp) / (1 - Q), -(C + QPinv) / (1 - Q)])


def _tf(num, den) -> ct.TransferFunction:
    return ct.tf(np.trim_zeros(np.asarray(num, float), "f"), np.trim_zeros(np.asarray(den, float), "f"))


def block_system(spec: LoopSpec, d: Design, omega_d: float) -> ct.StateSpace:
    """Continuous controller (r, y_m) -> u interconnected from its blocks in python-control."""
    c = ct.ss(_tf(np.polyadd([d.Kp / omega_d, d.Kp], [d.Kd, 0.0]), [1.0 / omega_d, 1.0]),
              inputs="y_m", outputs="cy", name="pd")
    qn, qd = spec.filt.num(d.wc), spec.filt.den(d.wc)
    pn, pd = spec.nominal.torque_num, spec.nominal.den
    dob_y = ct.ss(_tf(np.polymul(qn, pd), np.polymul(qd, pn)), inputs="y_m", outputs="qy", name="qpinv")
    dob_u = ct.ss(_tf(qn, qd), inputs="u", outputs="qu", name="q")
    ff = ct.ss(_tf([spec.lam + d.Kp], [1.0]), inputs="r", outputs="rr", name="ff")
    total = ct.summing_junction(inputs=["rr", "-cy", "-qy", "qu"], output="u")
    return ct.interconnect([c, dob_y, dob_u, ff, total], inplist=["r", "y_m"], outlist=["u"])


def discrete_response(sysd: ct.StateSpace, omega: np.ndarray, Ts: float) -> np.ndarray:
    return np.asarray(sysd(np.exp(1j * omega * Ts)))[0]  # (inputs, n_omega)


# --------------------------------------------------------------------------- continuous
@pytest.mark.parametrize("design", [OPT, HINF, Design(Kp=2.0, Kd=0.0, wc=300.0)], ids=["opt", "hinf", "Kd=0"])
@pytest.mark.parametrize("spec_id", list(SPECS))
def test_controller_response_matches_direct_formula(spec_id, design):
    spec = SPECS[spec_id]
    got = dz.controller_response(spec, design, OMEGA, 8000.0)
    np.testing.assert_allclose(got, direct_response(spec, design, OMEGA, 8000.0), rtol=1e-12)


def test_controller_tf_structure():
    nr, ny, den = dz.controller_tf(PAPER, OPT, 8000.0)
    assert len(nr) == len(ny) == len(den) == 5 and den[0] == 1.0
    assert den[-1] == 0.0  # the DOB's integrator, exactly
    # poles from the physics, not from the code: roll-off, P_n's zero -k_g/d_mg, 1 - Q = s (s + sqrt2 wc)
    expected = [-8000.0, -TABLE1.k_g / TABLE1.d_mg, -math.sqrt(2) * OPT.wc, 0.0]
    np.testing.assert_allclose(np.sort(np.roots(den).real), np.sort(expected), rtol=1e-12, atol=1e-9)
    nr, ny, den = dz.controller_tf(SPECS["pd_only"], OPT, 8000.0)
    assert len(den) == 2 and den[-1] != 0.0  # no DOB: only the roll-off pole, no integrator


# --------------------------------------------------------------------------- the scipy/python-control methods
@pytest.mark.parametrize("method", SAMPLED)
@pytest.mark.parametrize("spec_id", ["table1", "binomial3", "d_gl>0"])
def test_sampled_methods_match_python_control(spec_id, method):
    spec, wd = SPECS[spec_id], dz.default_omega_d(TS)
    ref_method = {"zoh": "zoh", "tustin": "bilinear", "tustin_prewarp": "bilinear",
                  "backward_euler": "backward_diff"}[method]
    prewarp = OPT.wc if method == "tustin_prewarp" else None
    sysd = ct.sample_system(block_system(spec, OPT, wd), TS, method=ref_method, prewarp_frequency=prewarp)
    got = dz.discretize(spec, OPT, TS, method).frequency_response(OMEGA)
    # measured max relative difference 9.4e-10 (binomial3, backward_euler), 1e-10 for table1: the
    # polynomial form in z^-1 loses digits to the roots clustered near z = 1 (the state-space
    # matrices of both routes agree to ~1e-11). Both routes go through LAPACK (expm, ss2tf's
    # eigenvalues), so that rounding is BLAS-dependent: 1.4e-9 with OPENBLAS_CORETYPE=Sandybridge
    np.testing.assert_allclose(got, discrete_response(sysd, OMEGA, TS), rtol=2e-8)


def test_block_system_is_the_continuous_controller():
    # the reference system itself: its response is the closed form
    sys = block_system(PAPER, OPT, 8000.0)
    ref = np.asarray(sys(1j * OMEGA))[0]
    np.testing.assert_allclose(ref, direct_response(PAPER, OPT, OMEGA, 8000.0), rtol=1e-9)


def test_prewarped_tustin_is_exact_at_wc():
    # at the prewarp frequency the bilinear map is exact: s = j wc <-> z = exp(j wc Ts)
    def exact_at(w: float, prewarp: float | None) -> bool:
        dc = dz.discretize(PAPER, OPT, TS, "tustin_prewarp", prewarp=prewarp)
        ref = dz.controller_response(PAPER, OPT, np.array([w]), dc.omega_d)
        return bool(np.allclose(dc.frequency_response(np.array([w])), ref, rtol=1e-12))

    assert exact_at(OPT.wc, None) and exact_at(3000.0, 3000.0)
    assert not exact_at(OPT.wc, 3000.0) and not exact_at(3000.0, None)


def test_tustin_of_the_default_roll_off_is_a_backward_difference():
    # module docstring: with omega_d = 2 / Ts the roll-off pole s = -2/Ts maps to z = 0
    dc = dz.discretize(PAPER, OPT, TS, "tustin")
    assert np.min(np.abs(dc.poles())) < 1e-9


# --------------------------------------------------------------------------- matched pole-zero
def _sorted(z: np.ndarray) -> np.ndarray:
    return z[np.lexsort((z.imag, z.real))]


def test_matched_maps_poles_to_exp_p_ts():
    # continuous poles from the physics (roll-off, P_n's zero, 1 - Q = s (s + sqrt2 wc)), not from the code
    p = np.array([-dz.default_omega_d(TS), -TABLE1.k_g / TABLE1.d_mg, -math.sqrt(2) * OPT.wc, 0.0])
    dc = dz.discretize(PAPER, OPT, TS, "matched")
    # poles() are np.roots of the z polynomial (LAPACK companion eigenvalues): three roots within 0.18 of
    # z = 1 have condition numbers up to 2e3, so eps x condition ~ 5e-13 (measured 2.7e-13 here; another
    # LAPACK/BLAS build rounds differently within that bound)
    np.testing.assert_allclose(_sorted(dc.poles()), _sorted(np.exp(p * TS)), rtol=1e-11)
    dc = dz.discretize(SPECS["pd_only"], OPT, TS, "matched")
    np.testing.assert_allclose(dc.poles(), [math.exp(-2.0)], rtol=1e-14)  # exp(-omega_d Ts), omega_d = 2/Ts


@pytest.mark.parametrize("spec_id", ["table1", "binomial3", "pd_only"])
def test_matched_maps_zeros_by_exp(spec_id):
    # polynomials, not roots: binomial3 has a triple zero, whose computed roots scatter by ~1e-5
    spec = SPECS[spec_id]
    dc = dz.discretize(spec, OPT, TS, "matched")
    nr, ny, den = dz.controller_tf(spec, OPT, dz.default_omega_d(TS))
    for cont, disc in ((den, dc.den), (nr, dc.num[0]), (ny, dc.num[1])):
        want = np.real(np.poly(np.exp(np.roots(cont) * TS)))  # all channels biproper: no zeros at infinity
        np.testing.assert_allclose(disc / disc[0], want, rtol=1e-9, atol=1e-12)


def test_matched_gain_is_matched_at_the_origin():
    w = np.array([1e-4])  # rad/s: s = j w and (z - 1) / Ts agree to O(w Ts)
    for spec in (PAPER, SPECS["pd_only"]):
        dc = dz.discretize(spec, OPT, TS, "matched")
        np.testing.assert_allclose(dc.frequency_response(w), dz.controller_response(spec, OPT, w, dc.omega_d),
                                   rtol=1e-6)


# --------------------------------------------------------------------------- least squares
@pytest.mark.parametrize("integrators", [0, 1])
def test_least_squares_recovers_a_known_discrete_system(integrators):
    Ts = 1e-3
    poles = [0.97, 0.8 + 0.15j, 0.8 - 0.15j, 0.1][: 4 - integrators] + [1.0] * integrators
    den = np.real(np.poly(poles))  # descending z == ascending z^-1 (equal degrees)
    num = np.array([[1.5, -2.0, 0.3, 0.4, -0.1], [-20.0, 35.0, -14.0, 0.5, 0.2]])
    omega = np.geomspace(0.5, 0.8 * math.pi / Ts, 200)
    zinv = np.exp(-1j * omega * Ts)
    target = np.vstack([np.polyval(b[::-1], zinv) for b in num]) / np.polyval(den[::-1], zinv)
    got_num, got_den = dz.fit_discrete_tf(omega, target, Ts, 4, integrators=integrators)
    np.testing.assert_allclose(got_den, den, rtol=1e-9, atol=1e-11)
    np.testing.assert_allclose(got_num, num, rtol=1e-9, atol=1e-10)


def test_least_squares_on_the_controller():
    errors = {e.method: e for e in dz.compare(PAPER, OPT, TS)}
    ls = errors["least_squares"]
    # the report's claim, channel u/y_m phase: least squares best (0.79 deg vs 1.02 tustin, 2.58 matched)
    assert np.argmin([e.phase_mean_deg[1] for e in errors.values()]) == list(errors).index("least_squares")
    assert ls.phase_std_deg[1] < min(e.phase_std_deg[1] for m, e in errors.items() if m != "least_squares")
    # ... but not in magnitude: matched pole-zero is best on both channels
    # (0.00035 / 0.031 dB against least squares' 0.0225 / 0.164 dB)
    for ch in range(2):
        assert min(errors, key=lambda m: errors[m].mag_mean_db[ch]) == "matched"
    assert ls.mag_mean_db[1] < errors["tustin"].mag_mean_db[1]  # 0.164 vs 0.169 dB: marginally ahead
    np.testing.assert_allclose(ls.mag_mean_db, [0.0225, 0.164], rtol=0.05)
    np.testing.assert_allclose(ls.phase_mean_deg, [0.132, 0.79], rtol=0.05)


def test_least_squares_reflects_the_unstable_pole():
    wd, band = dz.default_omega_d(TS), 0.8 * math.pi / TS
    omega = np.geomspace(band * 1e-4, band, 400)
    target = dz.controller_response(PAPER, OPT, omega, wd)
    _, den_free = dz.fit_discrete_tf(omega, target, TS, 4, integrators=1, stabilise=False)
    assert np.max(np.abs(np.roots(den_free))) > 1.2  # measured: z = -1.31
    dc = dz.discretize(PAPER, OPT, TS, "least_squares")
    assert np.max(np.abs(dc.poles())) < 1.0 + 1e-12 and dc.integrators == 1


def test_least_squares_reports_an_unstable_fit(monkeypatch):
    def unstable(omega, target, Ts, order, *, integrators=0, **_):
        den = np.convolve(np.real(np.poly([1.5] * (order - integrators))), [1.0, -1.0])
        return np.zeros((2, order + 1)), den

    monkeypatch.setattr(dz, "fit_discrete_tf", unstable)
    with pytest.raises(SeaoptError, match="unstable pole"):
        dz.discretize(PAPER, OPT, TS, "least_squares")


# --------------------------------------------------------------------------- all methods
def _low_frequency_errors(method: str, omega_d: float, steps: tuple[float, ...]) -> list[float]:
    omega = np.geomspace(1.0, 100.0, 50)  # rad/s
    ref = dz.controller_response(PAPER, OPT, omega, omega_d)
    return [
        float(np.max(np.abs(dz.discretize(PAPER, OPT, Ts, method, omega_d=omega_d).frequency_response(omega)
                            / ref - 1)))
        for Ts in steps
    ]


@pytest.mark.parametrize("method", dz.METHODS)
def test_converges_as_Ts_shrinks(method):
    # max |H_d / H_c - 1| on 1 ... 100 rad/s, fixed omega_d = 2000 rad/s, Ts = 0.4, 0.2, 0.1 ms (measured):
    #   zoh 6.0e-2 2.9e-2 1.4e-2 (O(omega_d Ts): ZOH scales the filtered derivative's gain by
    #   a / (1 - e^-a), a = omega_d Ts), backward_euler 2.3e-2 1.1e-2 5.7e-3, tustin 1.5e-4 3.8e-5
    #   9e-6, tustin_prewarp 4.3e-3 1.1e-3 2.7e-4, matched 2.1e-3 5.2e-4 1.3e-4,
    #   least_squares 1.9e-2 2.1e-3 7.2e-4 (it spreads its error over the whole band)
    errs = _low_frequency_errors(method, 2000.0, (4e-4, 2e-4, 1e-4))
    assert errs[2] < 0.7 * errs[1] < 0.7**2 * errs[0], errs
    assert errs[2] < 0.02


def test_least_squares_converges_eventually():
    # with omega_d = 4000 rad/s the least-squares error is not monotone in Ts (measured 1.8e-2,
    # 2.0e-2, 2.0e-2 at 0.4, 0.2, 0.1 ms; the fit trades low-frequency accuracy for the band's top),
    # then 5.6e-4, 2.0e-4 at 50 and 25 us
    errs = _low_frequency_errors("least_squares", 4000.0, (1e-4, 5e-5, 2.5e-5))
    assert errs[0] > 0.01 and errs[1] < 1e-3 and errs[2] < 5e-4, errs


@pytest.mark.parametrize("method", dz.METHODS)
def test_integrator_is_exact(method):
    dc = dz.discretize(PAPER, OPT, TS, method)
    assert dc.integrators == 1
    assert abs(np.polyval(dc.den, 1.0)) <= 1e-14 * np.abs(dc.den).sum()
    assert np.min(np.abs(dc.poles() - 1.0)) < 1e-9
    w = np.array([1e-6, 1e-5])  # |u / y_m| grows like 1 / omega towards z = 1
    mag = np.abs(dc.frequency_response(w)[1])
    np.testing.assert_allclose(mag[0] / mag[1], 10.0, rtol=1e-4)
    assert mag[0] > 1e8
    pd = dz.discretize(SPECS["pd_only"], OPT, TS, method)
    assert pd.integrators == 0 and abs(np.polyval(pd.den, 1.0)) > 0.1


@pytest.mark.parametrize("method", dz.METHODS)
def test_state_space_realises_the_polynomials(method):
    dc = dz.discretize(PAPER, OPT, TS, method)
    A, B, C, D = dc.state_space()
    assert A.shape == (dc.order, dc.order) and B.shape == (dc.order, 2) and D.shape == (1, 2)
    assert np.max(np.abs(np.linalg.eigvals(A))) <= 1.0 + 1e-9
    w = np.geomspace(1.0, 1e4, 20)
    eye = np.eye(dc.order)
    ss = np.array([(C @ np.linalg.solve(np.exp(1j * wk * TS) * eye - A, B) + D)[0] for wk in w]).T
    np.testing.assert_allclose(ss, dc.frequency_response(w), rtol=1e-8)
    # stepping = the realisation; a unit step on r against scipy-free recursion of the polynomials
    x, u = np.zeros(dc.order), []
    for _ in range(30):
        uk, x = dc.step(x, 1.0, 0.0)
        u.append(uk)
    b, a = dc.num[0], dc.den
    ref = []
    for k in range(30):
        acc = sum(b[i] for i in range(len(b)) if k - i >= 0)
        acc -= sum(a[i] * ref[k - i] for i in range(1, len(a)) if k - i >= 0)
        ref.append(acc)
    np.testing.assert_allclose(u, ref, rtol=1e-9, atol=1e-9)


def test_static_controller_and_arrays_are_frozen():
    dc = dz.discretize(SPECS["pd_only"], Design(Kp=2.0, Kd=0.0, wc=100.0), TS, "least_squares")
    assert dc.order == 0 and dc.num.ravel().tolist() == [3.0, -2.0]
    with pytest.raises(ValueError):
        dc.den[0] = 2.0


def test_compare_shapes_and_summary():
    errors = dz.compare(PAPER, OPT, TS, methods=("tustin", "matched"), omega=OMEGA)
    assert [e.method for e in errors] == ["tustin", "matched"]
    e = errors[0]
    assert e.mag_error_db.shape == e.phase_error_deg.shape == (2, OMEGA.size)
    assert e.mag_mean_db.shape == e.phase_max_deg.shape == (2,)
    assert np.all(e.mag_max_db >= e.mag_mean_db) and np.all(np.abs(e.phase_error_deg) <= 180.0)
    assert "u/y_m" in e.summary()


# --------------------------------------------------------------------------- validation
@pytest.mark.parametrize("Ts", [0.0, -1e-3, math.nan, math.inf, True, "1e-3"])
def test_bad_sample_time(Ts):
    with pytest.raises(ValidationError, match="`simulation.Ts` must be a positive"):
        dz.discretize(PAPER, OPT, Ts, "zoh")


def test_sample_time_above_the_dob_nyquist_limit():
    limit = math.pi / OPT.wc
    with pytest.raises(ValidationError, match=r"`simulation.Ts` must be < pi / w_c = 0.00579362 s"):
        dz.discretize(PAPER, OPT, 1.01 * limit, "zoh")
    with pytest.raises(ValidationError, match=r"pi / w_c"):
        dz.compare(PAPER, OPT, limit)


def test_bad_method_lists_the_allowed_ones():
    allowed = "'zoh', 'tustin', 'tustin_prewarp', 'matched', 'backward_euler', 'least_squares'"
    with pytest.raises(ValidationError, match=allowed):
        dz.discretize(PAPER, OPT, TS, "foh")


@pytest.mark.parametrize(
    ("method", "kwargs", "field"),
    [
        ("zoh", {"prewarp": 100.0}, "prewarp"),
        ("tustin", {"fit_order": 3}, "fit_order"),
        ("tustin_prewarp", {"prewarp": math.pi / TS}, "prewarp"),
        ("tustin_prewarp", {"prewarp": -1.0}, "prewarp"),
        ("least_squares", {"fit_order": 0}, "fit_order"),
        ("least_squares", {"fit_order": 2.0}, "fit_order"),
        ("least_squares", {"fit_band": 2 * math.pi / TS}, "fit_band"),
        ("matched", {"omega_d": 0.0}, "omega_d"),
        ("matched", {"omega_d": math.inf}, "omega_d"),
    ],
)
def test_bad_options(method, kwargs, field):
    with pytest.raises(ValidationError, match=f"`simulation.{field}`"):
        dz.discretize(PAPER, OPT, TS, method, **kwargs)


def test_compare_is_fast_and_orders_follow_the_filter():
    t0 = time.perf_counter()
    dz.compare(PAPER, OPT, TS)
    assert time.perf_counter() - t0 < 5.0  # measured 0.35 s
    act = lumped_actuator(TABLE1)
    for filt, order in ((QFilter(kind="binomial", order=3), 5), (NO_DOB, 1)):
        assert dz.discretize(LoopSpec(act, act, filt), OPT, TS, "least_squares").order == order


@pytest.mark.parametrize("omega_d", [0.0, -100.0, math.nan])
def test_controller_tf_rejects_a_bad_roll_off(omega_d):
    with pytest.raises(ValidationError, match="`simulation.omega_d`"):
        dz.controller_tf(PAPER, OPT, omega_d)
    _, ny, den = dz.controller_tf(PAPER, OPT, math.inf)  # the ideal derivative: improper, allowed
    assert den[0] == 0.0 and ny[0] == -OPT.Kd  # degree 4 over degree 3, padded to a common length
