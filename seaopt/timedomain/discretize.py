"""Discrete-time versions of the PD + DOB controller, and how far each is from the continuous one.

:func:`discretize` maps the continuous controller of
:mod:`seaopt.timedomain.reference_controller` (the PD + DOB law of docs/formulation.md section 2,
with its derivative roll-off) by one of :data:`METHODS` to a
:class:`~seaopt.timedomain.discrete_controller.DiscreteController`; :func:`compare` measures
each method's error against the continuous response. Choices made here (SI units,
frequencies in rad/s):

- *Integrator.* With the DOB, ``1 - Q`` vanishes at ``s = 0``, so the controller
  has an exact pole at the origin. Its polynomials keep an exact zero constant term,
  every method maps it to ``z = 1``, and the discrete denominator is rebuilt as
  ``(1 - z^-1) * rest`` (rounding-level exact).
- *Sample time.* ``DEFAULT_TS = 0.25 ms`` (4 kHz). The report's fixed-step Simulink
  model does not state its step; 4 kHz puts the Nyquist frequency (12.6 krad/s) a
  decade above the crossover, and half a sample (0.125 ms) is a tenth of the
  1.25 ms delay margin the design guarantees.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import SeaoptError, ValidationError
from ..loop.controller import Design
from ..loop.poly import real_coeffs
from ..loop.responses import LoopSpec
from .discrete_controller import DiscreteController as DiscreteController
from .discrete_controller import deflate
from .reference_controller import CHANNELS as CHANNELS
from .reference_controller import check_frequency, is_real_number, origin_roots
from .reference_controller import controller_response as controller_response
from .reference_controller import controller_tf as controller_tf
from .reference_controller import default_omega_d as default_omega_d
from .simulation_spec import DEFAULT_TS, METHODS
from .tf_fit import fit_discrete_tf as fit_discrete_tf
from .tf_fit import unit_roots

__all__ = [
    "METHODS", "CHANNELS", "DEFAULT_TS", "default_omega_d", "check_sample_time", "controller_tf",
    "controller_response", "DiscreteController", "discretize", "fit_discrete_tf", "DiscretisationError",
    "compare",
]

# scipy.signal.cont2discrete's names for the methods it implements
_SCIPY_METHOD = {"zoh": "zoh", "tustin": "bilinear", "tustin_prewarp": "bilinear",
                 "backward_euler": "backward_diff"}
_FIT_POINTS = 400  # log-spaced frequencies of the least-squares fit
_FIT_DECADES = 4.0  # the fit grid spans band * 1e-4 ... band


def check_sample_time(Ts: float, wc: float) -> None:
    """Reject a sample time that is not positive and finite, or too slow for the DOB.

    Parameters
    ----------
    Ts, wc : float
        Sample time [s] and DOB cut-off [rad/s]; the Nyquist frequency ``pi / Ts`` must exceed ``wc``.

    Raises
    ------
    ValidationError
        Naming ``simulation.Ts``.
    """
    if not is_real_number(Ts) or not math.isfinite(Ts) or Ts <= 0:
        raise ValidationError(f"`simulation.Ts` must be a positive, finite sample time (s), got {Ts!r}")
    if Ts >= math.pi / wc:
        raise ValidationError(
            f"`simulation.Ts` must be < pi / w_c = {math.pi / wc:.6g} s (the Nyquist frequency pi / Ts "
            f"must exceed the DOB cut-off w_c = {wc:g} rad/s), got {Ts!r}"
        )


def _via_scipy(nums: np.ndarray, den: np.ndarray, dt: float, method: str) -> tuple[np.ndarray, np.ndarray]:
    """``scipy.signal.cont2discrete`` on a balanced realisation, back to polynomials."""
    from scipy import signal

    from ..loop.systems import realise

    sys = realise(list(nums), list(den), list(CHANNELS), "u")
    Ad, Bd, Cd, Dd, _ = signal.cont2discrete((sys.A, sys.B, sys.C, sys.D), dt, method=method)
    rows = [signal.ss2tf(Ad, Bd, Cd, Dd, input=j) for j in range(nums.shape[0])]
    return np.vstack([r[0][0] for r in rows]), np.asarray(rows[0][1], dtype=float)


def _matched(nums: np.ndarray, den: np.ndarray, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """Matched pole-zero: roots ``p -> exp(p Ts)``, zeros at infinity ``-> z = -1``.

    The gain matches the leading term at the origin: ``lim s^k G(s)`` against
    ``lim ((z - 1) / Ts)^k G(z)`` (``k`` = poles minus zeros at ``s = 0``), which is
    the DC gain when ``k = 0`` and stays finite with the integrator.
    """
    n = len(den) - 1
    b = origin_roots(den)
    den0 = den[: len(den) - b]
    den_d0 = np.real(np.poly(np.exp(np.roots(den0) * Ts)))
    den_d = np.convolve(unit_roots(b), den_d0)
    out = []
    for num in nums:
        num = real_coeffs(num)
        a = origin_roots(num)
        num0 = num[: len(num) - a]
        zeros = np.concatenate([np.exp(np.roots(num0) * Ts), -np.ones(n - (len(num) - 1))])
        num_d0 = np.real(np.poly(zeros))
        gain = (num0[-1] / den0[-1]) * np.polyval(den_d0, 1.0) / np.polyval(num_d0, 1.0) * Ts ** (b - a)
        out.append(gain * np.convolve(unit_roots(a), num_d0))
    return np.vstack(out), den_d


def _least_squares(
    spec: LoopSpec, design: Design, Ts: float, omega_d: float, order: int, band: float, k: int
) -> tuple[np.ndarray, np.ndarray]:
    """Fit to the continuous response on a log grid ``band * 1e-4 ... band``; check stability."""
    omega = np.geomspace(band * 10.0**-_FIT_DECADES, band, _FIT_POINTS)
    num, den = fit_discrete_tf(omega, controller_response(spec, design, omega, omega_d), Ts, order,
                               integrators=k)
    rest = np.roots(deflate(den, k))
    bad = rest[np.abs(rest) >= 1.0 - 1e-9]  # reflection cannot move a pole off the unit circle
    if bad.size:
        raise SeaoptError(
            f"least-squares fit of order {order} has unstable pole(s) at z = {np.round(bad, 6).tolist()} "
            "(besides the integrator); try a lower `simulation.fit_order` or a narrower "
            "`simulation.fit_band`"
        )
    return num, den


def _check_options(method: str, prewarp: Any, fit_order: Any, fit_band: Any) -> None:
    if method not in METHODS:
        allowed_methods = ", ".join(map(repr, METHODS))
        raise ValidationError(f"`simulation.method` must be one of {allowed_methods}, got {method!r}")
    given = {"prewarp": prewarp, "fit_order": fit_order, "fit_band": fit_band}
    allowed = {"tustin_prewarp": {"prewarp"}, "least_squares": {"fit_order", "fit_band"}}.get(method, set())
    extra = sorted(k for k, v in given.items() if v is not None and k not in allowed)
    if extra:
        raise ValidationError(f"`simulation.{extra[0]}` does not apply to method {method!r}")


def discretize(
    spec: LoopSpec, design: Design, Ts: float = DEFAULT_TS, method: str = "tustin", *,
    omega_d: float | None = None, prewarp: float | None = None, fit_order: int | None = None,
    fit_band: float | None = None,
) -> DiscreteController:
    """Discretise the controller (with its derivative roll-off) by one of :data:`METHODS`.

    Parameters
    ----------
    spec, design, Ts : LoopSpec, Design, float
        The controller (:func:`controller_tf`) and the sample time [s], ``0 < Ts < pi / w_c``.
    method : str
        ``"zoh"``, ``"tustin"``, ``"tustin_prewarp"`` (exact at ``prewarp``), ``"matched"``
        (pole-zero), ``"backward_euler"`` or ``"least_squares"`` (:func:`fit_discrete_tf`, on 400
        log-spaced points over ``fit_band * [1e-4, 1]``, stable poles, the integrator fixed).
    omega_d, prewarp, fit_band : float, optional
        Derivative roll-off [rad/s] (default :func:`default_omega_d`); prewarp frequency
        [rad/s] below ``pi / Ts`` (default ``w_c``); upper fit frequency [rad/s] up to
        ``pi / Ts`` (default ``0.8 pi / Ts``).
    fit_order : int, optional
        Order of the fit, >= the number of integrators; default the continuous order.

    Returns
    -------
    DiscreteController

    Raises
    ------
    ValidationError
        For a bad sample time, method or option, or an option the method does not use.
    SeaoptError
        If the least-squares fit has a pole on the unit circle besides the integrator.

    Examples
    --------
    >>> from seaopt.loop.controller import BUTTERWORTH2
    >>> from seaopt.loop.model import TABLE1, lumped_actuator
    >>> act = lumped_actuator(TABLE1)
    >>> dc = discretize(LoopSpec(act, act, BUTTERWORTH2), Design(Kp=4.6, Kd=0.024, wc=542.0), method="tustin")
    >>> dc.order, dc.integrators, bool(abs(dc.den.sum()) < 1e-14)
    (4, 1, True)
    """
    _check_options(method, prewarp, fit_order, fit_band)
    check_sample_time(Ts, design.wc)
    Ts, nyquist = float(Ts), math.pi / Ts
    wd = default_omega_d(Ts) if omega_d is None else check_frequency("omega_d", omega_d)
    num_r, num_y, den = controller_tf(spec, design, wd)
    nums, k = np.vstack([num_r, num_y]), origin_roots(den)
    order = len(den) - 1 if fit_order is None else _check_order(fit_order, k)
    top = nyquist * (1.0 + 1e-12)  # the band may reach pi / Ts itself
    band = 0.8 * nyquist if fit_band is None else check_frequency("fit_band", fit_band, top)
    wp = design.wc if prewarp is None else check_frequency("prewarp", prewarp, nyquist)
    if len(den) == 1:  # a static gain is its own discretisation
        num_d, den_d = nums, den
    elif method == "matched":
        num_d, den_d = _matched(nums, den, Ts)
    elif method == "least_squares":
        num_d, den_d = _least_squares(spec, design, Ts, wd, order, band, k)
    else:  # prewarped bilinear: s = wp / tan(wp Ts / 2) (z - 1) / (z + 1), a bilinear of step dt
        dt = 2.0 * math.tan(wp * Ts / 2.0) / wp if method == "tustin_prewarp" else Ts
        num_d, den_d = _via_scipy(nums, den, dt, _SCIPY_METHOD[method])
    num_d, den_d = num_d / den_d[0], den_d / den_d[0]
    den_d = np.convolve(deflate(den_d, k), unit_roots(k))  # the integrator exactly at z = 1
    for arr in (num_d, den_d):
        arr.setflags(write=False)
    return DiscreteController(num=num_d, den=den_d, Ts=Ts, method=method, omega_d=wd, integrators=k)


def _check_order(fit_order: Any, k: int) -> int:
    is_int = isinstance(fit_order, (int, np.integer)) and not isinstance(fit_order, bool)
    if not is_int or not k <= fit_order <= 20:
        raise ValidationError(f"`simulation.fit_order` must be an integer in [{k}, 20], got {fit_order!r}")
    return int(fit_order)


def _abs_stat(attr: str, fn: Callable[..., np.ndarray], doc: str) -> Any:
    """A read-only property: ``fn(|self.attr|)`` over the frequency axis, shape ``(2,)``."""
    return property(lambda self: fn(np.abs(getattr(self, attr)), axis=1), doc=doc)


@dataclass(frozen=True, kw_only=True, eq=False)
class DiscretisationError:
    """Error of one discrete controller against the continuous one, per channel (:data:`CHANNELS`).

    ``mag_error_db = 20 log10 |H_d / H_c|`` [dB] and ``phase_error_deg = angle(H_d / H_c)`` [deg]
    in ``(-180, 180]`` have shape ``(2, n_omega)`` on the grid ``omega`` [rad/s]; the summary
    statistics (shape ``(2,)``) are of the *absolute* errors over the grid.
    """

    method: str
    Ts: float
    omega: np.ndarray
    mag_error_db: np.ndarray
    phase_error_deg: np.ndarray

    mag_mean_db = _abs_stat("mag_error_db", np.mean, "Mean absolute magnitude error per channel [dB].")
    mag_std_db = _abs_stat("mag_error_db", np.std, "Std of the absolute magnitude error per channel [dB].")
    mag_max_db = _abs_stat("mag_error_db", np.max, "Largest absolute magnitude error per channel [dB].")
    phase_mean_deg = _abs_stat("phase_error_deg", np.mean, "Mean absolute phase error per channel [deg].")
    phase_std_deg = _abs_stat("phase_error_deg", np.std, "Std of the absolute phase error per channel [deg].")
    phase_max_deg = _abs_stat("phase_error_deg", np.max, "Largest absolute phase error per channel [deg].")

    def summary(self) -> str:
        """One line per channel: mean +- std (max) of the magnitude and phase errors."""
        return "\n".join(
            f"{self.method:>15s} u/{ch:<3s} |dB| {self.mag_mean_db[i]:.3g} +- {self.mag_std_db[i]:.3g} "
            f"(max {self.mag_max_db[i]:.3g})  |deg| {self.phase_mean_deg[i]:.3g} +- "
            f"{self.phase_std_deg[i]:.3g} (max {self.phase_max_deg[i]:.3g})"
            for i, ch in enumerate(CHANNELS)
        )


def compare(
    spec: LoopSpec, design: Design, Ts: float = DEFAULT_TS, methods: Sequence[str] = METHODS,
    omega: np.ndarray | None = None, *, omega_d: float | None = None,
) -> tuple[DiscretisationError, ...]:
    """Frequency-response error of each method against the continuous controller (report Figs. 12-13).

    Parameters
    ----------
    spec, design, Ts : LoopSpec, Design, float
        The controller and the sample time [s].
    methods : sequence of str
        Methods to compare, from :data:`METHODS`.
    omega : numpy.ndarray, optional
        Frequencies [rad/s]; default 400 log-spaced points on ``1 ... 0.9 pi / Ts``.
    omega_d : float, optional
        Derivative roll-off [rad/s], the same for the discrete and continuous controllers;
        default :func:`default_omega_d`.

    Returns
    -------
    tuple of DiscretisationError
        One per method, in the order given.
    """
    check_sample_time(Ts, design.wc)
    wd = default_omega_d(Ts) if omega_d is None else check_frequency("omega_d", omega_d)
    w = np.geomspace(1.0, 0.9 * math.pi / Ts, 400) if omega is None else np.asarray(omega, dtype=float)
    if w.ndim != 1 or not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise ValidationError("`omega` must be a 1-D array of positive, finite frequencies (rad/s)")
    Hc = controller_response(spec, design, w, wd)
    out = []
    for method in methods:
        ratio = discretize(spec, design, Ts, method, omega_d=wd).frequency_response(w) / Hc
        out.append(DiscretisationError(
            method=method, Ts=float(Ts), omega=w, mag_error_db=20.0 * np.log10(np.abs(ratio)),
            phase_error_deg=np.degrees(np.angle(ratio)),
        ))
    return tuple(out)
