"""mu study: the views agree with the theory, each other and the exact scenario check."""

from __future__ import annotations

import json

import matplotlib
import numpy as np
import pytest

from seaopt.loop.controller import Design
from seaopt.plots.mu import mu_figures
from seaopt.problem import load_problem
from seaopt.references import PREVIOUS_DESIGN, REPORT_DESIGN
from seaopt.report.mu_tables import mu_study_markdown
from seaopt.robust.interconnection import robust_setup
from seaopt.robust.mu_analysis import SWEEP, DesignMu, analyse_design
from seaopt.robust.mu_study import mu_study

matplotlib.use("Agg")

PAPER = load_problem("problems/paper.toml")
ROBUST = load_problem("problems/paper_robust.toml")
SETUP = robust_setup(PAPER.spec().nominal)
OMEGA = np.geomspace(1e-3, 1e5, 300)
CASES = [("previous", PREVIOUS_DESIGN, True), ("report", REPORT_DESIGN, True),
         ("PD only", PREVIOUS_DESIGN, False), ("slow", Design(Kp=0.5, Kd=0.01, wc=30.0), True)]


@pytest.fixture(scope="module")
def views() -> dict[str, DesignMu]:
    return {n: analyse_design(PAPER, SETUP, n, d, dob=dob, omega=OMEGA) for n, d, dob in CASES}


@pytest.mark.parametrize("name", [c[0] for c in CASES])
def test_bounds_are_ordered(views: dict[str, DesignMu], name: str) -> None:
    v = views[name]
    assert np.all(v.rp_upper >= v.rp_lower * (1 - 1e-12))
    # M11 is a principal block of M: mu_RP >= mu_RS at every frequency
    assert np.all(v.rp_upper >= v.rs * (1 - 1e-9))
    assert np.all(v.rp_mult >= v.rs_mult * (1 - 1e-9))


@pytest.mark.parametrize("name", [c[0] for c in CASES])
def test_complex_set_contains_every_sampled_load(views: dict[str, DesignMu], name: str) -> None:
    # the real segment delta_r in [-1, 1] lies in the complex disk: its worst case bounds the loads
    v = views[name]
    worst = np.max(v.scenario_perf, axis=0)
    assert np.all(v.disk_worst >= worst * (1 - 1e-9))


@pytest.mark.parametrize("name", [c[0] for c in CASES])
def test_mu_below_one_bounds_the_sampled_performance(views: dict[str, DesignMu], name: str) -> None:
    # main loop theorem: mu_RP(w) <= 1 implies |W_e (H_ry(I_l) - W_f)| <= mu_RP(w) for every load
    v = views[name]
    ok = v.rp_upper <= 1.0
    assert np.all(np.max(v.scenario_perf, axis=0)[ok] <= v.rp_upper[ok] * (1 + 1e-9))


@pytest.mark.parametrize("name", [c[0] for c in CASES])
def test_mu_guaranteed_inertias_are_stable_by_the_poles(views: dict[str, DesignMu], name: str) -> None:
    v = views[name]
    lo, hi = v.guaranteed_lft
    inside = (SWEEP >= lo) & (SWEEP <= hi)
    assert inside.any() and np.all(v.sweep_stable[inside])  # what mu guarantees, the poles confirm
    if v.rs_peak < 1.0:
        assert lo < v.loads[0] and hi >= v.loads[-1]  # the whole range
    else:
        # complex mu cannot certify the whole range, although every real load is stable ("slow")
        assert lo > v.loads[0] and hi < v.loads[-1]
        assert all(v.stable_loads)


def test_the_slow_design_shows_complex_versus_real_conservatism(views: dict[str, DesignMu]) -> None:
    v = views["slow"]
    assert v.rs_peak > 1.0 and all(v.stable_loads) and v.stable_range[0] <= v.loads[0]


def test_conservatism_numbers(views: dict[str, DesignMu]) -> None:
    v = views["report"]
    s = v.summary()
    assert s["conservatism_mu_over_scenario"] == pytest.approx(v.rp_peak / v.scenario_peak, rel=1e-12)
    # the multiplicative cover is far more conservative than the LFT for these designs
    assert float(np.max(v.rs_mult)) > 5.0 * v.rs_peak
    # with mu_RS > 1 the scaled cover guarantees no load at all (|delta(0)| = |W(0)| = 1)
    assert np.isnan(v.guaranteed_mult[0])


def test_study_table_json_and_figures() -> None:
    designs = {"previous": PREVIOUS_DESIGN, "report": REPORT_DESIGN, "PD only": PREVIOUS_DESIGN}
    lines: list[str] = []
    study = mu_study(PAPER, designs, robust_problem=ROBUST, setup=SETUP, with_nlp=False, pd_only=("PD only",),
                     progress=lines.append)
    assert lines == ["mu-analysis 1/3: previous ...", "mu-analysis 2/3: report ...",
                     "mu-analysis 3/3: PD only ...",
                     f"exact scenario evaluation of 3 designs at {len(ROBUST.loads)} loads ..."]
    rows = study.rows()
    assert rows[0] == ["metric", "previous", "report", "PD only"]
    assert all(len(r) == 4 for r in rows)
    assert [d.dob for d in study.designs] == [True, True, False]
    md = mu_study_markdown(study)
    assert "| mu_RP upper peak |" in md and "coverage" in md
    text = json.dumps(study.to_dict(), allow_nan=False)
    assert "mu_rp_upper_peak" in text
    # every design was checked by the exact scenario evaluator on the robust load set
    assert [len(e.scenarios) for e in study.evaluations] == [len(ROBUST.loads)] * 3
    figs = mu_figures(study)
    assert set(figs) == {"mu", "cover"}
    assert len(figs["mu"].axes) == 3
    assert len(figs["mu"].axes[1].get_lines()) == 3 * 3 + 1  # upper, lower, scenario per design + 1
    assert len(figs["cover"].axes[0].get_lines()) == 9 + 1


def test_generic_lti_controller_route_matches_the_pd_dob_route() -> None:
    # a D-K controller is analysed through its frequency response and state space; with K_d = 0
    # the PD + DOB law is a proper 2-input controller, so both routes must agree exactly
    import control as ct

    from seaopt.loop.metrics import stability
    from seaopt.loop.model import Load
    from seaopt.robust.mu_lti import analyse_controller

    spec, act = PAPER.spec(), PAPER.spec().nominal
    d = Design(Kp=4.0, Kd=0.0, wc=400.0)
    filt = spec.filt
    Nn, Dn, Nq, Dq, Sq = act.torque_num, act.den, filt.num(d.wc), filt.den(d.wc), filt.complement_num(d.wc)
    k1 = ct.tf(np.polymul([spec.lam + d.Kp], Dq), Sq)
    k2 = ct.tf(-np.polyadd(np.polymul([d.Kp], np.polymul(Nn, Dq)), np.polymul(Nq, Dn)), np.polymul(Nn, Sq))
    K = ct.tf([[k1.num[0][0], k2.num[0][0]]], [[k1.den[0][0], k2.den[0][0]]])
    w = np.geomspace(1e-2, 1e5, 150)
    setup = robust_setup(act, reference=PREVIOUS_DESIGN)
    got = analyse_controller(PAPER, setup, "K", K, omega=w)
    ref = analyse_design(PAPER, setup, "d", d, omega=w)
    np.testing.assert_allclose(got.rp_upper, ref.rp_upper, rtol=1e-9)
    np.testing.assert_allclose(got.rs, ref.rs, rtol=1e-9)
    np.testing.assert_allclose(got.scenario_perf, ref.scenario_perf, rtol=1e-9, atol=1e-12)
    assert got.stable_loads == ref.stable_loads
    exact = [max(p.real for p in stability(spec, d, Load(I_l=float(i))).poles if abs(p) > 1e-9)
             for i in got.loads[::10]]
    np.testing.assert_allclose(got.spectral_abscissa[::10], exact, rtol=1e-8)


@pytest.mark.parametrize(("delay", "design"), [(5e-4, REPORT_DESIGN), (5e-4, PREVIOUS_DESIGN),
                                               (2e-3, PREVIOUS_DESIGN)])
def test_real_parameter_boundary_is_where_the_poles_cross(delay: float, design: Design) -> None:
    # with a loop delay light loads go unstable; the real-parameter test finds the exact boundary,
    # which the pole-based evaluator (metrics.stability, an independent route) confirms at +-0.1 %
    import dataclasses

    from seaopt.loop.metrics import stability
    from seaopt.loop.model import Load
    from seaopt.robust.mu_analysis import real_parametric_range

    problem = dataclasses.replace(PAPER, loop_delay_s=delay)
    lo, hi = real_parametric_range(problem, SETUP, design)
    spec = problem.spec()
    assert 0.0 < lo < 0.04 and hi == np.inf
    assert stability(spec, design, Load(I_l=lo * 1.001)).stable
    assert not stability(spec, design, Load(I_l=lo * 0.999)).stable


def test_real_parameter_range_without_delay_is_every_inertia() -> None:
    from seaopt.robust.mu_analysis import real_parametric_range

    assert real_parametric_range(PAPER, SETUP, REPORT_DESIGN) == (0.0, np.inf)


def test_mu_designs_report_before_each_nlp(monkeypatch: pytest.MonkeyPatch) -> None:
    """One line before each mu NLP is built and solved (the NLP and the evaluator stubbed: order only)."""
    from types import SimpleNamespace

    import seaopt.robust.mu_study as ms

    events: list[str] = []

    class FakeNLP:
        def __init__(self, problem: object, setup: object, use: str, requirements: bool = True) -> None:
            events.append(f"build {use} {requirements}")

        def start(self, designs: list[Design]) -> tuple[Design, None]:
            return designs[0], None

        def grid_start(self) -> tuple[Design, None]:
            return PREVIOUS_DESIGN, None

        def solve(self, design: Design, log_d: None, level: float = 1.0) -> SimpleNamespace:
            events.append("solve")
            return SimpleNamespace(design=design)

    monkeypatch.setattr(ms, "MuNLP", FakeNLP)
    monkeypatch.setattr(ms, "evaluate", lambda *args, **kwargs: None)
    out = ms.mu_designs(ROBUST, SETUP, start=REPORT_DESIGN, level=0.9, progress=events.append)
    assert [d.use for d in out] == ["mu peak, report requirements", "mu peak, no requirements",
                                    "eq. 14 s.t. mu <= 0.9"]
    assert events == ["mu NLP 1/3: mu peak, report requirements ...", "build peak True", "solve",
                      "mu NLP 2/3: mu peak, no requirements ...", "build peak False", "solve",
                      "mu NLP 3/3: eq. 14 s.t. mu <= 0.9 ...", "build constrained True", "solve"]
