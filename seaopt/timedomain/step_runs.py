"""Simulated step experiments: a reference step and an input-disturbance step, and their metrics.

Metrics by :func:`seaopt.timedomain.signals.step_metrics` and
:func:`seaopt.timedomain.signals.disturbance_metrics`; times in s, torques in N m.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..loop.controller import Design, QFilter
from ..loop.model import Load
from ..problem import TuningProblem
from .chirp_runs import smallest_load
from .signals import CHIRP_AMPLITUDE, StepMetrics, disturbance_metrics, step, step_metrics, time_grid
from .simulate import simulate
from .simulation_result import SimulationResult
from .simulation_spec import SimulationSpec

__all__ = ["StepExperiment", "step_experiment"]


class StepExperiment(NamedTuple):
    """Metrics of a reference step and of an input-disturbance step, and the two runs."""

    reference: StepMetrics
    disturbance: StepMetrics
    reference_run: SimulationResult
    disturbance_run: SimulationResult


def step_experiment(
    problem: TuningProblem, design: Design, spec: SimulationSpec, *, seed: int = 0,
    filt: QFilter | None = None, load: Load | None = None, amplitude: float = CHIRP_AMPLITUDE,
    duration: float = 2.0, t_step: float = 0.1,
) -> StepExperiment:
    """A reference step and, separately, an input-disturbance step of ``amplitude`` [N m] at ``t_step``.

    At ``load`` (default the problem's smallest), ``duration`` [s] each; the final value is the
    mean over the last 5 % of the run (:func:`seaopt.timedomain.signals.step_metrics`).
    """
    load = smallest_load(problem) if load is None else load
    t = time_grid(duration, spec.Ts)
    s = step(t, amplitude, t_step)
    ref = simulate(problem, design, spec, s, load=load, seed=seed, filt=filt, progress=False)
    dist = simulate(problem, design, spec, np.zeros_like(s), load=load, seed=seed, disturbance=s, filt=filt,
                    progress=False)
    return StepExperiment(step_metrics(ref), disturbance_metrics(dist), ref, dist)
