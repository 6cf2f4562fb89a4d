"""The sensitivity goals' options and the disk margin against its definition."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from seaopt import Design, Load, load_problem
from seaopt.errors import SeaoptError
from seaopt.goals import Requirements
from seaopt.goals.context import Scenario
from seaopt.goals.control import ControlScenario
from seaopt.goals.sensitivity import DiskMargin, NoiseEffortPeak, SensitivityPeak
from seaopt.loop.metrics import scenario_metrics
from seaopt.loop.responses import frequency_response

SPEC = load_problem("problems/paper.toml").spec()
DESIGN = Design(Kp=10.0, Kd=0.036, wc=600.0)
DENSE = np.geomspace(1e-3, 1e7, 400001)


def _scenario(load: Load) -> Scenario:
    return Scenario(SPEC, DESIGN, load, scenario_metrics(SPEC, DESIGN, load))


@pytest.mark.parametrize("skew", [-0.5, 0.0, 0.5, 1.0])
@pytest.mark.parametrize("load", [Load(I_l=0.04), Load(I_l=10.0, d_l=0.5)], ids=["free", "damped"])
def test_disk_margin_of_any_skew_is_its_definition_and_python_control_agrees(skew, load):
    L = frequency_response(SPEC, "L", DESIGN, DENSE, load)
    brute = 1.0 / max(np.abs(1.0 / (1.0 + L) + 0.5 * (skew - 1.0)).max(), 0.5 * abs(1.0 + skew),
                      0.5 * abs(skew - 1.0))  # the limits at infinity (S = 1) and DC (S = 0)
    goal = DiskMargin(0.5, skew=skew)
    exact = goal.exact(_scenario(load))
    assert_allclose(exact, brute, rtol=1e-6)
    assert exact <= brute * (1.0 + 1e-12)  # the refined peak is never below a grid value
    assert_allclose(goal.control(ControlScenario(SPEC, DESIGN, load, {})), exact, rtol=1e-6)


def test_noise_effort_band_edges_count_and_a_free_load_is_unbounded_at_dc():
    free = _scenario(Load(I_l=0.04))
    assert math.isinf(NoiseEffortPeak(0.0, (0.0, 1e3)).exact(free))  # |H_nu| ~ 1 / w at the origin
    assert math.isinf(NoiseEffortPeak(0.0, (0.0, 1e3)).control(ControlScenario(SPEC, DESIGN, free.load, {})))
    # K_d w growth: the peak over [1, w] is at w itself once w is far above the loop's modes
    for top in (1e5, 1e6):
        h = frequency_response(SPEC, "H_nu", DESIGN, np.array([top]), free.load)
        assert_allclose(NoiseEffortPeak(0.0, (1.0, top)).exact(free), 20 * math.log10(abs(h[0])), atol=1e-9)


def test_sensitivity_peak_is_at_least_0_db():
    assert SensitivityPeak(1.0).exact(_scenario(Load(I_l=0.04))) >= 0.0  # |S| -> 1 as w -> inf


@pytest.mark.parametrize("table, message", [
    ({"disk_margin_min": 1.0, "disk_skew": 2.0}, "disk_skew"),
    ({"disk_skew": 0.5}, "disk_skew"),
    ({"noise_effort_peak_max_db": 40.0, "noise_effort_band": [1e4, 1.0]}, "noise_effort_band"),
    ({"noise_effort_peak_max_db": 40.0, "noise_effort_band": 5.0}, "noise_effort_band"),
    ({"noise_effort_peak_max_db": 40.0, "noise_effort_band": [1.0, "x"]}, "noise_effort_band"),
    ({"sensitivity_peak_max_db": -1.0}, "sensitivity_peak_max_db"),
])
def test_bad_options_and_levels_name_the_key(table, message):
    with pytest.raises(SeaoptError, match=message):
        Requirements.from_table(table)


def test_options_round_trip():
    req = Requirements.from_table({"disk_margin_min": 1.1, "disk_skew": 0.25,
                                   "noise_effort_peak_max_db": 40.0, "noise_effort_band": [2.0, 5e3]})
    assert req.get("disk_margin_min").skew == 0.25  # type: ignore[attr-defined]
    assert req.get("noise_effort_peak_max_db").band == (2.0, 5e3)
    assert req.replace(phase_margin_deg=50.0).get("disk_margin_min") == req.get("disk_margin_min")


def test_a_disk_margin_at_its_ceiling_is_not_proven_infeasible():
    """alpha = 2 (skew 0) is reachable; the certificate sees the backed-off level and must not refuse it."""
    import dataclasses

    from seaopt import tune

    base = load_problem("problems/paper_disk.toml")
    at = tune(dataclasses.replace(base, requirements=base.requirements.replace(disk_margin_min=2.0)))
    above = tune(dataclasses.replace(base, requirements=base.requirements.replace(disk_margin_min=2.01)))
    assert at.status == "optimal" and not at.proven, at.message
    assert above.status == "infeasible" and above.proven and "= 2.01 exceeds 2" in above.message
