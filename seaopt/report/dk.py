"""The D-K iteration and the D-K study as Markdown.

- :func:`dk_result_markdown` - the per-iteration table of a
  :class:`~seaopt.robust.dk.DKResult` (:func:`seaopt.robust.dk.dk_iteration`);
- :func:`dk_study_markdown` - a :class:`~seaopt.robust.dk_study.DKStudy`
  (:func:`seaopt.robust.dk_study.dk_study`): that table, the exact scenario check, the
  frequency content, the sampled loop and the nonlinear simulations.

The robust modules return data only; ``seaopt mu --synthesize`` writes this text to ``mu.md``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # only the types are named: the study is imported when it runs (seaopt.report.mu)
    from ..robust.dk import DKResult
    from ..robust.dk_study import DKStudy

__all__ = ["dk_result_markdown", "dk_study_markdown"]


def dk_result_markdown(result: DKResult) -> str:
    """The per-iteration table, the returned controller marked, and the stop reason.

    Parameters
    ----------
    result : DKResult
        From :func:`seaopt.robust.dk.dk_iteration`.

    Returns
    -------
    str
        Markdown (no heading); with a balanced truncation, its order and mu peak.
    """
    head = ("| it | gamma | mu peak | mu lower | omega_peak [rad/s] | D order | K order | SB10AD calls "
            "| K route | time [s] |")
    rows = [head, "|" + "---|" * 10]
    for it in result.iterations:
        mark = " *" if it.iteration == result.iterations[result.best].iteration else ""
        rows.append(f"| {it.iteration}{mark} | {it.gamma:.4f} | {it.mu_peak:.4f} | "
                    f"{it.mu_lower_peak:.4f} | {it.omega_peak:.4g} | {it.fit_order} | "
                    f"{it.controller_order} | {it.bisection_steps} | {it.route} | {it.elapsed_s:.1f} |")
    text = "\n".join(rows) + f"\n\n`*` returned controller; stopped: {result.stop_reason}."
    if result.reduced_controller is not None and result.reduced_mu is not None:
        text += (f" Balanced truncation to {result.reduced_controller.nstates} states: mu peak "
                 f"{result.reduced_mu.peak:.4f}.")
    return text


def dk_study_markdown(study: DKStudy) -> str:
    """Iteration table, exact check, frequency content, discrete and simulated behaviour.

    Parameters
    ----------
    study : DKStudy
        From :func:`seaopt.robust.dk_study.dk_study`.

    Returns
    -------
    str
        Markdown with one ``##`` heading per part.
    """
    out = ["## D-K iteration", "", dk_result_markdown(study.dk), "",
           "## Exact scenario check (no Pade, no cover)",
           "", f"Loop delay T = {study.loop_delay_s * 1e3:.3g} ms; robust (every load stable with T): "
           f"**{study.robust}**.", "",
           "| I_l [kg m^2] | max Re(pole) [rad/s] | DM [ms] | PM [deg] | crossover [rad/s] | stable "
           "| max abs(u/r) [dB] |", "|---|---|---|---|---|---|---|"]
    for c in study.scenarios:
        load = "nominal" if math.isnan(c.I_l) else f"{c.I_l:.4g}"
        out.append(f"| {load} | {c.spectral_abscissa:.4g} | {c.delay_margin_s * 1e3:.4g} | "
                   f"{c.phase_margin_deg:.3g} | {c.crossover:.4g} | {c.stable} | "
                   f"{c.effort_peak_db:.3g} |")
    out += ["", "## Frequency content", "",
            f"Controller order {study.controller_order}; fastest pole {study.fastest_pole_rad_s:.4g} rad/s "
            f"vs the Nyquist frequency pi/Ts = {study.nyquist_rad_s:.4g} rad/s; |K_y| peaks at "
            f"{study.k_y_peak_rad_s:.4g} rad/s ({study.k_y_peak_db:.3g} dB), and is "
            f"{study.k_y_nyquist_db:.3g} dB at pi/Ts.", "",
            "| design | nominal max abs(u/r) [dB] |", "|---|---|"]
    out += [f"| {k} | {v:.3g} |" for k, v in study.effort_peaks_db.items()]
    worst = min(study.scenarios, key=lambda c: c.delay_margin_s)
    lags = ", ".join(f"{m} {1e3 * v:.3g} ms" for m, v in study.discretisation_lag_s.items())
    out += ["", "## Sampled loop", "",
            f"Smallest delay margin {1e3 * worst.delay_margin_s:.4g} ms at {worst.crossover:.4g} rad/s; "
            f"the sampled loop adds one sample ({1e3 * study.Ts:.3g} ms) per delay sample, the plant's "
            f"zero-order hold ({0.5e3 * study.Ts:.3g} ms) and the controller discretisation's lag there "
            f"({lags}).", "",
            "| discretisation | delay [samples] | I_l [kg m^2] | spectral radius |", "|---|---|---|---|"]
    out += [f"| {d.method} | {d.delay_samples} | {d.I_l:.4g} | {d.spectral_radius:.8f} |"
            for d in study.discrete]
    out += ["", "## Nonlinear simulation (1 N m step, smallest load)", "",
            "| effects, discretisation | delay [samples] | bounded | max abs(y) [N m] | max abs(u) [N m] "
            "| saturated [%] | final error [N m] |", "|---|---|---|---|---|---|---|"]
    out += [f"| {s.label} | {s.delay_samples} | {s.bounded} | {s.y_max:.4g} | {s.u_max:.4g} | "
            f"{100 * s.saturation_duty:.3g} | {s.final_error:.3g} |" for s in study.simulations]
    return "\n".join(out)
