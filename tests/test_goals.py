"""Tests generated from the goal registry: a goal cannot be registered without passing them.

For every goal: (a) its exact metric against an independent computation made here (a dense
grid of the closed-form responses, or the poles), (b) a problem where it binds tunes to
``optimal`` with the goal active and python-control agreeing on it, (c) a level that cannot be
met is reported ``infeasible`` naming it, (d) a deliberately wrong exact metric is caught by
the cross-check.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest
from numpy.testing import assert_allclose

from seaopt import REGISTRY, Design, Load, tune
from seaopt.check import cross_check
from seaopt.evaluate import evaluate
from seaopt.goals import Goal, Requirements
from seaopt.goals.context import Scenario
from seaopt.loop.metrics import scenario_metrics
from seaopt.loop.responses import dc_value, frequency_response
from seaopt.loop.systems import closed_loop
from seaopt.problem import Bounds, load_problem

PAPER = "problems/paper.toml"
DESIGN = Design(Kp=10.0, Kd=0.036, wc=600.0)  # a design with phase crossovers at large loads
LOADS = (Load(I_l=0.04), Load(I_l=1.5874), Load(I_l=10.0, d_l=0.5))
DENSE = np.geomspace(1e-3, 1e7, 400001)

@dataclass(frozen=True)
class Case:
    """A goal's tuning problems: one where it binds, one level that cannot be met."""

    loads: tuple[Load, ...]
    binds: dict[str, Any]
    impossible: dict[str, Any]
    mode: str = "rule"
    problem: dict[str, Any] = field(default_factory=dict)  # other fields of the problem
    impossible_problem: dict[str, Any] = field(default_factory=dict)
    #: False only where this plant gives no optimum with the goal active (see its comment)
    active: bool = True


L1 = (Load(I_l=0.04),)
NO_DM = {"delay_margin_s": None}
#: per goal key; the levels make the goal active at the optimum (checked through `binding`)
CASES: dict[str, Case] = {
    "phase_margin_deg": Case(L1, {"phase_margin_deg": 65.0, **NO_DM}, {"phase_margin_deg": 179.0}),
    "delay_margin_s": Case(L1, {}, {"delay_margin_s": 5.0}),
    "gain_margin_db": Case((Load(I_l=0.04), Load(I_l=10.0)),
                           {"effort_max_db": None, "gain_margin_db": 20.0, **NO_DM},
                           {"gain_margin_db": 59.0},
                           # with a loop delay the phase crosses -180 deg at every design
                           impossible_problem={"loop_delay_s": 0.5e-3}),
    # the bandwidth grows with the objective along every other boundary of this plant (Kp at the
    # effort cap, w_c up to the delay margin), so no optimum has it active; (c) shows its rows bite
    "bandwidth_min": Case((Load(I_l=0.04), Load(I_l=10.0)), {"bandwidth_min": 120.0}, {"bandwidth_min": 5e4},
                          active=False),
    "dc_gain_min": Case(L1, {"dc_gain_min": 0.3, "effort_max_db": None}, {"dc_gain_min": 2.0},
                        problem={"bounds": Bounds(wc=(1.0, 5.0))}),
    # K_p = 0 reaches 0 dB exactly (|H_ru^n| <= lambda + K_p = 1): below it nothing does
    "effort_max_db": Case(L1, {}, {"effort_max_db": -1.0}),
    "peak_ry_max_db": Case(L1, {"peak_ry_max_db": -0.1, "effort_max_db": None, **NO_DM},
                           {"peak_ry_max_db": -30.0}),
    "peak_dy_max_db": Case(L1, {"peak_dy_max_db": -32.5, **NO_DM}, {"peak_dy_max_db": -80.0}, mode="free"),
    "peak_ny_max_db": Case(L1, {"peak_ny_max_db": 0.5}, {"peak_ny_max_db": -60.0}),
    # the paper problem: binds on the low-w_c side of the damping dip (K_p at the effort cap); no
    # design in the bounds has every pole damped 0.9
    "damping_min": Case(L1, {"damping_min": 0.48}, {"damping_min": 0.9}),
    # the decay rate grows with w_c; on w_c <= 1 rad/s the objective falls as w_c does, so it lowers
    # w_c and the DOB's slow pole with it until the decay rate stops it (w_c = 0.344 rad/s at
    # 0.5 1/s). Wider bounds have a second local optimum at their upper end (w_c <= 100: objective
    # 0.061 at w_c = 100 against 0.22 at w_c = 0.67 with 1 1/s, where IPOPT and the SQP reached
    # different ones), so the case keeps to the one the goal shapes. The pole at the zero of P_n,
    # -k_g / d_mg = -125 rad/s, is in every design's loop, so 130 1/s cannot be met
    "decay_rate_min": Case(L1, {"decay_rate_min": 0.5, **NO_DM}, {"decay_rate_min": 130.0},
                           problem={"bounds": Bounds(wc=(0.0, 1.0))}),
    # with a loop delay |S| exceeds 1 somewhere (Bode's sensitivity integral)
    "sensitivity_peak_max_db": Case((Load(I_l=0.04), Load(I_l=10.0)), {"sensitivity_peak_max_db": 0.8},
                                    {"sensitivity_peak_max_db": 0.0},
                                    impossible_problem={"loop_delay_s": 0.5e-3}),
    "complementary_peak_max_db": Case(L1, {"complementary_peak_max_db": 1.3},
                                      {"complementary_peak_max_db": -20.0}),
    "noise_effort_peak_max_db": Case(L1, {"noise_effort_peak_max_db": 45.0},
                                     {"noise_effort_peak_max_db": -60.0}),
    # noise attenuation above 2 kHz binds; S -> 1 as w -> inf, so |S| <= -10 dB up there cannot hold
    "bound": Case(L1, {"bound": [{"map": "H_dy", "omega": [1e-3, 5.0], "db": [-20.0, -20.0]},
                                 {"map": "T", "omega": [12566.0, 1e6], "db": [-30.0, -30.0]}]},
                  {"bound": [{"map": "S", "omega": [1e5, 1e6], "db": [-10.0, -10.0]}]}),
    # the DOB makes the port active from DC up to a crossing; passive_above caps that crossing
    "passive": Case(L1, {"passive": True, "passive_above": 150.0}, {"passive": 0.5}),
    # above 2 / (1 + skew) = 2 the certificate proves it (|S| -> 1 as w -> inf)
    "disk_margin_min": Case((Load(I_l=0.04), Load(I_l=10.0)), {"disk_margin_min": 1.15},
                            {"disk_margin_min": 2.5}),
    # step goals. At I_l = 1.5874 the overshoot and the settling time grow with w_c, which the objective
    # raises to the delay margin; no design of a 21 x 30 grid of the box overshoots less than 0.03 % there
    "overshoot_max_pct": Case((Load(I_l=1.5874),), {"overshoot_max_pct": 2.0}, {"overshoot_max_pct": 0.01}),
    "settling_time_max_s": Case((Load(I_l=1.5874),), {"settling_time_max_s": 0.02},
                                {"settling_time_max_s": 1e-4}),
    # without the effort cap the rise time falls with K_p along the delay-margin boundary, past the optimum
    "rise_time_max_s": Case((Load(I_l=1.5874),), {"rise_time_max_s": 0.0049, "effort_max_db": None},
                            {"rise_time_max_s": 1e-4}),
    # without the effort cap the objective's optimum on the delay-margin boundary (K_p ~ 11) is off the
    # IAE's (K_p ~ 12.3), the disturbance peak's (~13) and the recovery's (~10.4); the IAE needs d_l > 0
    "iae_max": Case((Load(I_l=0.04, d_l=0.5),), {"iae_max": 0.0061, "effort_max_db": None},
                    {"iae_max": 1e-5}),
    "disturbance_peak_max": Case(L1, {"disturbance_peak_max": 0.0372, "effort_max_db": None},
                                 {"disturbance_peak_max": 1e-3}),
    "disturbance_recovery_max_s": Case(L1, {"disturbance_recovery_max_s": 0.00836, "effort_max_db": None},
                                       {"disturbance_recovery_max_s": 1e-5}),
}


#: the bounds of test (a) and (d): a curve across the loop's modes and a first-order weight
BOUNDS = [{"map": "H_dy", "omega": [1.0, 100.0, 1e4], "db": [-40.0, -25.0, -60.0]},
          {"map": "T", "num": [0.05, 0.0], "den": [1.0, 1000.0]}]


def _goal(cls: type[Goal]) -> Goal:
    if not cls.numeric:
        return cls.from_value(BOUNDS, {})
    return cls(level=float(np.clip(1.0, *cls.bounds)))


def _independent(goal: Goal, spec, design: Design, load: Load) -> float:
    """The metric by brute force on a dense grid of the closed forms (or from the DC limit)."""
    def mag(name: str, ld: Load | None) -> np.ndarray:
        return np.abs(frequency_response(spec, name, design, DENSE, ld))

    key = goal.key
    if key in ("damping_min", "decay_rate_min"):  # eigenvalues of the block diagram, not chi's roots
        poles = np.linalg.eigvals(closed_loop(spec, design, load).A)
        free = load.d_l == 0.0 and spec.filt.active  # drop the free load's structural pole at s = 0
        poles = poles[np.argsort(np.abs(poles))][int(free):]
        return float(np.min(-poles.real / np.abs(poles) if key == "damping_min" else -poles.real))
    if key in ("peak_ry_max_db", "peak_dy_max_db", "peak_ny_max_db"):
        name = {"peak_ry_max_db": "H_ry", "peak_dy_max_db": "H_dy", "peak_ny_max_db": "H_ny"}[key]
        return 20 * math.log10(max(mag(name, load).max(), abs(dc_value(spec, name, design, load))))
    if key == "effort_max_db":
        ld = None if goal.effort_map == "nominal" else load  # type: ignore[attr-defined]
        return 20 * math.log10(max(mag("H_ru", ld).max(), spec.lam + design.Kp))
    if key in ("sensitivity_peak_max_db", "complementary_peak_max_db", "disk_margin_min"):
        L = frequency_response(spec, "L", design, DENSE, load)  # closed here, not by the S or T maps
        if key == "disk_margin_min":  # the balanced disk: 1 / max |S - 1/2| = 2 / max |(1 - L) / (1 + L)|
            return float(1.0 / max(np.abs(1.0 / (1.0 + L) - 0.5).max(), 0.5))
        h = 1.0 / (1.0 + L) if key == "sensitivity_peak_max_db" else L / (1.0 + L)
        limit = 1.0 if key == "sensitivity_peak_max_db" else 0.0  # at w -> inf, where L -> 0
        return 20 * math.log10(max(np.abs(h).max(), limit))
    if key == "noise_effort_peak_max_db":  # -(C + Q / P_n) / D from the factors, on the default band
        w = np.concatenate([DENSE[(DENSE > 1.0) & (DENSE < 1e4)], [1.0, 1e4]])
        return 20 * math.log10(np.abs(frequency_response(spec, "H_ru", design, w, load)
                                      * (design.Kp + 1j * w * design.Kd + _q_over_pn(spec, design, w))
                                      / (spec.lam + design.Kp)).max())
    if key == "bound":  # the excess over each bound on the dense grid, the weight's DC and infinity too
        worst = -math.inf
        for bound in goal.bounds_list:  # type: ignore[attr-defined]
            h = frequency_response(spec, bound.map_name, design, DENSE, load)
            if bound.weighted:
                w_jw = np.polyval(bound.num, 1j * DENSE) / np.polyval(bound.den, 1j * DENSE)
                at_inf = abs(bound.num[0] / bound.den[0]) if len(bound.num) == len(bound.den) else 0.0
                top = abs(frequency_response(spec, bound.map_name, design, np.array([1e12]), load)[0])
                dc = abs(dc_value(spec, bound.map_name, design, load) * bound.num[-1] / bound.den[-1])
                worst = max(worst, 20 * math.log10(max(np.abs(w_jw * h).max(), at_inf * top, dc)))
            else:
                inside = (DENSE >= bound.omega[0]) & (DENSE <= bound.omega[-1])
                curve = np.interp(np.log(DENSE[inside]), np.log(bound.omega), bound.db)
                worst = max(worst, float((20 * np.log10(np.abs(h[inside])) - curve).max()))
        return worst
    if key == "passive":  # cos(arg Z_p), Z_p = -H_qly / (jw), on the dense grid
        h = frequency_response(spec, "H_qly", design, DENSE, load)
        return float(np.min((-h / (1j * DENSE)).real / np.abs(h / DENSE)))
    if key == "dc_gain_min":
        h = frequency_response(spec, "H_ry", design, np.array([1e-6]), load)
        return float(abs(h[0]))
    if key in STEP_KEYS:
        return _step_brute(key, spec, design, load)
    L = frequency_response(spec, "L", design, DENSE, load)
    if key in ("phase_margin_deg", "delay_margin_s"):
        i = np.flatnonzero(np.diff(np.sign(np.abs(L) - 1.0)) != 0)
        theta = np.angle(L[i])
        if key == "phase_margin_deg":
            return float(np.min(180.0 - np.degrees(np.abs(theta)), initial=math.inf))
        return float(np.min(((theta + math.pi) % (2 * math.pi)) / DENSE[i], initial=math.inf))
    if key == "gain_margin_db":
        i = np.flatnonzero((np.diff(np.sign(L.imag)) != 0) & (L.real[:-1] < 0))
        gm = -20 * np.log10(np.abs(L.real[i]))
        return float(np.min(np.abs(gm), initial=math.inf))
    if key == "bandwidth_min":
        dc = abs(dc_value(spec, "H_ry", design, load))
        below = np.flatnonzero(mag("H_ry", load) < dc / math.sqrt(2))
        return float(DENSE[below[0]]) if below.size else math.nan
    raise AssertionError(f"no independent computation for {key}: add one when registering the goal")


#: step goals -> their map; brute force: scipy.signal.lsim of python-control's block diagram
STEP_KEYS = {"overshoot_max_pct": "H_ry", "rise_time_max_s": "H_ry", "settling_time_max_s": "H_ry",
             "iae_max": "H_ry", "disturbance_peak_max": "H_dy", "disturbance_recovery_max_s": "H_dy"}


@functools.lru_cache(maxsize=8)
def _simulated(spec, design: Design, load: Load, name: str) -> tuple[np.ndarray, np.ndarray, float]:
    """``(t, y, y_f)``: 1 us steps to 0.2 s (the loop's modes, ~1e3 rad/s), then 7 ms steps to 700 s."""
    from scipy.signal import lsim

    sys = closed_loop(spec, design, load)
    i, j = sys.output_labels.index("y"), sys.input_labels.index("r" if name == "H_ry" else "d")
    ss = (sys.A, sys.B[:, j:j + 1], sys.C[i:i + 1], sys.D[i:i + 1, j:j + 1])
    t1, t2 = np.linspace(0.0, 0.2, 200001), np.linspace(0.2, 700.0, 100001)
    _, y1, x1 = lsim(ss, np.ones(t1.size), t1)
    _, y2, _ = lsim(ss, np.ones(t2.size), t2 - t2[0], X0=x1[-1])
    return np.concatenate([t1, t2[1:]]), np.concatenate([y1, y2[1:]]), dc_value(spec, name, design, load)


def _step_brute(key: str, spec, design: Design, load: Load) -> float:
    """Sample maxima (below the exact peak), linearly interpolated exits, trapezoidal IAE."""
    t, y, final = _simulated(spec, design, load, STEP_KEYS[key])
    if key == "overshoot_max_pct":
        return 100.0 * max(0.0, float(y.max()) / final - 1.0)
    if key == "disturbance_peak_max":
        return float(np.abs(y).max())
    if key == "rise_time_max_s":  # first samples at or above 10 % and 90 % of y_f, interpolated
        k10, k90 = (int(np.argmax(y >= p * final)) for p in (0.1, 0.9))
        t10, t90 = (t[k - 1] + (t[k] - t[k - 1]) * (p * final - y[k - 1]) / (y[k] - y[k - 1])
                    for k, p in ((k10, 0.1), (k90, 0.9)))
        return float(t90 - t10)
    if key == "iae_max":
        if abs(final - 1.0) > 1e-9:
            return math.inf
        a, b, h = np.abs(1.0 - y[:-1]), np.abs(1.0 - y[1:]), np.diff(t)
        flips = (1.0 - y[:-1]) * (1.0 - y[1:]) < 0.0  # a sign change: the two triangles either side of 0
        with np.errstate(invalid="ignore", divide="ignore"):
            cells = np.where(flips, h * (a * a + b * b) / (2.0 * (a + b)), 0.5 * h * (a + b))
        return float(np.sum(cells))
    centre, band = (final, 0.02 * final) if key == "settling_time_max_s" else (0.0, 0.02)
    if abs(final - centre) >= band:
        return math.inf
    out = np.flatnonzero(np.abs(y - centre) >= band)
    if not out.size:
        return 0.0
    j = int(out[-1])
    f0, f1 = abs(y[j] - centre) - band, abs(y[j + 1] - centre) - band
    return float(t[j] + (t[j + 1] - t[j]) * f0 / (f0 - f1))


def _q_over_pn(spec, design: Design, w: np.ndarray) -> np.ndarray:
    s = 1j * w
    q = np.polyval(spec.filt.num(design.wc), s) / np.polyval(spec.filt.den(design.wc), s)
    return q * np.polyval(spec.nominal.den, s) / np.polyval(spec.nominal.torque_num, s)


def _problem(loads: tuple[Load, ...], levels: dict[str, Any], **fields: Any):
    base = load_problem(PAPER)
    req = base.requirements.replace(**levels)
    return dataclasses.replace(base, loads=loads, requirements=req,
                               objective=dataclasses.replace(base.objective, design_load=loads[0]), **fields)


@pytest.mark.parametrize("cls", REGISTRY, ids=lambda c: c.__name__)
def test_every_goal_has_its_cases_and_declarations(cls):
    assert cls.key in CASES or cls.__name__ == "LoadedEffort"
    assert cls.sense in ("min", "max") and cls.unit and cls.label and cls.definition
    lo, hi = cls.bounds
    assert lo < hi and all(t >= 0 for t in cls.tolerance)


@pytest.mark.parametrize("cls", REGISTRY, ids=lambda c: c.__name__)
@pytest.mark.parametrize("load", LOADS, ids=lambda ld: f"I_l={ld.I_l:g},d_l={ld.d_l:g}")
def test_exact_metric_matches_an_independent_computation(cls, load):
    if cls.__name__ == "LoadedEffort" and load.d_l == 0.0:
        return  # a free load's loaded effort is rejected up front (test_loaded_effort_with_a_free_load...)
    goal = _goal(cls)
    problem = _problem((load,), {})
    spec = problem.spec()
    m = scenario_metrics(spec, DESIGN, load)
    exact = float(goal.exact(Scenario(spec, DESIGN, load, m)))
    brute = _independent(goal, spec, DESIGN, load)
    if math.isinf(brute) or math.isnan(brute):
        assert exact == brute or (math.isnan(exact) and math.isnan(brute))
    else:  # the dense grid is 1 point per 0.006 %: crossings agree to that, peaks from below
        assert_allclose(exact, brute, rtol=1e-4, atol=1e-6)
        if cls.sense == "max":
            assert exact >= brute - 1e-9  # the exact peak is refined, never below a grid value


@pytest.mark.parametrize("cls", REGISTRY, ids=lambda c: c.__name__)
def test_a_wrong_metric_is_caught_by_the_cross_check(cls):
    load = LOADS[2] if cls.__name__ == "LoadedEffort" else LOADS[1]
    problem = _problem((load,), {})
    spec = problem.spec()
    m = scenario_metrics(spec, DESIGN, load)

    class Wrong(cls):  # type: ignore[misc, valid-type]
        def exact(self, s: Scenario) -> float:
            return float(super().exact(s)) * 1.01 + 0.01

    good = cross_check(spec, DESIGN, (load,), (m,), (_goal(cls),))
    goal = _goal(cls)
    bad = cross_check(spec, DESIGN, (load,), (m,), (Wrong(**{f.name: getattr(goal, f.name)
                                                                for f in dataclasses.fields(goal)}),))
    ours = [c for c in good.comparisons if c.metric == cls.key]
    assert ours and all(c.agrees for c in ours)
    if math.isfinite(ours[0].seaopt):
        assert cls.key in {c.metric for c in bad.disagreements}


@pytest.mark.parametrize("key", sorted(CASES))
def test_binding_problem_is_optimal_with_the_goal_active(key):
    case = CASES[key]
    result = tune(_problem(case.loads, case.binds, **case.problem), mode=case.mode)
    assert result.status == "optimal", result.message
    check = next(r for r in result.evaluation.requirements if r.name == key)
    assert check.holds
    if case.active:
        assert key in {b.key for b in result.binding}
        assert next(b for b in result.binding if b.key == key).multiplier > 0.0
    ours = [c for c in result.evaluation.check.comparisons if c.metric == key]
    assert len(ours) == len(case.loads) and all(c.agrees for c in ours)


@pytest.mark.parametrize("key", sorted(CASES))
def test_a_level_that_cannot_be_met_is_infeasible_naming_the_goal(key):
    case = CASES[key]
    result = tune(_problem(case.loads, case.impossible, **case.impossible_problem), mode=case.mode)
    assert result.status == "infeasible", result.message
    assert key in result.message


def test_requirements_table_round_trip_and_defaults():
    req = Requirements.from_table({"gain_margin_db": 6, "bandwidth_min": False})
    assert req.active() == {"phase_margin_deg": 45.0, "delay_margin_s": 1.25e-3, "gain_margin_db": 6.0,
                            "effort_max_db": 15.0}
    assert req.replace(gain_margin_db=None) == Requirements(bandwidth_min=None)


def test_loaded_effort_with_a_free_load_is_rejected():
    from seaopt.errors import ValidationError

    with pytest.raises(ValidationError, match="loads.d_l"):
        _problem((Load(I_l=0.04),), {"effort_map": "loaded"})


def test_evaluate_takes_kd_from_the_rule_tune_uses():
    problem = load_problem(PAPER)
    result = tune(problem)
    again = evaluate(problem, Kp=result.design.Kp, wc=result.design.wc, check=False)
    assert_allclose(again.design.Kd, result.design.Kd, rtol=1e-12)
    assert again.feasible
