"""The simulated loop against its models: the hold delay, and what explains the chirp's FRF offset.

- :func:`hold_delay_from_simulation` - the hold and input delay measured on an open-loop run;
- :func:`frf_offset` - a linear noise-free chirp's H1 estimate beside the continuous
  ``H_ry``, the continuous ``H_ry`` with the derivative roll-off and/or ``e^{-j omega T}``,
  and the exact discrete closed loop (:mod:`seaopt.timedomain.exact_loop`), per band: the ~1.4 dB
  offset at 80-200 Hz of the default loop is the hold's half sample (~0.8 dB of it) and the
  discrete derivative's roll-off (~0.5 dB); the exact discrete loop leaves ~0.01 dB.

Frequencies of signals in Hz, of responses in rad/s; times in s.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import ValidationError
from ..loop.controller import Design, QFilter
from ..loop.model import Load, lumped_actuator
from ..loop.responses import LoopSpec
from ..problem import TuningProblem
from .chirp_runs import chirp_experiment, linear_spec, smallest_load
from .equivalent_delay import effective_delay
from .exact_loop import discrete_loop
from .frf import frf_estimate
from .reference_controller import controller_response
from .sampled_plant import plant_polynomials
from .signals import chirp, time_grid
from .simulate import simulate
from .simulation_spec import SimulationSpec

__all__ = ["hold_delay_from_simulation", "OFFSET_BANDS_HZ", "FrfOffset", "frf_offset"]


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
