"""Frequency responses estimated from simulated runs: the H1 estimate, its coherence, its error.

- :func:`frf_estimate`, :func:`frf_coherence` - the H1 estimate ``S_ry / S_rr`` of a run
  (Welch averages, Hann window) and its coherence, restricted to the chirp band;
- :func:`frf_error` - an estimate against the continuous ``H_ry`` (with a loop delay).

Frequencies of signals in Hz, of responses in rad/s.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy import signal as sps

from ..errors import ValidationError
from ..loop.controller import Design
from ..loop.model import Load
from ..loop.responses import LoopSpec, frequency_response
from .signals import CHIRP_BAND_HZ
from .simulation_result import SimulationResult

__all__ = ["frf_estimate", "frf_coherence", "frf_error"]

_NPERSEG_S = 4.096  # default Welch segment length [s]: 0.24 Hz resolution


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
