"""The report's Fig. 14 comparison: the controllers compared and their chirp runs (report section VI).

- :func:`comparison_designs` - the four controllers of the report's Fig. 14: the seaopt
  optimum, the previous design, PD only (the optimum without DOB) and "ideal" (the optimum
  on a simulation without noise, friction and delay); :func:`ideal_spec` and
  :func:`linear_spec` switch parts of a simulation off;
- :func:`chirp_experiment` - the report's chirp (linear 0.1 -> 200 Hz, 10 N m) for each, at the
  problem's smallest load (:func:`smallest_load`); :func:`chirp_cost` its estimated memory and
  time, checked against a budget before the first run (:mod:`seaopt.timedomain.sim_budget`);
- :func:`window` - a run cut to a time window (what a Fig. 14 needs, without 800k samples).

Frequencies of signals in Hz; times in s, torques in N m.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import NamedTuple

import numpy as np

from ..errors import ValidationError
from ..loop.controller import NO_DOB, Design, QFilter
from ..loop.model import Load, check_positive
from ..problem import TuningProblem
from ..references import PREVIOUS_DESIGN
from .signals import CHIRP_AMPLITUDE, CHIRP_BAND_HZ, chirp, time_grid
from .sim_budget import (
    DEFAULT_BUDGET,
    RUN_HELD_BYTES,
    RUN_PEAK_BYTES,
    SimulationBudget,
    SimulationCost,
    compile_cost,
    format_duration,
    require,
    run_cost,
)
from .simulate import simulate
from .simulation_result import SimulationResult
from .simulation_spec import SimulationSpec

__all__ = ["Variant", "ideal_spec", "linear_spec", "comparison_designs", "smallest_load", "chirp_experiment",
           "chirp_cost", "window"]


class Variant(NamedTuple):
    """One simulated controller: its design, DOB filter (``None``: the problem's) and settings.

    ``spec`` ``None`` uses the experiment's :class:`SimulationSpec`.
    """

    design: Design
    filt: QFilter | None = None
    spec: SimulationSpec | None = None


def ideal_spec(spec: SimulationSpec) -> SimulationSpec:
    """``spec`` with noise, friction, loop and computation delay switched off (limiter kept)."""
    return dataclasses.replace(spec, friction="none", load_coulomb=0.0, input_noise_var=0.0,
                               measurement_noise_var=0.0, delay_samples=0, computation_delay_s=0.0)


def linear_spec(spec: SimulationSpec) -> SimulationSpec:
    """``spec`` without noise and friction (delays, limiter, method and plant model kept)."""
    return dataclasses.replace(spec, friction="none", load_coulomb=0.0, input_noise_var=0.0,
                               measurement_noise_var=0.0)


def comparison_designs(optimum: Design, spec: SimulationSpec) -> dict[str, Variant]:
    """The report's four controllers of Fig. 14 around ``optimum``."""
    return {
        "seaopt": Variant(optimum),
        "previous": Variant(PREVIOUS_DESIGN),
        "PD only": Variant(optimum, NO_DOB),
        "ideal": Variant(optimum, None, ideal_spec(spec)),
    }


def smallest_load(problem: TuningProblem) -> Load:
    """The problem's load with the smallest inertia (the least damped loop)."""
    return min(problem.loads, key=lambda ld: ld.I_l)


def _variant(name: str, value: Variant | tuple[object, ...]) -> Variant:
    v = Variant(*value)
    if not isinstance(v.design, Design):
        raise ValidationError(f"`designs[{name!r}]` must start with a Design, got {v.design!r}")
    return v


def chirp_cost(designs: Mapping[str, Variant | tuple[object, ...]], spec: SimulationSpec,
               duration: float) -> SimulationCost:
    """Estimated memory and time of :func:`chirp_experiment` (:mod:`seaopt.timedomain.sim_budget`).

    Every finished run is kept, the one in progress needs its peak on top; each loop structure
    (delay line, friction law, substeps, plant model, DOB filter) is compiled once.

    Examples
    --------
    >>> from seaopt.references import PREVIOUS_DESIGN
    >>> spec = SimulationSpec()
    >>> chirp_cost(comparison_designs(PREVIOUS_DESIGN, spec), spec, 200.0).describe()
    '0.43 GiB and 5.8 s'
    """
    check_positive("chirp", "duration", duration, "s")
    cost, compiled, transient = SimulationCost(0.0, 0.0), set(), 0.0
    for name, value in designs.items():
        v = _variant(name, value)
        sp = v.spec or spec
        n = round(duration / sp.Ts)
        cost += run_cost(n, sp.delay_samples, held=True)
        transient = max(transient, (RUN_PEAK_BYTES - RUN_HELD_BYTES) * n)
        structure = (sp.delay_samples, sp.friction, sp.substeps, sp.plant_model, v.filt)
        if structure not in compiled:
            compiled.add(structure)
            cost += compile_cost(sp.delay_samples)
    return cost + SimulationCost(transient, 0.0)


def chirp_experiment(
    problem: TuningProblem, designs: Mapping[str, Variant | tuple[object, ...]], spec: SimulationSpec, *,
    duration: float = 200.0, seed: int = 0, band_hz: tuple[float, float] = CHIRP_BAND_HZ,
    amplitude: float = CHIRP_AMPLITUDE, progress: Callable[[str], None] | None = None,
    budget: SimulationBudget | None = DEFAULT_BUDGET,
) -> dict[str, SimulationResult]:
    """Run the report's chirp at the problem's smallest load for each named controller.

    Parameters
    ----------
    problem : TuningProblem
        Plant, loads and default DOB filter.
    designs : mapping of str to Variant
        Name -> ``(design, filt, spec)`` (:func:`comparison_designs`); ``(design, filt)`` is
        accepted too.
    spec : SimulationSpec
        Settings of every variant without its own ``spec``.
    duration : float
        Sweep and run length [s] (report: 200 s); the sweep always spans ``band_hz``.
    seed : int
        Noise seed, the same for every controller.
    progress : callable, optional
        Receives one line of text before each run (``"chirp 2/4: previous (800000 samples) ..."``).
    budget : SimulationBudget or None
        Refuse the experiment, before the first run, if :func:`chirp_cost` exceeds this (default
        2 GiB and 10 min; ``None``: no limit).

    Returns
    -------
    dict of str to SimulationResult
        In the order of ``designs``; a run whose loop diverged says so (``diverged``).

    Raises
    ------
    ValidationError
        For a bad design entry or duration, or an experiment over ``budget``.
    """
    cost = chirp_cost(designs, spec, duration)
    require(cost, budget, f"a chirp experiment of {len(designs)} runs of {format_duration(duration)}",
            "shorten the chirp or reduce `simulation.delay_samples` (or pass a larger `budget`)")
    load = smallest_load(problem)
    out = {}
    for i, (name, value) in enumerate(designs.items()):
        v = _variant(name, value)
        sp = v.spec or spec
        t = time_grid(duration, sp.Ts)
        if progress is not None:
            progress(f"chirp {i + 1}/{len(designs)}: {name} ({t.size} samples) ...")
        r = chirp(t, band_hz[0], band_hz[1], T=duration, amplitude=amplitude)
        del t  # the run has its own time vector
        out[name] = simulate(problem, v.design, sp, r, load=load, seed=seed, filt=v.filt, progress=False,
                             budget=None)  # within the experiment's budget, checked above
    return out


def window(result: SimulationResult, t0: float, t1: float) -> SimulationResult:
    """``result`` restricted to ``t0 <= t <= t1`` [s] (copies: the full run can be released).

    Examples
    --------
    >>> from seaopt.loop.controller import Design
    >>> from seaopt.loop.model import TABLE1
    >>> spec = SimulationSpec(friction="none", input_noise_var=0.0)
    >>> run = simulate(TABLE1, Design(Kp=4.0, Kd=0.02, wc=400.0), spec, np.ones(400), load=Load(I_l=0.04))
    >>> window(run, 0.01, 0.02).t.size
    41
    """
    keep = (result.t >= t0 - 1e-12) & (result.t <= t1 + 1e-12)
    if np.count_nonzero(keep) < 2:
        raise ValidationError(f"the window [{t0}, {t1}] s holds fewer than 2 samples of the run")
    arrays = {f.name: getattr(result, f.name)[keep].copy() for f in dataclasses.fields(result)
              if isinstance(getattr(result, f.name), np.ndarray)}
    return dataclasses.replace(result, **arrays)
