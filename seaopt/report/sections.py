"""The time-domain section of ``report.md`` (report section VI) and the simulations behind it.

A section is a :class:`~seaopt.report.data.Section` built by ``(data, out, progress) -> Section``
(:data:`seaopt.report.build.SECTIONS` lists them in order); this one is

- :func:`compute_time_domain` - the simulations behind the time-domain section: the chirp of
  the report's Fig. 14 for its four controllers (kept as time windows, not 800,000-sample
  runs), their H1 estimates, reference and disturbance steps, the FRF offset
  (:func:`seaopt.timedomain.experiments.frf_offset`) and the delay study
  (:func:`seaopt.timedomain.delay_study.delay_study`);
- :func:`time_domain_section` - its figures (Figs. 14 and 15 analogues) and text.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from ..json_form import json_ready
from ..problem import TuningProblem
from ..timedomain.delay_study import delay_study
from ..timedomain.experiments import (
    chirp_experiment,
    comparison_designs,
    frf_estimate,
    frf_offset,
    smallest_load,
    step_experiment,
    window,
)
from ..timedomain.sampled_loop import discrete_loop
from ..tuning.result import TuneResult
from ..tuning.solve import Tuner
from .data import Figures, Progress, ReportData, Section, TimeDomainData, TimeDomainOptions
from .delay import delay_study_markdown
from .markdown import md_table

__all__ = ["compute_time_domain", "time_domain_section"]


def compute_time_domain(
    problem: TuningProblem, tuned: TuneResult, options: TimeDomainOptions, *, tuner: Tuner | None = None,
    progress: Progress = lambda _: None,
) -> TimeDomainData:
    """Chirps and steps of the report's four controllers, the FRF offset, and the delay study."""
    spec, o = options.spec, options
    variants = comparison_designs(tuned.design, spec)
    progress(f"time domain: {len(variants)} chirps of {o.chirp_duration:g} s ...")
    runs = chirp_experiment(problem, variants, spec, duration=o.chirp_duration, seed=o.seed,
                            progress=lambda line: progress(f"time domain: {line}"))
    progress(f"time domain: H1 estimates of {len(runs)} chirps ...")
    windows = {k: window(r, *o.window) for k, r in runs.items()}
    frf = {k: frf_estimate(r) for k, r in runs.items()}
    del runs  # 10 arrays of 800,000 samples per run
    steps = {}
    for i, (name, v) in enumerate(variants.items()):
        progress(f"time domain: reference and disturbance steps {i + 1}/{len(variants)}: {name} ...")
        st = step_experiment(problem, v.design, v.spec or spec, seed=o.seed, filt=v.filt,
                             duration=o.step_duration)
        steps[name] = (st.reference, st.disturbance)
    progress("time domain: the simulated FRF against its models ...")
    offset = frf_offset(problem, tuned.design, spec, duration=o.offset_duration, seed=o.seed)
    study = delay_study(problem, spec, tuner=tuner, delay_free=tuned, hold_only=o.hold_only,
                        chirp_duration=o.chirp_duration, step_duration=o.step_duration, seed=o.seed,
                        progress=progress)
    return TimeDomainData(options=o, windows=windows, frf=frf, steps=steps, offset=offset, study=study)


def time_domain_section(data: ReportData, out: Path, progress: Progress) -> Section:
    """Report section VI: chirp window, simulated FRF, steps, the FRF offset and the delay study."""
    td = data.time_domain
    if td is None:
        return Section("")
    from ..plots.time import frf_overlay, time_window

    progress("figures: time domain ...")
    figs = Figures(out)
    t0, t1 = td.options.window
    figs.save(time_window(td.windows, t0, t1), "chirp_window.png",
              f"Chirp response {t0:g}-{t1:g} s of four controllers (report Fig. 14)")
    load, design = smallest_load(data.problem), data.tuned.design
    w, H = td.frf["seaopt"]
    exact = discrete_loop(data.problem, design, td.options.spec, load).response("H_ry", w)
    figs.save(frf_overlay(w, H, data.problem.spec(), design, load, td.offset.effective_s,
                          label="seaopt, simulated (H1, friction and noise)",
                          models={"exact discrete closed loop": exact}),
              "frf_simulated.png", "Simulated FRF of the seaopt optimum beside the continuous H_ry without "
              f"and with the effective delay {1e3 * td.offset.effective_s:.3g} ms and the exact discrete "
              "closed loop (report Fig. 15)")
    md = _time_domain_markdown(data, td, figs)
    results = {"time_domain": {
        "options": {"chirp_duration": td.options.chirp_duration, "step_duration": td.options.step_duration,
                    "spec": td.study.to_dict()["spec"]},
        "steps": {k: {"reference": dataclasses.asdict(a), "disturbance": dataclasses.asdict(b)}
                  for k, (a, b) in td.steps.items()},
        "frf_offset": {f"{lo:g}-{hi:g} Hz": td.offset.errors((lo, hi)) for lo, hi in _OFFSET_BANDS},
        "delay_study": td.study.to_dict()}}
    return Section(md, tuple(figs.items), json_ready(results))


_OFFSET_BANDS = ((1.0, 10.0), (10.0, 80.0), (80.0, 200.0), (80.0, 190.0))


def _steps_table(td: TimeDomainData) -> str:
    rows = [[name, a.overshoot_pct, 1e3 * a.settling_time_s, a.steady_state_error, b.overshoot_pct,
             1e3 * b.settling_time_s, b.steady_state_error] for name, (a, b) in td.steps.items()]
    return md_table(["controller", "step overshoot [%]", "step settling (2 %) [ms]", "step error [N m]",
                      "disturbance peak [% of step]", "disturbance settling [ms]", "disturbance error [N m]"],
                     rows)


def _time_domain_markdown(data: ReportData, td: TimeDomainData, figs: Figures) -> str:
    sp, o = td.options.spec, td.offset
    amp = 10.0
    lines = [
        "## Time domain (report section VI)",
        "",
        f"Simulated loop: Ts = {1e3 * sp.Ts:g} ms, controller discretised by {sp.method}, {sp.delay_samples} "
        f"delay sample(s) and {1e3 * sp.computation_delay_s:g} ms computation delay, {sp.friction} friction "
        f"(d_cm = {data.problem.plant.d_cm:g} N m), noise variances {sp.input_noise_var:g} / "
        f"{sp.measurement_noise_var:g} N^2 m^2; linear chirp 0.1-200 Hz, {amp:g} N m, "
        f"{td.options.chirp_duration:g} s, at I_l = {smallest_load(data.problem).I_l:g} kg m^2. "
        "\"ideal\" is the seaopt optimum without noise, friction and delay; \"PD only\" without the DOB.",
        "",
        *figs.markdown(),
        "### Steps (10 N m reference step; 10 N m input-disturbance step, reference zero)",
        "",
        _steps_table(td),
        "",
        "### Where the simulated FRF's offset comes from",
        "",
        o.explanation() + " Per band (max |dB| / mean dB, max |deg| of the estimate against each model):",
        "",
        o.markdown(_OFFSET_BANDS),
        "",
        "### Delay-aware against delay-free tuning in the discrete loop",
        "",
        "The report: \"delay has a large impact and should be considered in the controller design\". "
        "Each design tuned by seaopt (the continuous NLP, loop delay T as e^(-j w T)) and measured in the "
        "sampled loop (exact discrete model; delay margin from its eigenvalues) and in the nonlinear "
        "simulation (see seaopt.timedomain.delay_study):",
        "",
        delay_study_markdown(td.study),
        "",
    ]
    return "\n".join(lines)
