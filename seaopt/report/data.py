"""The data of ``seaopt report``: what is computed once and what each section returns.

- :class:`ReportData` - every controller, metric and study behind ``report.md`` and ``results.json``
  (:func:`seaopt.report.build.compute_report`); :class:`Controller` one named controller of it, and
  :class:`TimeDomainData` (sized by :class:`TimeDomainOptions`) its simulations;
- :class:`Section` - one part of ``report.md`` after the tables: markdown, the figures it embeds and its
  share of ``results.json``; a :data:`SectionBuilder` is ``(data, out, progress) -> Section``
  (:data:`seaopt.report.build.SECTIONS` lists them in order);
- :class:`Figures` - saves a section's figures and lists them for its markdown.

The builders (:mod:`seaopt.report.build`, :mod:`seaopt.report.sections`, :mod:`seaopt.report.mu`) import
this module; it imports none of them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..evaluate import Evaluation
from ..loop.controller import Design
from ..loop.metrics import ScenarioMetrics
from ..loop.responses import LoopSpec
from ..problem import TuningProblem
from ..timedomain.delay_study import DelayStudy
from ..timedomain.experiments import FrfOffset
from ..timedomain.signals import StepMetrics
from ..timedomain.simulate import SimulationResult, SimulationSpec
from ..tuning.result import TuneResult

if TYPE_CHECKING:  # the robust results are imported when computed; only their types are named here
    from ..robust.hinf import HinfDOBResult
    from ..robust.hinf_synthesis import FullOrderResult

__all__ = ["Progress", "Controller", "ReportData", "TimeDomainOptions", "TimeDomainData", "Section",
           "SectionBuilder", "Figures"]

#: receives one line of progress text
Progress = Callable[[str], None]


@dataclass(frozen=True)
class Controller:
    """A named controller: design and the loop structure it runs in (DOB or PD only)."""

    label: str
    design: Design
    spec: LoopSpec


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


@dataclass(frozen=True)
class ReportData:
    """Everything ``report.md`` and ``results.json`` show."""

    problem: TuningProblem
    tuned: TuneResult
    tuned_robust: TuneResult
    controllers: tuple[Controller, ...]
    metrics: dict[str, tuple[ScenarioMetrics, ...]]
    three_body: dict[str, tuple[ScenarioMetrics, ...]]
    evaluations: dict[str, Evaluation]
    hinf: HinfDOBResult
    full_order: FullOrderResult
    timings: dict[str, float]
    time_domain: TimeDomainData | None = None


@dataclass(frozen=True)
class Section:
    """One part of ``report.md`` after the tables: markdown, the figures it embeds, its JSON."""

    markdown: str
    figures: tuple[tuple[str, str], ...] = ()
    results: dict[str, Any] = field(default_factory=dict)


SectionBuilder = Callable[[ReportData, Path, Progress], Section]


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
