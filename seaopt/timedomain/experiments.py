"""Simulated experiments of the report's section VI: chirp runs, FRF estimates, step responses.

- :func:`comparison_designs` - the four controllers of the report's Fig. 14: the seaopt
  optimum, the previous design, PD only (the optimum without DOB) and "ideal" (the optimum
  on a simulation without noise, friction and delay);
- :func:`chirp_experiment` - the report's chirp (linear 0.1 -> 200 Hz, 10 N m) for each;
- :func:`frf_estimate`, :func:`frf_coherence` - the H1 estimate ``S_ry / S_rr`` of a run
  (Welch averages, Hann window) and its coherence, restricted to the chirp band;
- :func:`step_experiment` - reference-step and input-disturbance-step metrics;
- :func:`window` - a run cut to a time window (what a Fig. 14 needs, without 800k samples);
- :func:`hold_delay_from_simulation` - the hold and input delay measured on an open-loop run;
- :func:`frf_offset` - a linear noise-free chirp's H1 estimate beside the continuous
  ``H_ry``, the continuous ``H_ry`` with the derivative roll-off and/or ``e^{-j omega T}``,
  and the exact discrete closed loop (:mod:`seaopt.timedomain.sampled_loop`), per band: the ~1.4 dB
  offset at 80-200 Hz of the default loop is the hold's half sample (~0.8 dB of it) and the
  discrete derivative's roll-off (~0.5 dB); the exact discrete loop leaves ~0.01 dB.

Frequencies of signals in Hz, of responses in rad/s; times in s, torques in N m.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy import signal as sps

from ..errors import ValidationError
from ..loop.controller import NO_DOB, Design, QFilter
from ..loop.model import Load, lumped_actuator
from ..loop.responses import LoopSpec, frequency_response
from ..problem import TuningProblem
from ..references import PREVIOUS_DESIGN
from .discretize import controller_response
from .sampled_loop import discrete_loop, effective_delay, plant_polynomials
from .signals import StepMetrics, chirp, disturbance_metrics, step, step_metrics, time_grid
from .simulate import SimulationResult, SimulationSpec, simulate

__all__ = [
    "Variant", "comparison_designs", "ideal_spec", "linear_spec", "smallest_load", "chirp_experiment",
    "frf_estimate", "frf_coherence", "frf_error", "StepExperiment", "step_experiment", "disturbance_metrics",
    "CHIRP_BAND_HZ", "window", "hold_delay_from_simulation", "OFFSET_BANDS_HZ", "FrfOffset", "frf_offset",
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


# ------------------------------------------------------- the simulated loop against its models

def hold_delay_from_simulation(
    problem: TuningProblem, spec: SimulationSpec, load: Load, *, duration: float = 8.0,
    band_hz: tuple[float, float] = (1.0, 200.0), seed: int = 0,
) -> float:
    """The hold and plant-input delay [s] measured on the simulator: open-loop chirp, phase slope.

    The motor torque command is the chirp itself (no controller), noise and friction off; the
    H1 estimate of ``r -> y`` divided by the continuous plant ``P(j omega)`` leaves the phase
    of the hold and the delays, ``-omega T``; ``T`` is its least-squares slope through the
    origin over ``band_hz``. Should equal ``n Ts + t_c + Ts / 2``.
    """
    lin = linear_spec(spec)
    t = time_grid(duration, lin.Ts)
    run = simulate(problem, None, lin, chirp(t, band_hz[0], band_hz[1], T=duration), load=load, seed=seed,
                   progress=False)
    w, H = frf_estimate(run, nperseg=min(t.size, round(1.0 / lin.Ts)), band_hz=band_hz, output="y")
    num, den = plant_polynomials(problem.plant, lin, load)
    phase = np.unwrap(np.angle(H / (np.polyval(num, 1j * w) / np.polyval(den, 1j * w))))
    return float(-np.sum(w * phase) / np.sum(w * w))


#: frequency bands [Hz] of the FRF-offset tables: the low band, the crossover region, the report's 80-200 Hz
OFFSET_BANDS_HZ = ((1.0, 10.0), (10.0, 80.0), (80.0, 200.0))


@dataclass(frozen=True, kw_only=True, eq=False)
class FrfOffset:
    """An H1 estimate beside the models that could explain it.

    Attributes
    ----------
    omega : numpy.ndarray
        Frequencies of the estimate [rad/s].
    estimate : numpy.ndarray
        H1 estimate of ``H_ry`` from the chirp run.
    models : dict of str to numpy.ndarray
        Model responses on ``omega``: continuous ``H_ry``; with the derivative roll-off of the
        discretisation; with ``e^{-j omega T}`` for the hold and for ``T_eff``; the exact
        discrete closed loop.
    hold_s, effective_s : float
        The two delays used [s].
    """

    omega: np.ndarray
    estimate: np.ndarray
    models: dict[str, np.ndarray]
    hold_s: float
    effective_s: float

    def errors(self, band_hz: tuple[float, float]) -> dict[str, dict[str, float]]:
        """Per model: largest and mean ``20 log10 |H1 / model|`` [dB], largest phase error [deg] in a band."""
        keep = (self.omega >= 2.0 * math.pi * band_hz[0]) & (self.omega <= 2.0 * math.pi * band_hz[1])
        if not np.any(keep):
            raise ValidationError(f"no estimate frequency in the band {band_hz} Hz")
        out = {}
        for name, model in self.models.items():
            ratio = self.estimate[keep] / model[keep]
            mag = 20.0 * np.log10(np.abs(ratio))
            out[name] = {"max_mag_db": float(np.max(np.abs(mag))), "mean_mag_db": float(np.mean(mag)),
                         "max_phase_deg": float(np.max(np.abs(np.degrees(np.angle(ratio)))))}
        return out

    def explanation(self, band_hz: tuple[float, float] = (80.0, 200.0)) -> str:
        """One paragraph: how much of the estimate's offset in ``band_hz`` each model explains."""
        e, inner = self.errors(band_hz), self.errors((band_hz[0], 0.95 * band_hz[1]))
        cont, roll, hold, both, teff, exact = (e[n] for n in self.models)
        lo, hi = band_hz
        return (
            f"The H1 estimate lies up to {cont['max_mag_db']:.2f} dB (mean {cont['mean_mag_db']:+.2f} dB, "
            f"phase up to {cont['max_phase_deg']:.1f} deg) off the continuous H_ry over {lo:g}-{hi:g} Hz. "
            "Two parts of the discrete implementation make it up: the hold's half sample plus the loop's "
            f"delays (e^(-j w T_hold), T_hold = {1e3 * self.hold_s:.3g} ms) leave {hold['max_mag_db']:.2f} "
            "dB; the derivative roll-off omega_d = 2/Ts the discretised controller carries (its Tustin "
            f"image is the backward difference) leaves {roll['max_mag_db']:.2f} dB; both together "
            f"{both['max_mag_db']:.3f} dB. One delay T_eff = {1e3 * self.effective_s:.3g} ms (the "
            f"delay-margin loss) fits the magnitude to {teff['max_mag_db']:.2f} dB but not the phase "
            f"({teff['max_phase_deg']:.1f} deg): the discretisation is no pure delay. The exact discrete "
            "closed loop (discretised controller, ZOH plant with the delay samples, at z = e^(j w Ts)) "
            f"leaves {exact['max_mag_db']:.3f} dB / {exact['max_phase_deg']:.2f} deg, "
            f"{inner[list(self.models)[-1]]['max_mag_db']:.3f} dB below {0.95 * hi:g} Hz (the rest is the "
            "estimate's own error where the sweep ends)."
        )

    def markdown(self, bands_hz: Sequence[tuple[float, float]] = OFFSET_BANDS_HZ) -> str:
        """Table: model x band, max |dB| / mean dB / max |deg| of the estimate against the model."""
        errs = [self.errors(b) for b in bands_hz]
        cols = [f"{lo:g}-{hi:g} Hz: max / mean dB, max deg" for lo, hi in bands_hz]
        head = "| model | " + " | ".join(cols) + " |"
        lines = [head, "|---|" + "---|" * len(bands_hz)]
        for name in self.models:
            cells = [f"{e[name]['max_mag_db']:.3f} / {e[name]['mean_mag_db']:+.3f}, "
                     f"{e[name]['max_phase_deg']:.2f}" for e in errs]
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
        return "\n".join(lines)


def _continuous_h_ry(
    problem: TuningProblem, design: Design, spec: SimulationSpec, load: Load, omega: np.ndarray,
    omega_d: float, delay_s: float, filt: QFilter,
) -> np.ndarray:
    """``P C_r / (1 - P C_y)``: continuous controller (roll-off ``omega_d``), plant ``P e^{-j omega T}``."""
    act = lumped_actuator(problem.plant)
    Cr, Cy = controller_response(LoopSpec(act, act, filt), design, omega, omega_d)
    num, den = plant_polynomials(problem.plant, spec, load)
    s = 1j * omega
    P = np.polyval(num, s) / np.polyval(den, s) * np.exp(-s * delay_s)
    return P * Cr / (1.0 - P * Cy)


def frf_offset(
    problem: TuningProblem, design: Design, spec: SimulationSpec, *, load: Load | None = None,
    duration: float = 200.0, band_hz: tuple[float, float] = (0.1, 200.0), seed: int = 0,
    filt: QFilter | None = None,
) -> FrfOffset:
    """Chirp the linear noise-free loop and set its H1 estimate beside five models (:class:`FrfOffset`).

    Parameters
    ----------
    problem, design : TuningProblem, Design
        Plant, DOB filter and tunables.
    spec : SimulationSpec
        The simulated loop; noise and friction are switched off (:func:`linear_spec`).
    load : Load, optional
        Default the problem's smallest.
    duration, band_hz, seed
        Chirp length [s], band [Hz] and noise seed (the run is noise-free; kept for symmetry).
    """
    f = filt or problem.filt
    load = smallest_load(problem) if load is None else load
    lin = linear_spec(spec)
    run = chirp_experiment(problem, {"run": (design, f, lin)}, lin, duration=duration, band_hz=band_hz,
                           seed=seed)["run"]
    w, H = frf_estimate(run, band_hz=band_hz, output="y")
    eff = effective_delay(problem, design, lin, load, filt=f)
    wd = 2.0 / lin.Ts  # discretize's default roll-off
    models = {
        "continuous H_ry": _continuous_h_ry(problem, design, lin, load, w, math.inf, 0.0, f),
        "+ derivative roll-off 2/Ts": _continuous_h_ry(problem, design, lin, load, w, wd, 0.0, f),
        f"+ hold delay {1e3 * eff.hold_s:.3g} ms": _continuous_h_ry(problem, design, lin, load, w, math.inf,
                                                                    eff.hold_s, f),
        "+ roll-off and hold delay": _continuous_h_ry(problem, design, lin, load, w, wd, eff.hold_s, f),
        f"+ T_eff = {1e3 * eff.measured_s:.3g} ms": _continuous_h_ry(problem, design, lin, load, w, math.inf,
                                                                     eff.measured_s, f),
        "exact discrete closed loop": discrete_loop(problem, design, lin, load, filt=f).response("H_ry", w),
    }
    return FrfOffset(omega=w, estimate=H, models=models, hold_s=eff.hold_s, effective_s=eff.measured_s)
