"""Goal views (data) and their figures: the bound, the curves, shading exactly where violated."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from seaopt import Design, Load, load_problem
from seaopt.goals import Requirements
from seaopt.goals.sensitivity import DiskMargin, SensitivityPeak

SPEC = load_problem("problems/paper.toml").spec()
DESIGN = Design(Kp=4.6234, Kd=0.0237694, wc=542.253)
LOADS = (Load(I_l=0.04), Load(I_l=10.0))


def _views(table):
    return [v for g in Requirements.from_table(table) for v in g.view(SPEC, DESIGN, LOADS)]


@pytest.mark.parametrize("table, names", [
    ({"sensitivity_peak_max_db": 0.8}, ["goal_sensitivity_peak_max_db"]),
    ({"disk_margin_min": 1.1}, ["goal_disk_margin_min", "goal_disk_margin_min_nyquist"]),
    ({"passive": True, "passive_above": 150.0}, ["goal_passive"]),
    ({"peak_ny_max_db": 2.0}, ["goal_peak_ny_max_db"]),
    ({"bound": [{"map": "T", "omega": [1e4, 1e6], "db": [-30.0, -30.0]}]}, ["goal_bound_0"]),
    ({"overshoot_max_pct": 1.0}, ["goal_overshoot_max_pct"]),
    ({"settling_time_max_s": 0.05}, ["goal_settling_time_max_s"]),
    ({"disturbance_peak_max": 0.1}, ["goal_disturbance_peak_max"]),
])
def test_each_view_has_a_curve_per_load_and_its_bound(table, names):
    views = [v for v in _views(table) if v.name.startswith("goal_") and v.name != "goal_effort_max_db"]
    assert [v.name for v in views if v.name in names] == names
    for v in (v for v in views if v.name in names):
        assert len(v.curves) == len(LOADS)
        assert all(np.isfinite(c.y).all() for c in v.curves)
        assert (v.limit is None) == (v.kind == "nyquist")


@pytest.mark.parametrize("skew", [0.0, 0.5, -0.5])
def test_exclusion_disk_boundary_is_where_the_disk_margin_equals_the_level(skew):
    """Every point z of the circle, taken as a value of L, has 1/|1/(1 + z) + (skew - 1)/2| = alpha."""
    goal = DiskMargin(1.1, skew=skew)
    centre, radius = goal.exclusion_disk()
    z = centre + radius * np.exp(1j * np.linspace(0.0, 2.0 * np.pi, 73))
    assert_allclose(1.0 / np.abs(1.0 / (1.0 + z) + 0.5 * (skew - 1.0)), 1.1, rtol=1e-9)
    inside = centre + 0.5 * radius  # and the inside is where the margin is smaller
    assert 1.0 / abs(1.0 / (1.0 + inside) + 0.5 * (skew - 1.0)) < 1.1


def test_figure_shades_only_a_violated_goal():
    pytest.importorskip("matplotlib")
    from seaopt.plots import goal_figures

    met = SensitivityPeak(5.0).view(SPEC, DESIGN, LOADS[:1])
    broken = SensitivityPeak(0.0).view(SPEC, DESIGN, LOADS[:1])  # |S| rises above 0 dB near 1e3 rad/s
    (_, fig_met), (_, fig_broken) = goal_figures(met + broken)
    shaded = [len(f.axes[0].collections) for f in (fig_met, fig_broken)]
    assert shaded == [0, 1]
    assert math.isclose(fig_broken.axes[0].lines[1].get_ydata()[0], 0.0)  # the dashed limit
