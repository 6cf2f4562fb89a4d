"""The python-control cross-check: agreement on good metrics, disagreement on wrong ones."""

from __future__ import annotations

import dataclasses

import pytest
from conftest import SPECS

from seaopt.check import TOLERANCES, cross_check
from seaopt.metrics import scenario_metrics
from seaopt.model import Load
from seaopt.references import PREVIOUS_DESIGN, REPORT_DESIGN

LOADS = (Load(I_l=0.04), Load(I_l=10.0), Load(I_l=0.5, d_l=3.0))


@pytest.mark.parametrize("design", [PREVIOUS_DESIGN, REPORT_DESIGN], ids=["previous", "report"])
def test_routes_agree(spec, design):
    metrics = tuple(scenario_metrics(spec, design, ld) for ld in LOADS)
    result = cross_check(spec, design, LOADS, metrics)
    assert result.agrees, result.disagreements
    assert result.max_discrepancy <= 1.0
    assert {c.metric for c in result.comparisons} == set(TOLERANCES)


@pytest.mark.parametrize(
    ("field", "delta"),
    [("phase_margin_deg", 0.01), ("delay_margin_s", 1e-7), ("bandwidth", 0.01), ("w0db", 0.01),
     ("effort_nominal_db", 1e-3), ("dc_gain", 1e-5)],
)
def test_a_wrong_metric_is_flagged(field, delta):
    spec = SPECS["table1"]
    load = Load(I_l=0.04)
    m = scenario_metrics(spec, PREVIOUS_DESIGN, load)
    wrong = dataclasses.replace(m, **{field: getattr(m, field) + delta})
    result = cross_check(spec, PREVIOUS_DESIGN, (load,), (wrong,))
    assert not result.agrees
    assert [c.metric for c in result.disagreements] == [field]
    assert result.max_discrepancy > 1.0


def test_wrong_stability_verdict_is_flagged():
    spec = SPECS["table1"]
    load = Load(I_l=0.04)
    m = scenario_metrics(spec, PREVIOUS_DESIGN, load)
    fake = dataclasses.replace(m, stability=dataclasses.replace(m.stability, stable=False))
    result = cross_check(spec, PREVIOUS_DESIGN, (load,), (fake,))
    assert [c.metric for c in result.disagreements] == ["stable"]
