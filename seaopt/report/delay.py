"""The delay study as Markdown: :func:`delay_study_markdown`.

:func:`seaopt.timedomain.delay_study.delay_study` returns a
:class:`~seaopt.timedomain.delay_study.DelayStudy` (data only); this module writes its text for
``report.md``: the simulated loop, the effective delay of the discrete implementation, one row
per design, the requirements in the discrete loop, the calibration and the verdicts.
"""

from __future__ import annotations

import math

from ..timedomain.delay_study import Check, DelayStudy

__all__ = ["delay_study_markdown"]


def _g(x: float, digits: int = 4) -> str:
    """``digits`` significant digits, "-" for nan, "inf" for either infinity.

    Not :func:`seaopt.report.markdown.fmt`, which writes "-inf": the study's text has always
    shown "inf" for both signs, and it stays as it was.
    """
    return "-" if math.isnan(x) else ("inf" if math.isinf(x) else f"{x:.{digits}g}")


def _ms(x: float) -> str:
    """Seconds shown as milliseconds (:func:`_g`)."""
    return _g(1e3 * x)


_UNIT_SCALE = {"s": (1e3, "ms")}  # requirement values shown in ms, not s

#: where the discrete-loop values come from (one line for the whole table)
_SOURCE = ("sampled loop (exact linear model): margins from L(e^jwTs), the delay margin by eigenvalues; "
           "bandwidth and |H_ry| peak from the H1 estimate of the chirp run")


def _check_cell(c: Check) -> str:
    """The measured value of one requirement and whether it holds."""
    scale, _ = _UNIT_SCALE.get(c.unit, (1.0, c.unit))
    return f"{_g(scale * c.value)} {'ok' if c.holds else '**violated**'}"


def _design_rows(st: DelayStudy) -> list[str]:
    """One row per design: its tuning, continuous and sampled margins, effort and simulation."""
    rows = ["| design | tuned with T [ms] | effort bound [dB] | K_p | K_d [s] | w_c [rad/s] | tuning | "
            "continuous DM [ms] / PM [deg] (no delay) | T_eff derived / measured [ms] | sampled DM: "
            "eigenvalues / crossover [ms] | sampled PM [deg] | sampled effort [dB] | w_b: H1 / sampled "
            "model [rad/s] | peak H_ry: H1 / sampled model [dB] | step overshoot [%] / settling [ms] | "
            "disturbance-step peak [%] |", "|" + "---|" * 16]
    for o in st.outcomes:
        d, m, e = o.design, o.discrete[0], o.effective
        dm_x = min(x.delay_margin_s for x in o.discrete)
        dm_e = min(x.delay_margin_exact_s for x in o.discrete)
        rows.append(
            f"| {o.label} | {_ms(o.tuned_delay_s)} | {_g(o.tuned_effort_db)} | {_g(d.Kp)} | {_g(d.Kd)} | "
            f"{_g(d.wc)} | {o.status} | {_ms(o.continuous_dm_s)} / {_g(o.continuous_pm_deg)} | "
            f"{_ms(e.derived_s)} / {_ms(e.measured_s)} | {_ms(dm_e)} / {_ms(dm_x)} | "
            f"{_g(min(x.phase_margin_deg for x in o.discrete))} | "
            f"{_g(max(x.effort_nominal_db for x in o.discrete))} | "
            f"{_g(o.bandwidth_sim)} / {_g(m.bandwidth)} | "
            f"{_g(o.peak_sim_db, 3)} / {_g(m.peak_ry_db, 3)} | {_g(o.step.overshoot_pct, 3)} / "
            f"{_ms(o.step.settling_time_s)} | {_g(o.disturbance.overshoot_pct, 3)} |")
    return rows


def _check_rows(st: DelayStudy) -> list[str]:
    """One row per requirement, one column per design."""
    names = [c.name for c in st.outcomes[0].checks]
    rows = ["| requirement (where measured) | limit | " + " | ".join(o.label for o in st.outcomes) + " |",
            "|" + "---|" * (2 + len(st.outcomes))]
    for name in names:
        first = st.outcomes[0].check(name)
        scale, unit = _UNIT_SCALE.get(first.unit, (1.0, first.unit))
        limit = "stable" if name == "stable" else f"{'>=' if first.sense == 'min' else '<='} " \
            f"{_g(scale * first.limit)} {unit}"
        cells = ["yes" if o.check(name).holds else "**no**" for o in st.outcomes] if name == "stable" \
            else [_check_cell(o.check(name)) for o in st.outcomes]
        rows.append(f"| {name} ({first.source}) | {limit} | " + " | ".join(cells) + " |")
    return rows


def delay_study_markdown(study: DelayStudy) -> str:
    """Effective delay, one row per design, the requirements in the discrete loop, the calibration.

    Parameters
    ----------
    study : DelayStudy
        From :func:`seaopt.timedomain.delay_study.delay_study`.

    Returns
    -------
    str
        Markdown (no heading; no trailing newline).
    """
    sp, e = study.spec, study.outcomes[0].effective
    out = [
        f"Simulated loop: Ts = {_ms(sp.Ts)} ms, controller by {sp.method}, {sp.delay_samples} delay "
        f"sample(s), computation delay {_ms(sp.computation_delay_s)} ms, {sp.plant_model} plant, "
        f"{sp.friction} friction, noise variances {sp.input_noise_var:g} / {sp.measurement_noise_var:g} "
        "N^2 m^2 (input / measurement).",
        "",
        f"**Effective delay of the discrete implementation.** Hold and delays: T_hold = n Ts + t_c + Ts/2 = "
        f"{_ms(study.hold_s)} ms; measured on an open-loop simulation (phase slope of the H1 estimate "
        f"against the continuous plant, 1-200 Hz): {_ms(study.hold_simulated_s)} ms. The discrete "
        f"controller lags the continuous one (ideal derivative) at the delay-free design's crossover "
        f"{_g(e.omega_c)} rad/s by T_ctrl = {_ms(e.controller_s)} ms (its derivative is a backward "
        f"difference: half a sample on the derivative path). Derived T_eff = T_hold + T_ctrl = "
        f"{_ms(e.derived_s)} ms; measured as the continuous minus the sampled loop's delay margin: "
        f"{_ms(e.measured_s)} ms.",
        "",
        *_design_rows(study),
        "",
        "Requirements in the discrete loop (sampled-loop values are the worst over the problem's loads; "
        "simulated ones at the smallest load, nonlinear simulation with friction and noise; "
        f"{_SOURCE}):",
        "",
        *_check_rows(study),
        "",
    ]
    if study.calibration:
        out += ["Calibration (each step retunes with the delay corrected by the sampled delay-margin "
                "shortfall and the effort bound by the sampled effort excess):", "",
                "| step | T [ms] | effort bound [dB] | tuning | K_p | w_c [rad/s] | sampled DM [ms] | "
                "sampled effort [dB] |", "|" + "---|" * 8]
        out += [f"| {k} | {_ms(c.delay_s)} | {_g(c.effort_db)} | {c.status} | {_g(c.design.Kp)} | "
                f"{_g(c.design.wc)} | {_ms(c.dm_discrete_s)} | {_g(c.effort_discrete_db)} |"
                for k, c in enumerate(study.calibration, 1)]
        out.append("")
    verdicts = [f"{o.label}: " + (("violates " + ", ".join(o.violated)) if o.violated
                                  else "meets every requirement") for o in study.outcomes]
    out.append("In the discrete loop, " + "; ".join(verdicts) + ".")
    return "\n".join(out)
