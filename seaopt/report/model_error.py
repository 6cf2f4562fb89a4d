"""The report's model-error section: designs on the three-body plant and over a parameter box.

It runs :func:`seaopt.robust.model_error.model_error_study` on the report's designs (the previous
H-infinity design, the tuned and the load-robust optimum) and writes its table, the robust loop's
rounds and the Monte-Carlo histograms of the lumped and the box-robust optimum.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..json_form import json_ready
from ..references import CENTAURO_I_G, PREVIOUS_DESIGN
from .data import Figures, Progress, ReportData, Section
from .markdown import fmt, md_table

__all__ = ["model_error_section"]


def _rows(study: Any) -> list[list[Any]]:
    out = []
    for r in study.rows:
        worst = r.worst_goal()
        out.append([r.label, r.design.Kp, r.design.wc, r.objective, r.three_body_pm, 1e3 * r.three_body_dm,
                    "yes" if r.three_body_ok else "no", f"{worst[0]} {fmt(worst[1])}",
                    f"{100.0 * r.monte_carlo.fraction:.1f} %"])
    return out


def model_error_section(data: ReportData, out: Path, progress: Progress) -> Section:
    """Lumped optimum vs the three-body- and box-robust optima vs the previous H-infinity design."""
    from .. import plots
    from ..robust.model_error import BOX_LOADS, model_error_study

    designs = {"previous H-inf": PREVIOUS_DESIGN, "seaopt": data.tuned.design,
               "seaopt robust (loads)": data.tuned_robust.design}
    study = model_error_study(data.problem, designs, CENTAURO_I_G, progress=progress)
    figs = Figures(out)
    for r in study.rows:
        if r.label in ("seaopt", "seaopt box-robust"):
            name = "monte_carlo_" + r.label.replace(" ", "_").replace("-", "_") + ".png"
            figs.save(plots.monte_carlo_histogram(r.monte_carlo, r.label), name,
                      f"Monte-Carlo over the box: {r.label}")
    rr = study.robust
    box = ", ".join(f"{n} [{lo:.4g}, {hi:.4g}]" for n, (lo, hi) in zip(study.box.names, study.box.bounds(),
                                                                         strict=True))
    loads = ", ".join(f"{ld.I_l:.3g}" for ld in BOX_LOADS)
    samples = study.rows[0].monte_carlo.samples
    text = [
        "# Model error: the three-body plant and a parameter box",
        "",
        f"Every design's DOB implements the lumped model. Three-body: {study.gear.label} on the problem's "
        f"loads. Box: {box} at loads {loads} kg m^2; worst point per goal by corners, centre and Powell "
        f"searches, and {samples} seeded Monte-Carlo samples. 'seaopt three-body' is tuned with the "
        f"three-body plant as a scenario ({study.three_body.status}); 'seaopt box-robust' by the "
        f"worst-case loop ({rr.status}, {len(rr.rounds)} round(s), {rr.seconds:.1f} s).",
        "",
        md_table(["design", "K_p", "w_c [rad/s]", "objective [s/rad]", "three-body PM [deg]",
                  "three-body DM [ms]", "meets on three-body", "worst goal in box (normalised)",
                  "Monte-Carlo met"], _rows(study)),
        "",
        *figs.markdown(),
    ]
    results = {"model_error": json_ready({
        "three_body_status": study.three_body.status, "robust_status": rr.status,
        "rows": [{"label": r.label, "design": r.design.as_dict(), "objective": r.objective,
                  "three_body_pm_deg": r.three_body_pm, "three_body_dm_s": r.three_body_dm,
                  "three_body_ok": r.three_body_ok, "box_worst": r.box_worst,
                  "monte_carlo_fraction": r.monte_carlo.fraction} for r in study.rows]})}
    return Section("\n".join(text), tuple(figs.items), results)
