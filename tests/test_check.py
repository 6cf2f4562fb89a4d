"""The python-control cross-check: agreement on good metrics, disagreement on wrong ones."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from conftest import SPECS
from numpy.testing import assert_allclose

from seaopt.check import TOLERANCES, cross_check
from seaopt.goals import REGISTRY, Requirements
from seaopt.goals.control import DENSE, first_dense_crossing
from seaopt.loop.metrics import scenario_metrics
from seaopt.loop.model import Load
from seaopt.references import PREVIOUS_DESIGN, REPORT_DESIGN

LOADS = (Load(I_l=0.04), Load(I_l=10.0), Load(I_l=0.5, d_l=3.0))
#: every goal once (the loaded effort needs load friction, which LOADS[0] lacks: checked in test_goals)
LEVELS = {"gain_margin_db": 1.0, "dc_gain_min": 0.5, "peak_ry_max_db": 3.0, "peak_dy_max_db": 0.0,
          "peak_ny_max_db": 3.0, "sensitivity_peak_max_db": 3.0, "complementary_peak_max_db": 3.0,
          "noise_effort_peak_max_db": 60.0, "disk_margin_min": 0.5, "passive": True,
          "bound": [{"map": "H_dy", "omega": [1.0, 1e3], "db": [-30.0, -20.0]}]}
#: any goal not listed above at a level of 1 (clipped to its range)
GOALS = Requirements(**{**{cls.key: float(np.clip(1.0, *cls.bounds)) for cls in REGISTRY if cls.numeric},
                        **LEVELS}).goals


@pytest.mark.parametrize("design", [PREVIOUS_DESIGN, REPORT_DESIGN], ids=["previous", "report"])
def test_routes_agree(spec, design):
    metrics = tuple(scenario_metrics(spec, design, ld) for ld in LOADS)
    result = cross_check(spec, design, LOADS, metrics, GOALS)
    assert result.agrees, result.disagreements
    assert result.max_discrepancy <= 1.0
    assert {c.metric for c in result.comparisons} == set(TOLERANCES) | {g.key for g in GOALS}
    assert {g.key for g in GOALS} == {cls.key for cls in REGISTRY}


@pytest.mark.parametrize(
    ("field", "delta"),
    [("phase_margin_deg", 0.01), ("delay_margin_s", 1e-7), ("w0db", 0.01), ("effort_nominal_db", 1e-3)],
)
def test_a_wrong_metric_is_flagged(field, delta):
    spec = SPECS["table1"]
    load = Load(I_l=0.04)
    m = scenario_metrics(spec, PREVIOUS_DESIGN, load)
    wrong = dataclasses.replace(m, **{field: getattr(m, field) + delta})
    goals = Requirements(bandwidth_min=None).goals  # the metric the goal reads is the core's too
    result = cross_check(spec, PREVIOUS_DESIGN, (load,), (wrong,), goals)
    assert not result.agrees
    expected = {"phase_margin_deg": "phase_margin_deg", "delay_margin_s": "delay_margin_s", "w0db": "w0db",
                "effort_nominal_db": "effort_max_db"}[field]
    assert [c.metric for c in result.disagreements] == [expected]
    assert result.max_discrepancy > 1.0


def test_wrong_stability_verdict_is_flagged():
    spec = SPECS["table1"]
    load = Load(I_l=0.04)
    m = scenario_metrics(spec, PREVIOUS_DESIGN, load)
    fake = dataclasses.replace(m, stability=dataclasses.replace(m.stability, stable=False))
    result = cross_check(spec, PREVIOUS_DESIGN, (load,), (fake,))
    assert [c.metric for c in result.disagreements] == ["stable"]


@pytest.mark.parametrize("corner", [2e-3, 3.0, 4.4e4, 9e6])
def test_chunked_dense_crossing_is_the_whole_grid_one(corner):
    """The chunked scan stops early but brackets the whole grid's first crossing, then root-finds it."""
    def mag(w):
        return 1.0 / np.sqrt(1.0 + (w / corner) ** 2)

    level = 1.0 / math.sqrt(2.0)
    g = np.log(mag(DENSE)) - math.log(level)
    i = int(np.flatnonzero(np.sign(g[:-1]) != np.sign(g[1:]))[0])
    found = first_dense_crossing(mag, level)
    assert DENSE[i] <= found <= DENSE[i + 1]
    assert_allclose(found, corner, rtol=1e-12)  # Brent's method on mag itself, to ~1e-14


@pytest.mark.parametrize("zeta", [0.05, 0.3, 0.7])
def test_dense_crossing_is_root_found(zeta):
    """The python-control route's first crossing of a second-order magnitude is exact, not interpolated.

    ``|1/(s^2 + 2 zeta s + 1)|`` falls through ``1/sqrt(2)`` of its DC value at the known
    ``w^2 = 1 - 2 zeta^2 + sqrt((1 - 2 zeta^2)^2 + 1)``; log-log interpolation on the dense grid
    alone misses it by ~1e-7 (relative), Brent's method does not.
    """
    def mag(w):
        return np.abs(1.0 / ((1j * w) ** 2 + 2 * zeta * 1j * w + 1.0))

    a = 1 - 2 * zeta**2
    assert_allclose(first_dense_crossing(mag, 2**-0.5), math.sqrt(a + math.sqrt(a * a + 1)), rtol=1e-12)


@pytest.mark.parametrize("locate_corner", [3.0, 30.0, None], ids=["right", "wrong", "no-crossing"])
def test_a_located_crossing_is_kept_only_where_mag_confirms_it(locate_corner):
    """``locate`` only places the bracket: a wrong one (or none) falls back to scanning ``mag`` itself."""
    calls = []

    def mag(w):
        calls.append(np.size(w))
        return 1.0 / np.sqrt(1.0 + (w / 3.0) ** 2)

    def locate(w):
        if locate_corner is None:
            return np.full(np.shape(w), 2.0)
        return 1.0 / np.sqrt(1.0 + (w / locate_corner) ** 2)

    found = first_dense_crossing(mag, 2**-0.5, locate=locate)
    assert_allclose(found, 3.0, rtol=1e-12)
    # a right bracket costs mag a few points; a wrong one costs the chunked scan of mag as well
    assert (max(calls) == 1) == (locate_corner == 3.0)


def test_a_located_maximum_is_valued_by_f_not_by_locate():
    from seaopt.goals.control import refined_max

    def f(w):
        return 1.0 / np.abs((1j * w) ** 2 + 0.2j * w + 1.0)  # peak ~5.025 near 1 rad/s

    assert_allclose(refined_max(f, DENSE, locate=lambda w: 2.0 * f(w)), refined_max(f, DENSE), rtol=1e-12)
    # a locate pointing at 100 rad/s gives f's largest value between that point's neighbours (f
    # falls there, so at the lower one, 0.58 % lower): a lower bound of the peak, which no
    # certificate passes
    at = int(np.argmin(np.abs(np.log(DENSE / 100.0))))
    away = refined_max(f, DENSE, locate=lambda w: -np.abs(np.log(w / 100.0)))
    assert_allclose(away, f(DENSE[at - 1 : at])[0], rtol=1e-3)


def _second_order(wn: float, zeta: float, d: float = 0.0):
    import control as ct

    return ct.ss(ct.tf([wn * wn], [1.0, 2.0 * zeta * wn, wn * wn]) + d, inputs="u", outputs="y")


@pytest.mark.parametrize("zeta", [0.05, 0.3, 0.9])
def test_hinf_norm_is_the_certified_peak(zeta):
    from seaopt.goals.control import _below, hinf_norm

    sys = _second_order(100.0, zeta)
    # sup |G| of a second-order lag: 1 / (2 zeta sqrt(1 - zeta^2)) below zeta = 1/sqrt(2), else 1 (at DC)
    want = 1.0 / (2.0 * zeta * math.sqrt(1.0 - zeta * zeta)) if zeta < 2 ** -0.5 else 1.0
    assert_allclose(hinf_norm(sys, "y", "u"), want, rtol=1e-9)
    assert _below(sys, want * (1.0 + 1e-6))  # the certificate holds just above the norm
    assert not _below(sys, want * (1.0 - 1e-6))  # and fails just below it


def test_hinf_norm_is_not_certified_short_of_a_sharp_peak():
    from seaopt.goals.control import _below, hinf_norm

    # zeta = 1e-6: the resonance is 2e-6 wide (relative), narrower than the scan's spacing of 5.8e-3,
    # and placed midway between two scan points. Whatever the refined search then reaches, a value
    # 1e-3 short of the peak must not pass the Hamiltonian test (there gamma crosses |G| twice, so
    # the Hamiltonian has imaginary eigenvalues), and the norm returned must see the peak.
    i = int(np.searchsorted(DENSE, 300.0))
    sys = _second_order(math.sqrt(DENSE[i] * DENSE[i + 1]), 1e-6)
    peak = 1.0 / (2e-6 * math.sqrt(1.0 - 1e-12))
    assert not _below(sys, 0.999 * peak)
    assert hinf_norm(sys, "y", "u") >= 0.99 * peak  # the scan points alone see 3e-4 of it


def test_hinf_norm_at_infinity_comes_from_the_bisection():
    import control as ct

    from seaopt.goals.control import hinf_norm

    # the supremum is the feedthrough, approached beyond the scan's range: no scan point certifies it
    sys = ct.ss(ct.tf([-1.0], [1e-8, 1.0]) + 2.0, inputs="u", outputs="y")  # |G| rises to 2 above 1e8 rad/s
    assert_allclose(hinf_norm(sys, "y", "u"), 2.0, rtol=2e-6)
