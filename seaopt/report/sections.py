"""Sections of ``report.md`` after its tables, and the time-domain section (report section VI).

- :class:`Section` - one part: markdown, the figures it embeds and its share of
  ``results.json``; a section builder is ``(data, out, progress) -> Section``
  (:data:`seaopt.report.build.SECTIONS` lists them in order);
- :func:`compute_time_domain` - the simulations behind the time-domain section: the chirp of
  the report's Fig. 14 for its four controllers (kept as time windows, not 800,000-sample
  runs), their H1 estimates, reference and disturbance steps, the FRF offset
  (:func:`seaopt.timedomain.experiments.frf_offset`) and the delay study
  (:func:`seaopt.timedomain.delay_study.delay_study`);
- :func:`time_domain_section` - its figures (Figs. 14 and 15 analogues) and text.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..evaluate import json_ready
from ..problem import TuningProblem
from ..timedomain.delay_study import DelayStudy, delay_study
from ..timedomain.experiments import (
    FrfOffset,
    chirp_experiment,
    comparison_designs,
    frf_estimate,
    frf_offset,
    smallest_load,
    step_experiment,
    window,
)
from ..timedomain.sampled_loop import discrete_loop
from ..timedomain.signals import StepMetrics
from ..timedomain.simulate import SimulationResult, SimulationSpec
from ..tuning.solve import Tuner, TuneResult

if TYPE_CHECKING:  # report imports this module; the type is only named here
    from .build import ReportData

__all__ = ["Section", "SectionBuilder", "Figures", "fmt", "md_table", "TimeDomainOptions", "TimeDomainData",
           "compute_time_domain", "time_domain_section"]

Progress = Callable[[str], None]


def fmt(x: float, digits: int = 4) -> str:
    """A table cell: ``digits`` significant digits, "-" for nan, "yes"/"**no**" for booleans."""
    if isinstance(x, bool):
        return "yes" if x else "**no**"
    if math.isnan(x):
        return "-"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:.{digits}g}"


def md_table(header: list[str], rows: list[list[Any]]) -> str:
    """A markdown table; non-string cells through :func:`fmt`."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(c if isinstance(c, str) else fmt(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


@dataclass(frozen=True)
class Section:
    """One part of ``report.md`` after the tables: markdown, the figures it embeds, its JSON."""

    markdown: str
    figures: tuple[tuple[str, str], ...] = ()
    results: dict[str, Any] = field(default_factory=dict)


SectionBuilder = Callable[["ReportData", Path, Progress], Section]


class Figures:
    """Saves figures into ``out`` and remembers ``(file name, caption)``."""

    def __init__(self, out: Path) -> None:
        self.out = out
        self.items: list[tuple[str, str]] = []

    def save(self, fig: Any, name: str, caption: str) -> None:
        """Write ``fig`` as ``out/name`` and list it under ``caption``."""
        from .. import plots

        plots.save(fig, self.out / name)
        self.items.append((name, caption))

    def markdown(self) -> list[str]:
        """Markdown lines embedding every saved figure under its caption."""
        lines: list[str] = []
        for name, caption in self.items:
            lines += [f"### {caption}", "", f"![{caption}]({name})", ""]
        return lines


@dataclass(frozen=True, kw_only=True)
class TimeDomainOptions:
    """Sizes of the time-domain section.

    Parameters
    ----------
    spec : SimulationSpec
        The simulated loop (default: 4 kHz, Tustin, Coulomb friction, the report's noise).
    chirp_duration : float
        Length of every chirp [s] (report: 200 s, 800,000 samples, ~0.5 s each).
    step_duration : float
        Length of each step run [s].
    window : (float, float)
        Time window of the Fig. 14 analogue [s] (report: 10 ... 10.5 s, ~10 Hz).
    offset_duration : float
        Length of the linear, noise-free chirp of the FRF-offset analysis [s]; its estimate
        needs the full sweep (a 20 s sweep leaves ~0.5 dB of estimation error at 80-190 Hz,
        200 s ~0.01 dB) and costs ~0.5 s.
    hold_only : bool
        Tune the delay study's "hold only" design too (one more tuning).
    seed : int
        Noise seed of every run.
    """

    spec: SimulationSpec = field(default_factory=SimulationSpec)
    chirp_duration: float = 200.0
    step_duration: float = 2.0
    window: tuple[float, float] = (10.0, 10.5)
    offset_duration: float = 200.0
    hold_only: bool = True
    seed: int = 0


@dataclass(frozen=True, kw_only=True, eq=False)
class TimeDomainData:
    """What the time-domain section shows (windows of the runs, not the 800,000-sample runs)."""

    options: TimeDomainOptions
    windows: dict[str, SimulationResult]
    frf: dict[str, tuple[np.ndarray, np.ndarray]]
    steps: dict[str, tuple[StepMetrics, StepMetrics]]
    offset: FrfOffset
    study: DelayStudy


def compute_time_domain(
    problem: TuningProblem, tuned: TuneResult, options: TimeDomainOptions, *, tuner: Tuner | None = None,
    progress: Progress = lambda _: None,
) -> TimeDomainData:
    """Chirps and steps of the report's four controllers, the FRF offset, and the delay study."""
    spec, o = options.spec, options
    variants = comparison_designs(tuned.design, spec)
    progress(f"time domain: {len(variants)} chirps of {o.chirp_duration:g} s ...")
    runs = chirp_experiment(problem, variants, spec, duration=o.chirp_duration, seed=o.seed)
    windows = {k: window(r, *o.window) for k, r in runs.items()}
    frf = {k: frf_estimate(r) for k, r in runs.items()}
    del runs  # 10 arrays of 800,000 samples per run
    progress("time domain: reference and disturbance steps ...")
    steps = {}
    for name, v in variants.items():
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
        td.study.markdown(),
        "",
    ]
    return "\n".join(lines)
