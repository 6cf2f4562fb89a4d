"""``seaopt report``: regenerate the source report's comparisons, tables and figures.

One call evaluates, on the report's plant:

- the previous H-infinity DOB design (and seaopt's own H-infinity baseline,
  :mod:`seaopt.robust.hinf`), the report's printed optimum, seaopt's optimum of the
  problem at the worst-case load and of its robust variant (the same
  requirements at 7 loads log-spaced over 0.04..10 kg m^2), and PD only (the
  seaopt optimum with the DOB switched off);
- every metric of every controller at the 7 loads (exact, :mod:`seaopt.loop.metrics`);
- the same controllers on the three-body plant (gear inertia ``I_g`` of the
  CENTAURO joint lumped out of Table 1's ``I_m``), the model the design ignores;
- the report's printed numbers beside seaopt's;
- the time domain (report section VI): the chirp of the report's Fig. 14 for four
  controllers, the simulated FRF beside the continuous, delayed and exact discrete models
  (Fig. 15), step and disturbance-step metrics, where the simulated FRF's offset comes from
  (:func:`seaopt.timedomain.experiments.frf_offset`) and the delay-aware against the delay-free design
  in the discrete loop (:func:`seaopt.timedomain.delay_study.delay_study`);

and writes ``report.md`` (tables + figures), ``results.json`` and the PNGs. The markdown
after the tables is a sequence of sections (:data:`SECTIONS`), each a function
``(data, out, progress) -> Section`` returning its markdown, figures and JSON; a new section
is one more function in that tuple (or in ``write_report(..., sections=...)``). The data
classes the sections share (:class:`~seaopt.report.data.ReportData`, ``Section``, ...) are in
:mod:`seaopt.report.data`.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import ValidationError
from ..evaluate import evaluate
from ..json_form import json_number, scenario_dict
from ..loop.controller import NO_DOB
from ..loop.damping import kd_for_damping
from ..loop.metrics import ScenarioMetrics, scenario_metrics
from ..loop.model import log_spaced_loads, three_body_actuator
from ..problem import TuningProblem
from ..references import CENTAURO_I_G, PREVIOUS_DESIGN, REPORT_DESIGN, REPORT_KD_AT_KP3
from ..tuning.solve import Tuner
from .data import Controller, Figures, Progress, ReportData, Section, SectionBuilder, TimeDomainOptions
from .markdown import fmt, md_table
from .model_error import model_error_section
from .mu import mu_section
from .sections import compute_time_domain, time_domain_section

if TYPE_CHECKING:
    from ..robust.hinf import HinfDOBResult
    from ..robust.hinf_synthesis import FullOrderResult

__all__ = ["CENTAURO_I_G", "COMPARISON_LOADS", "SECTIONS", "robust_variant", "compute_report", "write_report",
           "frequency_section", "metrics_table", "robustness_summary", "printed_vs_computed"]

#: the comparison loads: 7 log-spaced over 0.04..10 kg m^2 (the report's Figs. 8-11, 16-18)
COMPARISON_LOADS = log_spaced_loads(0.04, 10.0, 7)


def robust_variant(problem: TuningProblem) -> TuningProblem:
    """``problem`` over the report's 7 comparison loads (0.04 ... 10 kg m^2, log-spaced)."""
    d_l = problem.loads[0].d_l
    return dataclasses.replace(problem, name=f"{problem.name}_robust",
                               loads=log_spaced_loads(0.04, 10.0, 7, d_l))


def compute_report(
    problem: TuningProblem, progress: Progress = lambda _: None,
    time_domain: TimeDomainOptions | None = TimeDomainOptions(),  # noqa: B008 - frozen, never mutated
) -> ReportData:
    """Tune, evaluate and compare every controller of the report (no files written).

    ``time_domain=None`` skips the simulations (:func:`compute_time_domain`).

    Raises
    ------
    ValidationError
        For a problem tuned on measured responses (``plant.frf``): the report's studies (seven
        loads, the robust variant, mu, the time domain) are about a model.
    """
    if problem.measured is not None:
        raise ValidationError("`plant.frf`: seaopt report studies the model at loads and plants the data "
                              "do not cover; tune a measured problem with seaopt tune, or leave out `frf` to "
                              "report on its fitted model")
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    tuner = Tuner()
    progress("tuning the problem at its design load ...")
    tuned = tuner.tune(problem)
    progress(f"  {tuned.status}: Kp = {tuned.design.Kp:.4g}, wc = {tuned.design.wc:.4g} rad/s")
    robust = robust_variant(problem)
    progress("tuning the robust variant (7 loads, 0.04..10 kg m^2) ...")
    tuned_robust = tuner.tune(robust)
    d = tuned_robust.design
    progress(f"  {tuned_robust.status}: Kp = {d.Kp:.4g}, wc = {d.wc:.4g} rad/s")
    timings["tune_s"] = time.perf_counter() - t0
    progress("H-infinity DOB baseline (two routes) ...")
    t1 = time.perf_counter()
    hinf = _hinf_baseline(problem)
    progress(f"  w_c = {hinf.wc:.6g} rad/s, peak {hinf.peak:.5g}")
    progress("H-infinity full-order synthesis of the same weights ...")
    full = _full_order()
    timings["hinf_s"] = time.perf_counter() - t1
    spec = problem.spec()
    pd_spec = dataclasses.replace(spec, filt=NO_DOB)
    controllers = (
        Controller("previous H-inf", PREVIOUS_DESIGN, spec),
        Controller("report optimum", REPORT_DESIGN, spec),
        Controller("seaopt", tuned.design, spec),
        Controller("seaopt robust", tuned_robust.design, spec),
        Controller("PD only", tuned.design, pd_spec),
    )
    progress("exact metrics of 5 controllers at 7 loads, lumped and three-body plants ...")
    t2 = time.perf_counter()
    weight = problem.objective.weight
    metrics = {c.label: tuple(scenario_metrics(c.spec, c.design, ld, weight) for ld in COMPARISON_LOADS)
               for c in controllers}
    gear = three_body_actuator(problem.plant, CENTAURO_I_G)
    three_body = {
        c.label: tuple(scenario_metrics(dataclasses.replace(c.spec, actuator=gear), c.design, ld, weight)
                       for ld in COMPARISON_LOADS)
        for c in controllers
    }
    evaluations = {c.label: evaluate(problem, Kp=c.design.Kp, Kd=c.design.Kd, wc=c.design.wc, check=False)
                   for c in controllers if c.spec.filt.active}
    timings["metrics_s"] = time.perf_counter() - t2
    td = None
    if time_domain is not None:
        t3 = time.perf_counter()
        td = compute_time_domain(problem, tuned, time_domain, tuner=tuner, progress=progress)
        timings["time_domain_s"] = time.perf_counter() - t3
    return ReportData(problem, tuned, tuned_robust, controllers, metrics, three_body, evaluations, hinf,
                      full, timings, td)


def _hinf_baseline(problem: TuningProblem) -> HinfDOBResult:
    from ..robust.hinf import hinf_dob_design

    return hinf_dob_design(problem.filt)


def _full_order() -> FullOrderResult:
    from ..robust.hinf_synthesis import full_order_synthesis

    return full_order_synthesis()


# ----------------------------------------------------------------------------- tables

def metrics_table(data: ReportData, which: dict[str, tuple[ScenarioMetrics, ...]]) -> str:
    """One row per controller and load: the exact metrics."""
    header = ["controller", "I_l [kg m^2]", "stable", "w_b [rad/s]", "w_0dB [rad/s]", "PM [deg]",
              "DM [ms]", "GM [dB]", "effort [dB]", "peak H_dy [dB]", "peak H_ny [dB]", "objective"]
    rows = []
    for label, ms in which.items():
        for m in ms:
            rows.append([label, m.I_l, m.stable, m.bandwidth, m.w0db, m.phase_margin_deg,
                         1e3 * m.delay_margin_s, m.gain_margin_db, m.effort_nominal_db, m.peak_dy_db,
                         m.peak_ny_db, m.objective])
    return md_table(header, rows)


def robustness_summary(data: ReportData) -> str:
    """Per controller: worst margins on the lumped and on the three-body plant, and stability."""
    levels = data.problem.requirements.active()  # this table is about these two margins by name
    pm_req, dm_req = levels.get("phase_margin_deg", 0.0), levels.get("delay_margin_s", 0.0)
    header = ["controller", "stable (lumped)", "stable (three-body)", "min PM lumped / 3-body [deg]",
              "min DM lumped / 3-body [ms]", f"keeps PM >= {fmt(pm_req)} and "
              f"DM >= {fmt(1e3 * dm_req)} ms on the three-body plant"]
    rows = []
    for c in data.controllers:
        a, b = data.metrics[c.label], data.three_body[c.label]
        pm = (min(m.phase_margin_deg for m in a), min(m.phase_margin_deg for m in b))
        dm = (min(m.delay_margin_s for m in a), min(m.delay_margin_s for m in b))
        keeps = all(m.stable for m in b) and pm[1] >= pm_req and dm[1] >= dm_req
        rows.append([c.label, all(m.stable for m in a), all(m.stable for m in b),
                     f"{fmt(pm[0])} / {fmt(pm[1])}", f"{fmt(1e3 * dm[0])} / {fmt(1e3 * dm[1])}", keeps])
    return md_table(header, rows)


def printed_vs_computed(data: ReportData) -> list[list[Any]]:
    """The report's printed numbers beside seaopt's, with the difference and a reason."""
    spec = data.problem.spec()
    rep = data.metrics["report optimum"]
    prev = data.metrics["previous H-inf"]
    kd3 = kd_for_damping(spec.nominal, 3.0, data.problem.damping_ratio)
    kd_rep = kd_for_damping(spec.nominal, REPORT_DESIGN.Kp, data.problem.damping_ratio)
    h = data.hinf
    t = data.tuned
    rows: list[list[Any]] = [
        ["K_d at K_p = 3 (damping rule) [s]", REPORT_KD_AT_KP3, kd3,
         "report rounds; exact root-finding of the 0.875-damped pair"],
        ["K_d at K_p = 10.25 [s]", REPORT_DESIGN.Kd, kd_rep, "report used its 8th-degree fit"],
        ["previous design w_c (H-inf DOB) [rad/s]", PREVIOUS_DESIGN.wc, h.wc, "same minimax; agrees"],
        ["H-inf mixed-sensitivity peak [-]", 0.857, h.peak, "formulation.md reference"],
        ["optimum K_p [-]", REPORT_DESIGN.Kp, t.design.Kp,
         "nominal effort >= 1 + K_p: 15 dB caps K_p at 4.62"],
        ["optimum w_c [rad/s]", REPORT_DESIGN.wc, t.design.wc, "the delay margin binds at the new K_p"],
        ["report optimum: PM [deg]", 55.0, min(m.phase_margin_deg for m in rep),
         "55 deg is the worst case (at I_l = 10); 58.9 deg at 0.04"],
        ["report optimum: DM [ms]", 1.25, 1e3 * min(m.delay_margin_s for m in rep),
         "below the 1.25 ms it was designed for"],
        ["report optimum: GM", math.inf, min((m.gain_margin_db for m in rep), key=abs),
         "phase crossovers where the magnitude of L exceeds 1 at heavy loads (a lower gain margin)"],
        ["previous design: min PM over loads [deg]", 75.0, min(m.phase_margin_deg for m in prev),
         "report: 'always above 75 degrees'"],
        ["previous design: GM", math.inf, min((m.gain_margin_db for m in prev), key=abs), "agrees"],
    ]
    for r in rows:
        r.insert(3, r[2] - r[1] if math.isfinite(r[1]) and math.isfinite(r[2]) else math.nan)
    return rows


# --------------------------------------------------------------------------- sections

def passivity_table(data: ReportData) -> str:
    """Every controller's interaction port: where it is active and its worst ``cos(arg Z_p)``."""
    from ..loop.passivity import passivity

    load = data.problem.objective.design_load
    rows = []
    for c in data.controllers:
        p = passivity(c.spec, c.design, load)
        changes = ", ".join(f"{w:.4g}" for w in p.crossings)
        active = "none" if p.passive else (f"0 ... {changes}" if len(p.crossings) == 1 else changes)
        rows.append([c.label, "yes" if p.passive else "no", active, p.index, p.worst_omega])
    return md_table(["controller", "passive", "active band [rad/s] (sign changes)", "worst cos(arg Z_p)",
                     "at [rad/s]"], rows)


def frequency_section(data: ReportData, out: Path, progress: Progress) -> Section:
    """The frequency-domain figures: landscape, damping rule, Bode families, Nyquist."""
    from .. import plots

    problem, spec = data.problem, data.problem.spec()
    figs = Figures(out)
    progress("figures: objective landscape ...")
    tuner = Tuner()
    figs.save(plots.objective_landscape(problem, tuner.fit(problem), result=data.tuned), "landscape.png",
              "Objective and requirement boundaries over (K_p, w_c) at the design load (report Fig. 7)")
    figs.save(plots.damping_rule(spec.nominal, tuner.fit(problem)), "damping_rule.png",
              "Damping rule K_d(K_p) and its polynomial fit (report Fig. 5)")
    progress("figures: Bode families and Nyquist ...")
    pair = [data.tuned.design, PREVIOUS_DESIGN]
    maps = (("H_ry", "8, 16"), ("H_dy", "9, 17"), ("H_ny", "10, 18"), ("H_qly", "6"), ("L", "-"))
    for name, fig_no in maps:
        figs.save(plots.bode_family(spec, name, pair, COMPARISON_LOADS, labels=["seaopt", "previous H-inf"],
                                    phase=name in ("H_ry", "L")),
                  f"bode_{name}.png", f"{name}: seaopt (solid) vs the previous design (dashed), 7 loads "
                  f"(report Figs. {fig_no})")
    pd_spec = dataclasses.replace(spec, filt=NO_DOB)
    for name in ("H_ry", "H_dy", "H_ny"):
        figs.save(plots.bode_family([spec, pd_spec], name, [data.tuned.design, data.tuned.design],
                                    COMPARISON_LOADS, labels=["with DOB", "PD only (DOB off)"]),
                  f"bode_{name}_dob_vs_pd.png", f"{name} with and without the DOB (report Figs. 8-10)")
    figs.save(plots.nyquist(spec, data.tuned.design, COMPARISON_LOADS), "nyquist_seaopt.png",
              "Nyquist plot of L for the seaopt optimum, 7 loads (report Fig. 11)")
    figs.save(plots.nyquist(spec, PREVIOUS_DESIGN, COMPARISON_LOADS), "nyquist_previous.png",
              "Nyquist plot of L for the previous design, 7 loads")
    return Section("\n".join(["## Figures", "", *figs.markdown()]), tuple(figs.items))


#: the sections after the tables, in order; append a builder to add one
SECTIONS: tuple[SectionBuilder, ...] = (frequency_section, time_domain_section, mu_section,
                                        model_error_section)


def _json_ready(data: ReportData, sections: Sequence[Section]) -> dict[str, Any]:
    def scen(ms: tuple[ScenarioMetrics, ...]) -> list[dict[str, Any]]:
        return [scenario_dict(m) for m in ms]

    h = data.hinf
    return {
        "problem": data.problem.name,
        "tuned": data.tuned.to_dict(),
        "tuned_robust": data.tuned_robust.to_dict(),
        "controllers": {c.label: {"design": c.design.as_dict(), "dob": c.spec.filt.active}
                        for c in data.controllers},
        "metrics": {k: scen(v) for k, v in data.metrics.items()},
        "three_body": {"I_g": CENTAURO_I_G, "metrics": {k: scen(v) for k, v in data.three_body.items()}},
        "hinf_baseline": {"wc": h.wc, "peak": h.peak, "wc_control_route": h.control_wc,
                          "peak_control_route": h.control_peak, "refinements": h.refinements},
        "full_order_synthesis": {"gamma": data.full_order.gamma,
                                 "controller_order": data.full_order.controller_order,
                                 "q_order": data.full_order.q_order, "q_dc": data.full_order.q_dc_gain},
        "printed_vs_computed": [
            {"quantity": r[0], "report": json_number(r[1]), "seaopt": json_number(r[2]),
             "difference": json_number(r[3]), "reason": r[4]} for r in printed_vs_computed(data)],
        "figures": [name for sec in sections for name, _ in sec.figures],
        "timings_s": data.timings,
    } | {k: v for sec in sections for k, v in sec.results.items()}


def write_report(
    problem: TuningProblem,
    out: str | Path,
    progress: Progress = lambda _: None,
    data: ReportData | None = None,
    sections: Sequence[SectionBuilder] = SECTIONS,
) -> Path:
    """Compute the report (unless ``data`` is given) and write ``report.md``, ``results.json``, PNGs.

    ``sections`` build the parts after the tables (:data:`SECTIONS`).

    Returns
    -------
    Path
        The path of ``report.md``.
    """
    t0 = time.perf_counter()
    out = Path(out)
    if data is None:
        data = compute_report(problem, progress)
    built = []
    for i, build in enumerate(sections):
        name = getattr(build, "__name__", "section").removesuffix("_section")
        progress(f"report section {i + 1}/{len(sections)}: {name} ...")
        built.append(build(data, out, progress))
    progress("writing report.md and results.json ...")
    (out / "results.json").write_text(json.dumps(_json_ready(data, built), indent=2, allow_nan=False))
    md = out / "report.md"
    md.write_text(_markdown(data, built, time.perf_counter() - t0), encoding="utf-8")
    return md


def _markdown(data: ReportData, sections: Sequence[Section], elapsed: float) -> str:
    t, tr = data.tuned, data.tuned_robust
    head = [
        f"# seaopt report: {data.problem.name}",
        "",
        f"Generated by `seaopt report` in {elapsed:.1f} s. Exact metrics (root-found crossings, poles of "
        "the minimal loop); 7 loads log-spaced over 0.04..10 kg m^2.",
        "",
        "## Designs",
        "",
        md_table(["controller", "K_p", "K_d [s]", "w_c [rad/s]", "DOB", "meets the problem's requirements"],
                  [[c.label, c.design.Kp, c.design.Kd, c.design.wc, "yes" if c.spec.filt.active else "no",
                    (", ".join(data.evaluations[c.label].violated) or "yes")
                    if c.label in data.evaluations else "-"] for c in data.controllers]),
        "",
        f"seaopt at the design load: **{t.status}** ({t.message}); {t.solver.name}: "
        f"{t.solver.return_status} in {t.solver.iterations} iterations, build {t.solver.build_s:.2f} s, "
        f"solve {t.solver.solve_s:.3f} s.",
        f"seaopt robust (7 loads): **{tr.status}**; {tr.solver.name}: {tr.solver.return_status} in "
        f"{tr.solver.iterations} iterations.",
        "",
        f"H-infinity DOB baseline (formulation.md section 6): w_c = {data.hinf.wc:.6g} rad/s, peak "
        f"{data.hinf.peak:.5g} by CasADi/IPOPT minimax ({data.hinf.refinements} grid refinements); "
        f"python-control's norm + Brent: w_c = {data.hinf.control_wc:.6g} rad/s, peak "
        f"{data.hinf.control_peak:.5g} (report: 105.4 rad/s, about 0.857). The classic full-order "
        f"synthesis of the same weights (mixed sensitivity, column norm) reaches gamma = "
        f"{data.full_order.gamma:.4g} with a controller of order {data.full_order.controller_order}, "
        f"but its Q has Q(0) = {data.full_order.q_dc_gain:.3g}: it relaxes the DOB's Q(0) = 1, so it is no "
        "admissible DOB filter (see seaopt.robust.hinf_synthesis).",
        "",
        "## The report's numbers beside seaopt's",
        "",
        md_table(["quantity", "report", "seaopt", "difference", "why"], printed_vs_computed(data)),
        "",
        "## Robustness to the gear inertia",
        "",
        f"Every controller on the three-body plant (gear inertia I_g = {CENTAURO_I_G} kg m^2 lumped out "
        "of Table 1's I_m; the DOB keeps the lumped model):",
        "",
        robustness_summary(data),
        "",
        "## Passivity of the interaction port",
        "",
        "The actuator as the load feels it, `Z_p = -H_qly / s` (positive real part: it dissipates; the PD "
        "loop without DOB is passive at every frequency). The DOB makes the port active from DC up to a "
        "crossing; `passive = true` with `passive_above` in `[requirements]` bounds that crossing.",
        "",
        passivity_table(data),
        "",
        "## Metrics per controller and load (lumped plant)",
        "",
        metrics_table(data, data.metrics),
        "",
        "## Metrics on the three-body plant",
        "",
        metrics_table(data, data.three_body),
        "",
    ]
    head += [sec.markdown for sec in sections if sec.markdown]
    return "\n".join(head)
