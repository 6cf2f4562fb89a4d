"""Simulated experiments of the report's section VI: chirp runs, FRF estimates, step responses.

- :func:`comparison_designs` - the four controllers of the report's Fig. 14: the seaopt
  optimum, the previous design, PD only (the optimum without DOB) and "ideal" (the optimum
  on a simulation without noise, friction and delay);
- :func:`chirp_experiment` - the report's chirp (linear 0.1 -> 200 Hz, 10 N m) for each;
- :func:`frf_estimate`, :func:`frf_coherence` - the H1 estimate ``S_ry / S_rr`` of a run
  (Welch averages, Hann window) and its coherence, restricted to the chirp band;
- :func:`step_experiment` - reference-step and input-disturbance-step metrics.

Frequencies of signals in Hz, of responses in rad/s; times in s, torques in N m.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import NamedTuple

import numpy as np
from scipy import signal as sps

from .controller import NO_DOB, Design, QFilter
from .errors import ValidationError
from .model import Load
from .problem import TuningProblem
from .references import PREVIOUS_DESIGN
from .responses import LoopSpec, frequency_response
from .signals import StepMetrics, chirp, step, step_metrics, time_grid
from .simulate import SimulationResult, SimulationSpec, simulate

__all__ = [
    "Variant", "comparison_designs", "ideal_spec", "smallest_load", "chirp_experiment", "frf_estimate",
    "frf_coherence", "frf_error", "StepExperiment", "step_experiment", "disturbance_metrics", "CHIRP_BAND_HZ",
]

#: the report's chirp band [Hz] and amplitude [N m]
CHIRP_BAND_HZ = (0.1, 200.0)
CHIRP_AMPLITUDE = 10.0
_NPERSEG_S = 4.096  # default Welch segment length [s]: 0.24 Hz resolution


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


def _spectra(result: SimulationResult, nperseg: int | None, output: str) -> tuple[np.ndarray, ...]:
    y = getattr(result, output) if output in ("y", "y_m") else None
    if y is None:
        raise ValidationError(f"`output` must be 'y' or 'y_m', got {output!r}")
    fs = 1.0 / result.spec.Ts
    n = nperseg if nperseg is not None else min(result.r.size, round(_NPERSEG_S * fs))
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 16 <= n <= result.r.size:
        raise ValidationError(f"`nperseg` must be an integer in [16, {result.r.size}], got {n!r}")
    f, s_rr = sps.welch(result.r, fs=fs, nperseg=n)
    _, s_ry = sps.csd(result.r, y, fs=fs, nperseg=n)  # conj(R) Y
    _, s_yy = sps.welch(y, fs=fs, nperseg=n)
    return f, s_rr, s_ry, s_yy


def _band(f: np.ndarray, band_hz: tuple[float, float]) -> np.ndarray:
    keep = (f >= band_hz[0]) & (f <= band_hz[1]) & (f > 0.0)
    if not np.any(keep):
        raise ValidationError(f"no estimate frequency in the band {band_hz} Hz (longer segments: `nperseg`)")
    return keep


def frf_estimate(
    result: SimulationResult, nperseg: int | None = None, *, band_hz: tuple[float, float] = CHIRP_BAND_HZ,
    output: str = "y_m",
) -> tuple[np.ndarray, np.ndarray]:
    """H1 estimate ``S_ry / S_rr`` of the reference-to-torque map of a chirp run.

    Parameters
    ----------
    result : SimulationResult
        A run with a broadband reference (the chirp).
    nperseg : int, optional
        Welch segment length [samples]; default 4.096 s (0.24 Hz resolution), at most the run.
    band_hz : (float, float)
        The chirp band [Hz]; frequencies outside are dropped.
    output : {"y_m", "y"}
        Measured (default, as in an experiment) or true torque.

    Returns
    -------
    omega : numpy.ndarray
        Frequencies [rad/s].
    H : numpy.ndarray
        Complex estimate [N m/N m].
    """
    f, s_rr, s_ry, _ = _spectra(result, nperseg, output)
    keep = _band(f, band_hz)
    return 2.0 * math.pi * f[keep], s_ry[keep] / s_rr[keep]


def frf_coherence(
    result: SimulationResult, nperseg: int | None = None, *, band_hz: tuple[float, float] = CHIRP_BAND_HZ,
    output: str = "y_m",
) -> tuple[np.ndarray, np.ndarray]:
    """Magnitude-squared coherence ``|S_ry|^2 / (S_rr S_yy)`` on the grid of :func:`frf_estimate`."""
    f, s_rr, s_ry, s_yy = _spectra(result, nperseg, output)
    keep = _band(f, band_hz)
    return 2.0 * math.pi * f[keep], np.abs(s_ry[keep]) ** 2 / np.maximum(s_rr[keep] * s_yy[keep], 1e-300)


class StepExperiment(NamedTuple):
    """Metrics of a reference step and of an input-disturbance step, and the two runs."""

    reference: StepMetrics
    disturbance: StepMetrics
    reference_run: SimulationResult
    disturbance_run: SimulationResult


def disturbance_metrics(result: SimulationResult, *, band: float = 0.02, tail: float = 0.05) -> StepMetrics:
    """Metrics of an input-disturbance step (reference zero), relative to the step size.

    ``overshoot_pct`` is the peak torque deviation ``100 max |y - y_final| / |d_step|`` after
    the step, ``settling_time_s`` the time until ``|y - y_final|`` stays within
    ``band |d_step|``, ``steady_state_error`` ``0 - y_final`` [N m].
    """
    if not 0.0 < band < 1.0 or not 0.0 < tail <= 0.5:
        raise ValidationError(
            f"`disturbance_metrics`: 0 < band < 1 and 0 < tail <= 0.5, got {band!r}, {tail!r}")
    t, d, y = result.t, result.d, result.y
    size = float(d[-1])
    k0 = int(np.argmax(d != 0.0))
    if size == 0.0 or np.any(d[:k0] != 0.0) or np.any(d[k0:] != size) or np.any(result.r != 0.0):
        raise ValidationError("`disturbance_metrics`: needs r = 0 and d = 0 up to one step to d[-1] != 0")
    y_final = float(np.mean(y[-max(1, int(tail * y.size)):]))
    dev = np.abs(y[k0:] - y_final)
    outside = np.flatnonzero(dev > band * abs(size))
    if outside.size == 0:
        settling = 0.0
    elif outside[-1] == dev.size - 1:
        settling = math.inf
    else:
        settling = float(t[k0 + outside[-1] + 1] - t[k0])
    return StepMetrics(overshoot_pct=100.0 * float(dev.max()) / abs(size), settling_time_s=settling,
                       steady_state_error=-y_final)


def step_experiment(
    problem: TuningProblem, design: Design, spec: SimulationSpec, *, seed: int = 0,
    filt: QFilter | None = None, load: Load | None = None, amplitude: float = CHIRP_AMPLITUDE,
    duration: float = 2.0, t_step: float = 0.1,
) -> StepExperiment:
    """A reference step and, separately, an input-disturbance step of ``amplitude`` [N m] at ``t_step``.

    At ``load`` (default the problem's smallest), ``duration`` [s] each; the final value is the
    mean over the last 5 % of the run (:func:`seaopt.signals.step_metrics`).
    """
    load = smallest_load(problem) if load is None else load
    t = time_grid(duration, spec.Ts)
    s = step(t, amplitude, t_step)
    ref = simulate(problem, design, spec, s, load=load, seed=seed, filt=filt, progress=False)
    dist = simulate(problem, design, spec, np.zeros_like(s), load=load, seed=seed, disturbance=s, filt=filt,
                    progress=False)
    return StepExperiment(step_metrics(ref), disturbance_metrics(dist), ref, dist)


def frf_error(
    omega: np.ndarray, H_est: np.ndarray, spec: LoopSpec, design: Design, load: Load | None, *,
    delay_s: float = 0.0, mask: np.ndarray | None = None,
) -> dict[str, float]:
    """Largest magnitude [dB] and phase [deg] error of an estimate against ``H_ry`` (with ``delay_s``).

    ``mask`` (e.g. coherence > 0.99) selects the frequencies compared; default all. Also the
    RMS magnitude error [dB] and the number of frequencies compared.
    """
    theory = frequency_response(dataclasses.replace(spec, delay=delay_s), "H_ry", design, omega, load)
    keep = np.ones(omega.shape, bool) if mask is None else np.asarray(mask, bool)
    if not np.any(keep):
        raise ValidationError("`frf_error`: no frequency selected")
    ratio = H_est[keep] / theory[keep]
    mag = 20.0 * np.log10(np.abs(ratio))
    return {"max_mag_error_db": float(np.max(np.abs(mag))),
            "rms_mag_error_db": float(np.sqrt(np.mean(mag**2))),
            "max_phase_error_deg": float(np.max(np.abs(np.degrees(np.angle(ratio))))),
            "points": int(np.count_nonzero(keep))}
