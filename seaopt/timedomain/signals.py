"""Test signals for the time-domain simulation (report section VI) and step-response metrics.

- :func:`time_grid` - the sample instants ``k Ts`` of a run;
- :func:`chirp` - the report's reference, a *linear* frequency sweep 0.1 -> 200 Hz over 200 s
  with amplitude 10 N m (:data:`CHIRP_BAND_HZ`, :data:`CHIRP_AMPLITUDE`). The report says only
  "a frequency sweep signal between 0.1 and 200 Hz in a time span of 200 seconds", but it also
  reads its Fig. 14 window 10 ... 10.5 s as "frequencies of around 10 Hz": a linear sweep is at
  ``0.1 + 199.9 * 10 / 200 = 10.1`` Hz there, a logarithmic one at 0.15 Hz.
  ``method="logarithmic"`` is available;
- :func:`step` - a reference step or, passed as ``disturbance``, an input-disturbance step;
- :func:`step_metrics` - overshoot, 2 % settling time and steady-state error of a simulated
  reference step; :func:`disturbance_metrics` the same of an input-disturbance step.

Frequencies of the sweep are in Hz, as in the report and ``scipy.signal.chirp``; times in s,
torques in N m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from ..errors import ValidationError
from ..loop.model import check_nonnegative, check_positive
from .simulation_result import SimulationResult

__all__ = ["CHIRP_BAND_HZ", "CHIRP_AMPLITUDE", "time_grid", "chirp", "step", "as_signal", "StepMetrics",
           "step_metrics", "disturbance_metrics"]

#: the report's chirp band [Hz] and amplitude [N m]
CHIRP_BAND_HZ = (0.1, 200.0)
CHIRP_AMPLITUDE = 10.0


def time_grid(duration: float, Ts: float) -> np.ndarray:
    """Sample instants ``k Ts``, ``k = 0 ... n - 1`` with ``n = round(duration / Ts)`` [s].

    Examples
    --------
    >>> t = time_grid(200.0, 2.5e-4)
    >>> t.size, float(t[-1])
    (800000, 199.99975)
    """
    check_positive("signal", "duration", duration, "s")
    check_positive("simulation", "Ts", Ts, "s")
    return np.arange(round(duration / Ts)) * Ts


def chirp(
    t: np.ndarray, f0: float = 0.1, f1: float = 200.0, T: float = 200.0, amplitude: float = 10.0,
    method: Literal["linear", "logarithmic"] = "linear",
) -> np.ndarray:
    """Frequency sweep ``amplitude sin(phi(t))`` from ``f0`` at ``t = 0`` to ``f1`` at ``t = T``.

    Linear: ``phi = 2 pi (f0 t + (f1 - f0) t^2 / (2 T))``, instantaneous frequency
    ``f0 + (f1 - f0) t / T``. Logarithmic: ``f0 (f1 / f0)^(t / T)``. The sweep starts at
    zero, so the loop sees no initial step.

    Parameters
    ----------
    t : numpy.ndarray
        Sample times [s].
    f0, f1 : float
        Start and end frequencies [Hz], > 0 (defaults: the report's 0.1 and 200 Hz).
    T : float
        Sweep duration [s] (report: 200 s).
    amplitude : float
        Peak value [N m] (report: 10 N m).
    method : {"linear", "logarithmic"}
        Sweep law (module docstring: the report's is linear).

    Returns
    -------
    numpy.ndarray
        Same shape as ``t``.

    Examples
    --------
    >>> r = chirp(np.array([0.0, 0.25]), f0=1.0, f1=1.0, T=1.0, amplitude=2.0)
    >>> np.round(r, 12).tolist()
    [0.0, 2.0]
    """
    for name, value, unit in (("f0", f0, "Hz"), ("f1", f1, "Hz"), ("T", T, "s")):
        check_positive("chirp", name, value, unit)
    t = np.asarray(t, dtype=float)
    if method == "linear":
        phase = 2.0 * math.pi * (f0 * t + (f1 - f0) * t**2 / (2.0 * T))
    elif method == "logarithmic":
        k = math.log(f1 / f0) / T
        phase = 2.0 * math.pi * f0 * (np.expm1(k * t) / k if k != 0.0 else t)
    else:
        raise ValidationError(f"`chirp.method` must be 'linear' or 'logarithmic', got {method!r}")
    return float(amplitude) * np.sin(phase)


def step(t: np.ndarray, amplitude: float = 1.0, t_step: float = 0.0) -> np.ndarray:
    """``amplitude`` for ``t >= t_step``, else 0 [N m]: a reference or disturbance step.

    Examples
    --------
    >>> step(np.array([0.0, 0.1, 0.2]), 2.0, t_step=0.1).tolist()
    [0.0, 2.0, 2.0]
    """
    check_nonnegative("step", "t_step", t_step, "s")
    tol = 1e-9 * max(1.0, t_step)  # k Ts may round just below t_step
    return np.where(np.asarray(t, dtype=float) >= t_step - tol, float(amplitude), 0.0)


def as_signal(name: str, value: ArrayLike, n: int | None = None) -> np.ndarray:
    """``value`` as a float array of shape ``(n,)`` (any ``n >= 2`` if ``None``), finite.

    Raises
    ------
    ValidationError
        Naming the signal ``name`` otherwise.
    """
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 1 or arr.size < 2 or (n is not None and arr.size != n) or not np.all(np.isfinite(arr)):
        want = "at least 2" if n is None else f"{n}"
        raise ValidationError(f"`{name}` must be a 1-D array of {want} finite samples, got shape {arr.shape}")
    return arr


@dataclass(frozen=True, kw_only=True)
class StepMetrics:
    """Step-response metrics of a simulated reference step.

    Attributes
    ----------
    overshoot_pct : float
        ``100 max(0, peak - y_final) / |step|`` [%], the peak taken after the step.
    settling_time_s : float
        Time from the step until ``|y - y_final|`` stays within ``band |step|`` [s];
        ``inf`` if it never does within the record.
    steady_state_error : float
        ``r_final - y_final`` [N m].

    All three are NaN for a run that diverged (``SimulationResult.diverged``).
    """

    overshoot_pct: float
    settling_time_s: float
    steady_state_error: float


#: the metrics of a run that diverged: none of them exists
_DIVERGED = StepMetrics(overshoot_pct=math.nan, settling_time_s=math.nan, steady_state_error=math.nan)


def step_metrics(result: SimulationResult, *, band: float = 0.02, tail: float = 0.05) -> StepMetrics:
    """Overshoot, settling time and steady-state error of a simulated reference step.

    The loop starts at rest, so the step is from 0 to ``r[-1]`` at the first sample where
    ``r`` is nonzero (possibly ``t = 0``). ``y_final`` is the mean true torque over the last
    ``tail`` of the record (robust to noise). Overshoot and the settling band are relative to
    the *reference* step, so a DC error is not hidden by normalising with the reached value
    (MATLAB's ``stepinfo`` uses the reached value; the two agree without steady-state error).

    Parameters
    ----------
    result : SimulationResult
        A run whose reference is 0 up to one jump and ``r[-1]`` from there on.
    band : float
        Settling band as a fraction of the step size (default 2 %).
    tail : float
        Fraction of the record averaged for ``y_final``, in ``(0, 0.5]``.

    Returns
    -------
    StepMetrics
        All NaN for a run that diverged (``result.diverged``): it has no final value to settle to.

    Raises
    ------
    ValidationError
        If the reference is not such a step, or ``band``/``tail`` are out of range.
    """
    shape = "the reference must be 0 up to one step to r[-1] != 0"
    if result.diverged:
        _step_of("step_metrics", result.r, band, tail, shape)
        return _DIVERGED
    k0, size, y_final, after, settling = _settle("step_metrics", result, result.r, band, tail, shape)
    overshoot = 100.0 * max(0.0, float(np.max(np.sign(size) * (after - y_final)))) / abs(size)
    return StepMetrics(overshoot_pct=overshoot, settling_time_s=settling, steady_state_error=size - y_final)


def disturbance_metrics(result: SimulationResult, *, band: float = 0.02, tail: float = 0.05) -> StepMetrics:
    """Metrics of an input-disturbance step (reference zero), relative to the step size.

    ``overshoot_pct`` is the peak torque deviation ``100 max |y - y_final| / |d_step|`` after
    the step, ``settling_time_s`` the time until ``|y - y_final|`` stays within
    ``band |d_step|``, ``steady_state_error`` ``0 - y_final`` [N m]; all NaN for a diverged run.
    """
    shape = "needs r = 0 and d = 0 up to one step to d[-1] != 0"
    _step_of("disturbance_metrics", result.d, band, tail, shape)
    if np.any(result.r != 0.0):
        raise ValidationError(f"`disturbance_metrics`: {shape}")
    if result.diverged:
        return _DIVERGED
    _, size, y_final, after, settling = _settle("disturbance_metrics", result, result.d, band, tail, shape)
    return StepMetrics(overshoot_pct=100.0 * float(np.max(np.abs(after - y_final))) / abs(size),
                       settling_time_s=settling, steady_state_error=-y_final)


def _settle(name: str, result: SimulationResult, x: np.ndarray, band: float, tail: float,
            shape: str) -> tuple[int, float, float, np.ndarray, float]:
    """The step of input ``x`` and the response to it: ``(k0, size, y_final, y[k0:], settling time)``.

    ``x`` must be 0 up to one jump at sample ``k0`` to ``size = x[-1] != 0``; ``y_final`` is the
    mean of the last ``tail`` of ``y``; the settling time is when ``|y - y_final|`` last leaves
    ``band |size|`` (0 if never, ``inf`` if still outside at the end) [s]. ``shape`` is the
    error message when ``x`` is not such a step.
    """
    k0, size = _step_of(name, x, band, tail, shape)
    t, y = result.t, result.y
    y_final = float(np.mean(y[-max(1, int(tail * y.size)):]))
    after = y[k0:]
    outside = np.flatnonzero(np.abs(after - y_final) > band * abs(size))
    if outside.size == 0:
        settling = 0.0
    elif outside[-1] == after.size - 1:
        settling = math.inf
    else:
        settling = float(t[k0 + outside[-1] + 1] - t[k0])
    return k0, size, y_final, after, settling


def _step_of(name: str, x: np.ndarray, band: float, tail: float, shape: str) -> tuple[int, float]:
    """``(k0, size)`` of the one step of ``x`` (0 up to sample ``k0``, ``size != 0`` from there), checked."""
    if not 0.0 < band < 1.0 or not 0.0 < tail <= 0.5:
        raise ValidationError(f"`{name}`: 0 < band < 1 and 0 < tail <= 0.5, got {band!r}, {tail!r}")
    size = float(x[-1])
    k0 = int(np.argmax(x != 0.0))
    if size == 0.0 or np.any(x[:k0] != 0.0) or np.any(x[k0:] != size):
        raise ValidationError(f"`{name}`: {shape}")
    return k0, size
