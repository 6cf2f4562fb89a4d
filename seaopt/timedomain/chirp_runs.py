"""The report's Fig. 14 comparison: the controllers compared and their chirp runs (report section VI).

- :func:`comparison_designs` - the four controllers of the report's Fig. 14: the seaopt
  optimum, the previous design, PD only (the optimum without DOB) and "ideal" (the optimum
  on a simulation without noise, friction and delay); :func:`ideal_spec` and
  :func:`linear_spec` switch parts of a simulation off;
- :func:`chirp_experiment` - the report's chirp (linear 0.1 -> 200 Hz, 10 N m) for each, at the
  problem's smallest load (:func:`smallest_load`);
- :func:`window` - a run cut to a time window (what a Fig. 14 needs, without 800k samples).

Frequencies of signals in Hz; times in s, torques in N m.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import NamedTuple

import numpy as np

from ..errors import ValidationError
from ..loop.controller import NO_DOB, Design, QFilter
from ..loop.model import Load
from ..problem import TuningProblem
from ..references import PREVIOUS_DESIGN
from .signals import CHIRP_AMPLITUDE, CHIRP_BAND_HZ, chirp, time_grid
from .simulate import simulate
from .simulation_result import SimulationResult
from .simulation_spec import SimulationSpec

__all__ = ["Variant", "ideal_spec", "linear_spec", "comparison_designs", "smallest_load", "chirp_experiment",
           "window"]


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


def chirp_experiment(
    problem: TuningProblem, designs: Mapping[str, Variant | tuple[object, ...]], spec: SimulationSpec, *,
    duration: float = 200.0, seed: int = 0, band_hz: tuple[float, float] = CHIRP_BAND_HZ,
    amplitude: float = CHIRP_AMPLITUDE,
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

    Returns
    -------
    dict of str to SimulationResult
        In the order of ``designs``.
    """
    load = smallest_load(problem)
    out = {}
    for name, value in designs.items():
        v = _variant(name, value)
        sp = v.spec or spec
        t = time_grid(duration, sp.Ts)
        r = chirp(t, band_hz[0], band_hz[1], T=duration, amplitude=amplitude)
        out[name] = simulate(problem, v.design, sp, r, load=load, seed=seed, filt=v.filt, progress=False)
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
