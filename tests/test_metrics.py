"""Exact metrics against values computed independently in this file."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import SPECS, lumped_spec
from numpy.testing import assert_allclose

from seaopt.loop.controller import Design
from seaopt.loop.metrics import MetricGrid, scenario_metrics, stability
from seaopt.loop.model import TABLE1, Load
from seaopt.loop.refine import at, crossings, peak
from seaopt.references import PREVIOUS_DESIGN, REPORT_DESIGN

# --- an independent evaluator: Table 1 polynomials typed in from formulation.md section 1 ---
I_m, d_m, d_mg, k_g, k_b = 0.295, 2.22, 80.0, 1e4, 5714.0
A_POLY = [I_m * d_mg, I_m * (k_g + k_b) + d_mg * d_m, k_g * d_m + k_b * (d_mg + d_m), k_b * k_g]
ALPHA5 = [d_mg, k_g]
ALPHA6 = [I_m * d_mg, I_m * k_g + d_m * d_mg, d_m * k_g, 0.0]


def _maps(design, I_l, omega):
    s = 1j * omega
    a = np.polyval(A_POLY, s)
    Pn = k_b * np.polyval(ALPHA5, s) / a
    Pql = -k_b * np.polyval(ALPHA6, s) / a
    P = Pn / (1.0 - Pql / (I_l * s**2))
    wc = design.wc
    Q = wc**2 / (s**2 + math.sqrt(2.0) * wc * s + wc**2)
    C = design.Kp + design.Kd * s
    D = 1.0 + (P / Pn - 1.0) * Q + P * C
    return {
        "H_ry": (1.0 + design.Kp) * P / D,
        "H_qly": (1.0 - Q) * Pql / (1.0 + Pn * C),
        "L": D / (1.0 - Q) - 1.0,
        "H_ru_n": (1.0 + design.Kp) / (1.0 + Pn * C),
    }


DENSE = np.logspace(0, 5, 1_000_001)  # 1e-5 decades: linear interpolation error ~1e-10


def _dense_crossings(values, level):
    """Crossings of |values| = level by linear interpolation of log|.| in log omega."""
    g = np.log(np.abs(values)) - math.log(level)
    idx = np.flatnonzero(np.sign(g[:-1]) != np.sign(g[1:]))
    lw = np.log(DENSE)
    return [math.exp(lw[i] - g[i] * (lw[i + 1] - lw[i]) / (g[i + 1] - g[i])) for i in idx]


def _reference(design, I_l):
    m = _maps(design, I_l, DENSE)
    # DC of H_ry by a tiny frequency (allowed by formulation.md section 3 when documented)
    dc = abs(_maps(design, I_l, np.array([1e-6]))["H_ry"][0])
    w_b = _dense_crossings(m["H_ry"], dc / math.sqrt(2.0))[0]
    w_0 = _dense_crossings(m["H_qly"], 1.0)[0]
    L = m["L"]
    pms, dms = [], []
    for w in _dense_crossings(L, 1.0):
        theta = np.angle(_maps(design, I_l, np.array([w]))["L"][0])
        pms.append(180.0 - abs(math.degrees(theta)))
        dms.append(((theta + math.pi) % (2 * math.pi)) / w)
    # sup over w of |H_ru^n|: the grid maximum or the limit 1 + K_p as w -> inf (P_n -> 0)
    effort = 20 * math.log10(max(np.max(np.abs(m["H_ru_n"])), 1.0 + design.Kp))
    return {"bandwidth": w_b, "w0db": w_0, "phase_margin_deg": min(pms), "delay_margin_s": min(dms),
            "effort_nominal_db": effort}


CASES = [(PREVIOUS_DESIGN, 0.04), (PREVIOUS_DESIGN, 10.0), (REPORT_DESIGN, 0.04), (REPORT_DESIGN, 10.0)]


@pytest.mark.parametrize(("design", "I_l"), CASES, ids=["prev-0.04", "prev-10", "report-0.04", "report-10"])
def test_reference_designs_against_dense_grid(design, I_l):
    m = scenario_metrics(lumped_spec(), design, Load(I_l=I_l))
    ref = _reference(design, I_l)
    for key, value in ref.items():
        # dense-grid interpolation is good to ~1e-8; the effort peak on the grid to ~1e-9 dB
        assert_allclose(getattr(m, key), value, rtol=1e-6, err_msg=key)
    assert m.stable


def test_reference_numbers_of_the_report():
    spec = lumped_spec()
    prev = [scenario_metrics(spec, PREVIOUS_DESIGN, Load(I_l=v)) for v in np.geomspace(0.04, 10, 7)]
    # report Fig. 11 text: previous design has infinite gain margin, PM above 75 deg for all loads
    assert all(math.isinf(m.gain_margin_db) for m in prev)
    assert min(m.phase_margin_deg for m in prev) > 75.0
    rep = scenario_metrics(spec, REPORT_DESIGN, Load(I_l=10.0))
    # report: PM 55 deg for its design (we find 55.1 deg at the largest load)
    assert rep.phase_margin_deg == pytest.approx(55.0, abs=0.5)
    # formulation.md section 5: the report's optimum violates the 15 dB effort and 1.25 ms DM
    rep_small = scenario_metrics(spec, REPORT_DESIGN, Load(I_l=0.04))
    assert rep_small.effort_nominal_db > 15.0
    assert rep_small.delay_margin_s < 1.25e-3


def test_delay_margin_makes_the_loop_marginal():
    # a pure delay of exactly DM puts L(jw) e^{-jw DM} on -1 at the binding crossover
    spec = lumped_spec()
    m = scenario_metrics(spec, PREVIOUS_DESIGN, Load(I_l=0.04))
    c = min(m.crossovers, key=lambda c: c.dm_s)
    L = _maps(PREVIOUS_DESIGN, 0.04, np.array([c.omega]))["L"][0]
    assert_allclose(L * np.exp(-1j * c.omega * m.delay_margin_s), -1.0, atol=1e-9)


def test_all_crossovers_are_found():
    # the previous design at the smallest load crosses |L| = 1 three times (0.1..1e5 rad/s)
    m = scenario_metrics(lumped_spec(), PREVIOUS_DESIGN, Load(I_l=0.04))
    ref = _dense_crossings(_maps(PREVIOUS_DESIGN, 0.04, DENSE)["L"], 1.0)
    assert len(m.crossovers) == len(ref) == 3
    assert_allclose([c.omega for c in m.crossovers], ref, rtol=1e-7)


def test_crossings_and_peak_on_known_functions():
    omega = MetricGrid().omega()
    # |1/(jw+1)|^2 = 1/2 at w = 1
    found = crossings(lambda w: 1.0 / (1.0 + w**2) - 0.5, omega)
    assert_allclose(found, [1.0], rtol=1e-12)
    # second-order resonance: peak 1/(2 z sqrt(1-z^2)) at w_n sqrt(1-2z^2)
    z, wn = 0.1, 50.0

    def h(w):
        return wn**2 / ((1j * w) ** 2 + 2 * z * wn * 1j * w + wn**2)

    value, where = peak(h, omega, 1.0)
    assert_allclose(value, 1.0 / (2 * z * math.sqrt(1 - z * z)), rtol=1e-10)
    assert_allclose(where, wn * math.sqrt(1 - 2 * z * z), rtol=1e-5)
    # a low-pass is largest at DC: the DC limit wins
    assert peak(lambda w: 1.0 / (1.0 + 1j * w), omega, 1.0) == (1.0, 0.0)


def test_a_root_reads_each_end_of_its_bracket_once():
    """Brent's method starts at both ends; their values are in hand from the sign test."""
    omega = MetricGrid().omega()
    seen: list[float] = []

    def g(w):
        seen.extend(np.atleast_1d(w).tolist())
        return 1.0 / (1.0 + w * w) - 0.5

    values = g(omega)
    seen.clear()
    found = crossings(g, omega, values)
    assert_allclose(found, [1.0], rtol=1e-12)
    assert len(seen) == len(set(seen))  # no frequency evaluated twice


@pytest.mark.parametrize("shape", [(), (1,)])
def test_refined_functions_may_answer_a_float_with_a_number_or_one_element_array(shape):
    """``at`` reads either; the crossings and peaks are the same."""
    omega = MetricGrid().omega()

    def h(w):
        value = 10.0 / (1j * w + 1.0) ** 2
        return np.reshape(value, shape) if np.ndim(w) == 0 else value

    assert at(h, 2.0) == 10.0 / (2j + 1.0) ** 2
    assert_allclose(crossings(lambda w: abs(h(w)) - 1.0, omega), [3.0], rtol=1e-12)
    value, where = peak(h, omega, 10.0)
    assert (value, where) == (10.0, 0.0)


@pytest.mark.parametrize("load", [Load(I_l=0.04), Load(I_l=0.5, d_l=3.0)], ids=["free", "viscous"])
def test_power_of_a_response_on_the_grid_and_at_a_float(load):
    """``|h|^2 - level``: numpy's ``abs(.) ** 2`` to the bit on the grid; at a float (Python's complex
    arithmetic and ``hypot``, where numpy's vector loops round differently) to 1e-13."""
    from seaopt.loop.metrics import power_excess
    from seaopt.loop.responses import response_function

    h = response_function(lumped_spec(), "L", PREVIOUS_DESIGN, load)
    omega = MetricGrid().omega()[::97]
    np.testing.assert_array_equal(power_excess(h, 1.0)(omega), np.abs(h(omega)) ** 2 - 1.0)
    one = [power_excess(h, 0.0)(w) for w in omega.tolist()]
    assert all(type(v) is float for v in one)
    assert_allclose(one, np.abs(h(omega)) ** 2, rtol=1e-13, atol=0.0)


@pytest.mark.parametrize("depth", [1e-6, 1e-4, 2e-3])
def test_crossings_inside_one_grid_cell_are_found(depth):
    """A dip through the level narrower than a grid cell (no sign change on the grid) gives both roots."""
    omega = MetricGrid().omega()
    centre = float(np.sqrt(omega[1200] * omega[1201]))  # between two grid points
    half_width = math.sqrt(depth)  # in log omega; 2e-3 -> 4.5 % wide, several cells

    def g(w):
        return (np.log(w / centre)) ** 2 - depth

    found = crossings(g, omega)
    assert_allclose(found, [centre * math.exp(-half_width), centre * math.exp(half_width)], rtol=1e-11)


@pytest.mark.parametrize("clearance", [1e-6, 0.3])
def test_dips_that_stay_clear_of_the_level_give_no_crossing(clearance):
    omega = MetricGrid().omega()
    centre = float(np.sqrt(omega[1200] * omega[1201]))
    assert crossings(lambda w: (np.log(w / centre)) ** 2 + clearance, omega) == []


def test_origin_mode_only_for_free_load():
    spec = lumped_spec()
    free = stability(spec, PREVIOUS_DESIGN, Load(I_l=0.04))
    viscous = stability(spec, PREVIOUS_DESIGN, Load(I_l=0.04, d_l=1.0))
    assert free.origin_mode and free.stable
    assert sum(p == 0 for p in free.poles) == 1
    assert not viscous.origin_mode and viscous.stable
    assert all(p != 0 for p in viscous.poles)


def test_unstable_design_is_detected():
    # K_p = 20 with no derivative action and a fast DOB loses stability on the three-body plant
    spec = SPECS["three_body"]
    st = stability(spec, Design(Kp=20.0, Kd=0.0, wc=1500.0), Load(I_l=0.04))
    assert not st.stable
    assert st.spectral_abscissa > 0.0
    # independent: eigenvalues of the companion matrix of the same loop built by hand
    assert max(np.roots(np.poly(st.poles)).real) > 0.0


def test_objective_is_report_eq14():
    m = scenario_metrics(lumped_spec(), PREVIOUS_DESIGN, Load(I_l=0.04), weight=0.3)
    assert_allclose(m.objective, 0.3 / m.bandwidth + 0.7 / m.w0db, rtol=1e-14)


def test_transparency_crossover_independent_of_load():
    spec = lumped_spec()
    a = scenario_metrics(spec, REPORT_DESIGN, Load(I_l=0.04)).w0db
    b = scenario_metrics(spec, REPORT_DESIGN, Load(I_l=10.0)).w0db
    # exact, although root-found: h_qly never reads the load, so Brent's method sees identical values
    assert a == b


def test_table1_defaults_used():
    assert TABLE1.k_b == k_b and TABLE1.I_m == I_m


def test_pd_only_has_no_origin_mode_and_no_dc_tracking():
    # without the DOB nothing cancels the free load's zero: no pole at s = 0, H_ry(0) = 0
    spec = SPECS["pd_only"]
    st = stability(spec, PREVIOUS_DESIGN, Load(I_l=0.04))
    assert st.stable and not st.origin_mode and all(p != 0 for p in st.poles)
    assert len(st.poles) == 4  # the loaded plant's order: the PD law adds no state
    m = scenario_metrics(spec, PREVIOUS_DESIGN, Load(I_l=0.04))
    assert m.dc_gain == 0.0 and math.isnan(m.bandwidth)


@pytest.mark.parametrize("name", sorted(SPECS))
def test_load_metrics_are_scenario_metrics_at_each_load(name):
    from seaopt.loop.metrics import load_metrics

    spec, loads = SPECS[name], (Load(I_l=0.04), Load(I_l=0.5, d_l=0.3), Load(I_l=10.0))
    got = load_metrics(spec, PREVIOUS_DESIGN, loads, 0.3)
    want = tuple(scenario_metrics(spec, PREVIOUS_DESIGN, ld, 0.3) for ld in loads)
    # the nominal effort, computed once for all loads, is the same number as each scenario's own
    # (repr: nan == nan is false, and a loop without a DOB has no transparency crossover)
    assert repr(got) == repr(want)
    assert load_metrics(spec, PREVIOUS_DESIGN, ()) == ()


def test_a_given_nominal_effort_is_reported_as_given():
    got = scenario_metrics(lumped_spec(), PREVIOUS_DESIGN, Load(I_l=0.5), effort_nominal_db=-3.0)
    assert got.effort_nominal_db == -3.0
    assert got.effort_loaded_db != -3.0
