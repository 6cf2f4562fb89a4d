"""The mu results on disk: ``seaopt mu`` (mu.md, mu.json, PNGs) and the report's mu section.

- :func:`write_mu` - :func:`seaopt.robust.mu_study.mu_study` of its standard designs (the previous
  H-infinity design, the tuned and the scenario-robust optimum, PD only; mu-analysis and the mu
  NLP, each verified by the exact scenario evaluator) and, with ``synthesize``, the D-K
  mu-synthesis of the report's section 3.2 (:func:`seaopt.robust.dk_study.dk_study`);
- :func:`mu_section` - the same study as a section of ``seaopt report`` (it reuses the
  report's tunings instead of tuning again).

The studies return data only; their text is :func:`seaopt.report.mu_tables.mu_study_markdown` and
:func:`seaopt.report.dk.dk_study_markdown`, their figures :func:`seaopt.plots.mu.mu_figures` and
:func:`seaopt.plots.dk.dk_figures` (matplotlib, imported when the figures are made).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import SeaoptError
from ..json_form import json_ready
from ..loop.controller import Design
from ..problem import TuningProblem
from .data import Figures, Progress, ReportData, Section
from .dk import dk_study_markdown
from .mu_tables import mu_study_markdown

if TYPE_CHECKING:  # the studies are imported when they run; only their types are named here
    from ..robust.mu_lti import ControllerMu
    from ..robust.mu_study import MuStudy

__all__ = ["write_mu", "mu_section"]

_CAPTIONS = {
    "mu": "Robust-stability and robust-performance mu (upper and lower bounds) over frequency",
    "cover": "Load uncertainty: |P(I_l)/P_n - 1| over the load range and the multiplicative cover",
    "mu_iterations": "D-K iteration: mu upper bound over frequency per iteration",
    "controller_bode": "The mu controller beside the PD + DOB designs (Bode)",
    "control_signal": "Control signal per reference |u/r| of every design (red: the Nyquist frequency)",
}


def _study(problem: TuningProblem, tuned: tuple[Design, Design] | None, synthesize: bool,
           progress: Progress) -> tuple[list[str], dict[str, Any], dict[str, Any]]:
    """Markdown parts, JSON and figures of the mu study (and the D-K study).

    ``tuned``: the already tuned ``(optimum, robust)`` designs, else the study tunes them.
    """
    from ..plots.mu import mu_figures
    from ..robust.mu_study import mu_study

    what = "the mu NLP" if tuned else "tuning two designs, the mu NLP"
    progress(f"mu-analysis of the designs ({what}) ...")
    study = mu_study(problem, tuned=tuned, progress=progress)
    optimum = next(d.design for d in study.designs if d.name == "seaopt")
    md = ["## mu-analysis over the load range", "", mu_study_markdown(study)]
    data: dict[str, Any] = {"mu": study.to_dict()}
    progress("mu figures ...")
    figures: dict[str, Any] = dict(mu_figures(study))
    if synthesize:
        from ..plots.dk import dk_figures
        from ..robust.dk_study import dk_study
        from ..robust.mu_lti import analyse_controller

        progress("D-K mu-synthesis (report section 3.2): K and D steps, then the exact, sampled and "
                 "simulated checks ...")
        dk = dk_study(problem, optimum=optimum, progress=progress)  # a line per iteration and check
        progress("the mu controller in the analysis above ...")
        view = analyse_controller(problem, study.setup, "mu controller", dk.dk.controller)
        md += ["", "# mu-synthesis by D-K iteration", "", dk_study_markdown(dk), "",
               "## The mu controller in the analysis above", "", _controller_row(view, study)]
        data["dk"] = dk.to_dict()
        data["dk"]["analysis"] = {"mu_rs_peak": float(view.rs.max()), "mu_rp_upper_peak": view.rp_peak,
                                  "mu_rp_lower_peak": float(view.rp_lower.max()),
                                  "scenario_worst_peak": view.scenario_peak,
                                  "all_sampled_loads_stable": all(view.stable_loads)}
        progress("D-K figures ...")
        figures.update(dk_figures(dk))
    return md, json_ready(data), figures


def _controller_row(view: ControllerMu, study: MuStudy) -> str:
    """The D-K controller's mu and scenario peaks beside the PD + DOB designs of ``study``."""
    lines = ["Same uncertainty model and error weight W_e as the table above. The PD + DOB rows measure "
             "the deviation from their own nominal tracking, the mu controller's from the report's PD "
             "loop (K_p = 3, K_d = 0.019), its D-K target. Stability per load from the poles.", "",
             "| design | mu_RS peak | mu_RP upper | mu_RP lower | worst sampled deviation "
             "| all loads stable |", "|---|---|---|---|---|---|"]
    lines.append(f"| {view.name} | {float(view.rs.max()):.4g} | {view.rp_peak:.4g} | "
                 f"{float(view.rp_lower.max()):.4g} | {view.scenario_peak:.4g} | {all(view.stable_loads)} |")
    lines += [f"| {d.name} | {d.rs_peak:.4g} | {d.rp_peak:.4g} | {d.rp_lower_peak:.4g} | "
              f"{d.scenario_peak:.4g} | {all(d.stable_loads)} |" for d in study.designs]
    return "\n".join(lines)


def write_mu(problem: TuningProblem, out: str | Path, *, synthesize: bool = False,
             progress: Progress = lambda _: None) -> Path:
    """Run the mu study (and D-K with ``synthesize``), write mu.md, mu.json and PNGs to ``out``.

    Returns
    -------
    Path
        The path of ``mu.md``.
    """
    out = Path(out)
    md, data, figures = _study(problem, None, synthesize, progress)
    progress(f"writing mu.md, mu.json and {len(figures)} figures ...")
    figs = Figures(out)
    for name, fig in figures.items():
        figs.save(fig, f"{name}.png", _CAPTIONS.get(name, name))
    text = "\n".join([f"# mu-analysis of `{problem.name}`", "", *md, "", "## Figures", "", *figs.markdown()])
    path = out / "mu.md"
    try:
        path.write_text(text + "\n", encoding="utf-8")
        (out / "mu.json").write_text(json.dumps(data, indent=2, allow_nan=False) + "\n")
    except OSError as err:
        raise SeaoptError(f"cannot write to {out}: {err.strerror or err}") from err
    return path


def mu_section(data: ReportData, out: Path, progress: Progress) -> Section:
    """The report's mu section: the mu study of its tuned designs (no D-K: ``seaopt mu --synthesize``)."""
    tuned = (data.tuned.design, data.tuned_robust.design)
    md, results, figures = _study(data.problem, tuned, False, progress)
    figs = Figures(out)
    for name, fig in figures.items():
        figs.save(fig, f"mu_{name}.png", _CAPTIONS.get(name, name))
    text = "\n".join(["# Structured singular value (mu)", "", *md[1:], "", *figs.markdown()])
    return Section(text, tuple(figs.items), results)
