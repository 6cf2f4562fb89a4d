"""Goal views (data) and their figures: the bound, the curves, shading exactly where violated."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from seaopt import Design, Load, load_problem
from seaopt.goals import REGISTRY, Goal, Requirements
from seaopt.goals.bandwidth import Bandwidth, DCGain
from seaopt.goals.context import Scenario
from seaopt.goals.margins import DelayMargin, GainMargin, PhaseMargin
from seaopt.goals.poles import DampingMin, DecayRateMin
from seaopt.goals.sensitivity import DiskMargin, SensitivityPeak
from seaopt.goals.step import SettlingTime
from seaopt.goals.view import GoalView
from seaopt.loop.metrics import scenario_metrics
from seaopt.loop.step import step_response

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


# ---------------------------------------------------------------- margins, bandwidth, DC gain, poles
#: a design whose loop crosses the negative real axis at the heavy load, at L = -4.8 (|GM| = 13.7 dB);
#: the light load has no phase crossover (|GM| = inf)
CROSSING = Design(Kp=10.0, Kd=0.0237, wc=542.0)

#: (goal, design, violated per load of LOADS). DESIGN's exact values at I_l = 0.04 / 10 kg m^2:
#: PM 58.07 / 53.08 deg, DM 1.2500015 / 1.3789 ms, bandwidth 142 / 288 rad/s, DC gain 0.9749 / 0.99990,
#: least damping 0.475 / 0.705, least decay rate 123.26 / 125.0 1/s
POINT_VIEWS = [
    (PhaseMargin(45.0), DESIGN, [False, False]),
    (PhaseMargin(55.0), DESIGN, [False, True]),
    (DelayMargin(1.25e-3), DESIGN, [False, False]),
    (DelayMargin(1.3e-3), DESIGN, [True, False]),
    (GainMargin(10.0), CROSSING, [False, False]),
    (GainMargin(20.0), CROSSING, [False, True]),
    (Bandwidth(40.0), DESIGN, [False, False]),
    (Bandwidth(200.0), DESIGN, [True, False]),
    (DCGain(0.9), DESIGN, [False, False]),
    (DCGain(0.99), DESIGN, [True, False]),
    (DampingMin(0.4), DESIGN, [False, False]),
    (DampingMin(0.6), DESIGN, [True, False]),
    (DecayRateMin(100.0), DESIGN, [False, False]),
    (DecayRateMin(124.0), DESIGN, [True, False]),
]
IDS = [f"{g.key}={g.level:g}" for g, _, _ in POINT_VIEWS]


def _flagged(view: GoalView) -> list[bool]:
    """Per load: the view marks a violated point or a violated stretch of its curve."""
    stretches = view.curve_violations() or tuple(np.zeros(0, dtype=bool) for _ in view.points)
    return [bool(p.violated.any() or bad.any()) for p, bad in zip(view.points, stretches, strict=True)]


def _exact_violations(goal: Goal, design: Design) -> list[bool]:
    return [goal.slack(goal.exact(Scenario(SPEC, design, ld, scenario_metrics(SPEC, design, ld)))) < 0.0
            for ld in LOADS]


@pytest.mark.parametrize("goal, design, violated", POINT_VIEWS, ids=IDS)
def test_new_views_flag_exactly_the_loads_the_exact_check_rejects(goal, design, violated):
    (view,) = goal.view(SPEC, design, LOADS)
    assert view.name == f"goal_{goal.key}"
    assert len(view.points) == len(LOADS)  # one set of marked points per load ...
    assert len(view.curves) == (0 if view.kind == "poles" else len(LOADS))  # ... and a curve (pole map: none)
    assert [p.label for p in view.points][:1] != [""]
    assert _flagged(view) == violated == _exact_violations(goal, design)
    assert view.violated() == any(violated)
    assert view.regions or view.limit is not None  # the bound is part of the view


@pytest.mark.parametrize("level, lit", [(45.0, 0), (55.0, 1)])
def test_phase_margin_view_marks_the_crossovers_on_the_unit_circle(level, lit):
    (view,) = PhaseMargin(level).view(SPEC, DESIGN, LOADS)
    assert view.kind == "nyquist" and view.verdict == "points"
    for pts in view.points:
        assert_allclose(np.hypot(pts.x, pts.y), 1.0, rtol=1e-8)  # |L| = 1 there
    (sector,) = view.regions
    assert_allclose(np.hypot(sector.x, sector.y).max(), 1.0)  # the wedge of the unit disk ...
    arc = 180.0 - np.abs(np.degrees(np.angle(sector.x + 1j * sector.y)))[1:-1]  # ... within the level of -1
    assert_allclose([arc[0], arc.max(), arc[-1], arc.min()], [level, level, level, 0.0], atol=1e-9)
    assert sum(int(p.violated.sum()) for p in view.points) == lit


def test_gain_margin_view_marks_the_phase_crossover_inside_the_segment():
    (view,) = GainMargin(20.0).view(SPEC, CROSSING, LOADS)
    (segment,) = view.regions
    assert not segment.closed
    assert_allclose(sorted(segment.x), [-10.0, -0.1])
    light, heavy = view.points
    assert light.x.size == 0  # no phase crossover: |GM| = inf
    metrics = scenario_metrics(SPEC, CROSSING, LOADS[1])
    assert_allclose(heavy.x, [-(10.0 ** (-gm / 20.0)) for _, gm in metrics.phase_crossovers], rtol=1e-8)
    inside = (heavy.x > -10.0) & (heavy.x < -0.1)
    assert heavy.violated.tolist() == inside.tolist() == [False, True]  # L = -69 is off it, -4.8 on it


def test_delay_margin_view_compares_the_crossover_lag_with_the_delay_line():
    (view,) = DelayMargin(1.3e-3).view(SPEC, DESIGN, LOADS)
    assert view.verdict == "points" and not any(b.any() for b in view.curve_violations())
    lim = view.limit
    assert_allclose(lim.y, np.degrees(lim.x * 1.3e-3))  # the lag a 1.3 ms delay adds
    assert_allclose(lim.y[-1], 360.0)  # and no further: no lag reaches a full turn
    for pts in view.points:
        assert pts.violated.tolist() == (pts.y < np.interp(pts.x, lim.x, lim.y)).tolist()


def test_bandwidth_view_flags_only_the_band_below_the_required_frequency():
    (view,) = Bandwidth(200.0).view(SPEC, DESIGN, LOADS)
    assert view.limit.x[-1] == 200.0 and view.verdict == "curves"
    light, heavy = view.curve_violations()
    w_b = scenario_metrics(SPEC, DESIGN, LOADS[0]).bandwidth
    bad = view.curves[0].x[light]
    assert bad.min() >= 0.99 * w_b and bad.max() <= 200.0  # from the -3 dB crossing up to the level
    assert not heavy.any()
    assert_allclose(view.points[0].x, [w_b])
    assert_allclose(view.curves[0].y[0], 0.0, atol=1e-4)  # relative to the DC value [dB]


def test_dc_gain_view_marks_the_exact_limit():
    (view,) = DCGain(0.99).view(SPEC, DESIGN, LOADS)
    for pts, ld in zip(view.points, LOADS, strict=True):
        assert_allclose(pts.y, [abs(scenario_metrics(SPEC, DESIGN, ld).dc_gain)], rtol=1e-12)
        assert pts.x[0] == view.curves[0].x[0]  # drawn at the axis' left edge
    assert not any(b.any() for b in view.curve_violations())  # the curves only show where it settles


@pytest.mark.parametrize("goal, red", [(DampingMin(0.6), 2), (DecayRateMin(124.0), 2)])
def test_pole_map_reds_the_poles_inside_the_region(goal, red):
    path = pytest.importorskip("matplotlib.path")
    (view,) = goal.view(SPEC, DESIGN, LOADS)
    (region,) = view.regions
    inside = path.Path(np.column_stack([region.x, region.y]))
    for pts in view.points:
        assert pts.violated.tolist() == [inside.contains_point((x, y)) for x, y in zip(pts.x, pts.y,
                                                                                        strict=True)]
    assert sum(int(p.violated.sum()) for p in view.points) == red  # the least damped or slowest pair
    x_lo, x_hi, y_lo, y_hi = view.window
    every = np.concatenate([p.x + 1j * p.y for p in view.points])
    assert x_lo < min(every.real.min(), goal.edge()) and x_hi > 0.0 and y_hi >= np.abs(every.imag).max()


def test_pole_map_with_a_loop_delay_has_no_figure():
    import dataclasses

    assert DampingMin(0.5).view(dataclasses.replace(SPEC, delay=1e-4), DESIGN, LOADS) == ()


def test_every_goal_class_has_a_view():
    """Issue 14: every active goal is drawn against its bound."""
    assert [cls.__name__ for cls in REGISTRY if cls.view is Goal.view] == []


@pytest.mark.parametrize("goal, design, violated", POINT_VIEWS[1::2], ids=IDS[1::2])
def test_new_views_render_with_legend_bound_and_red_marks(goal, design, violated, tmp_path):
    pytest.importorskip("matplotlib")
    from seaopt.plots import save
    from seaopt.plots.goals import goal_figure

    met = POINT_VIEWS[POINT_VIEWS.index((goal, design, violated)) - 1]
    for g, d, v in (met, (goal, design, violated)):
        (view,) = g.view(SPEC, d, LOADS)
        fig = goal_figure(view)
        ax = fig.axes[0]
        assert ax.get_legend() is not None and ax.get_xlabel() and "[" in ax.get_ylabel()
        red_marks = [ln for ln in ax.lines
                     if ln.get_color() == "tab:red" and ln.get_marker() not in ("None", "")]
        shaded = len(ax.collections)
        assert (bool(red_marks) or shaded > 0) == any(v)
        path = save(fig, tmp_path / f"{view.name}_{g.level:g}.png")
        assert path.stat().st_size > 10_000


@pytest.mark.parametrize(("design", "violated"), [(Design(Kp=1.0, Kd=0.015, wc=50.0), True),
                                                  (DESIGN, False)])
def test_settling_view_flags_a_response_still_below_the_band(design, violated):
    """A slow rise never exceeds y_f but is outside the 2 % band after T_s: |y / y_f - 1| shows both sides
    of the band (the upper side alone, y / y_f <= 1.02, missed it)."""
    goal = SettlingTime(0.035)
    (view,) = goal.view(SPEC, design, (LOADS[0],))
    r = step_response(SPEC, "H_ry", design, LOADS[0])
    assert r.peak()[0] <= 1.02 * r.final  # never above the band
    assert view.violated() is violated
    assert (goal.metric(r) > goal.level) is violated


@pytest.mark.parametrize("table", [{"overshoot_max_pct": 0.05}, {"settling_time_max_s": 0.035},
                                   {"rise_time_max_s": 0.01}, {"disturbance_peak_max": 0.1},
                                   {"disturbance_recovery_max_s": 0.01}])
def test_a_step_view_titles_the_worst_exact_value(table):
    """A 0.05 % overshoot cannot be seen at full scale: the title states the value against the level."""
    (goal,) = [g for g in Requirements.from_table(table) if g.key in table]
    (view,) = goal.view(SPEC, DESIGN, LOADS)
    worst = max(goal.metric(goal.response(SPEC, DESIGN, ld)) for ld in LOADS)
    assert f"{goal.label} {worst:.4g} {goal.unit} (limit {goal.level:g} {goal.unit})" in view.title
