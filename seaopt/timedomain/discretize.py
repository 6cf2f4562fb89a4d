"""Discrete-time versions of the PD + DOB controller, and how far each is from the continuous one.

The controller (formulation.md section 2) is the two-input, one-output map

    u = [ (lambda + K_p) r - (C + Q P_n^-1) y_m ] / (1 - Q)

from the reference ``r`` and the measured torque ``y_m`` [N m] to the motor
torque command ``u`` [N m]. Choices made here (SI units, frequencies in rad/s):

- *Derivative roll-off.* ``C = K_p + K_d s`` is improper, so the continuous
  reference for every discretisation is ``C(s) = K_p + K_d s / (1 + s / omega_d)``.
  The default ``omega_d = 2 / Ts`` (8000 rad/s at the default 4 kHz) lies well above the
  loop's crossover (~1000 rad/s for the designs here) and below the Nyquist frequency
  ``pi / Ts`` (0.64 of it), and with it the Tustin image of the filtered derivative
  is exactly the backward difference ``K_d (1 - z^-1) / Ts`` one would code by hand;
  its phase lag at 1000 rad/s (7.1 deg) equals the half-sample delay every discrete
  derivative has. With ``K_d = 0`` there is no roll-off (it would cancel). ZOH suits it
  badly: it keeps the step response of ``s / (1 + s / omega_d)``, which scales the
  low-frequency derivative gain by ``a / (1 - e^-a)`` = 2.31 at ``a = omega_d Ts = 2``.
- *Integrator.* With the DOB, ``1 - Q`` vanishes at ``s = 0``, so the controller
  has an exact pole at the origin. Its polynomials keep an exact zero constant term,
  every method maps it to ``z = 1``, and the discrete denominator is rebuilt as
  ``(1 - z^-1) * rest`` (rounding-level exact). With ``Q = 0`` (no DOB) the model
  ``P_n`` cancels from the formula and is left out.
- *Sample time.* ``DEFAULT_TS = 0.25 ms`` (4 kHz). The report's fixed-step Simulink
  model does not state its step; 4 kHz puts the Nyquist frequency (12.6 krad/s) a
  decade above the crossover, and half a sample (0.125 ms) is a tenth of the
  1.25 ms delay margin the design guarantees.
- *Coefficients.* A :class:`DiscreteController` holds its polynomials in ascending
  powers of ``z^-1`` (``b_0 + b_1 z^-1 + ...``), denominator normalised to
  ``a_0 = 1``; numerators and denominator have equal length, so the same arrays
  are also the coefficients in descending powers of ``z``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import signal

from ..errors import SeaoptError, ValidationError
from ..loop.controller import Design
from ..loop.poly import Coeffs, polyadd, polymul, polyscale, real_coeffs
from ..loop.responses import LoopSpec
from ..loop.systems import realise
from .tf_fit import den_at, fit_discrete_tf, unit_roots

__all__ = [
    "METHODS", "CHANNELS", "DEFAULT_TS", "default_omega_d", "check_sample_time", "controller_tf",
    "controller_response", "DiscreteController", "discretize", "fit_discrete_tf", "DiscretisationError",
    "compare",
]

#: Discretisation methods accepted by :func:`discretize`.
METHODS = ("zoh", "tustin", "tustin_prewarp", "matched", "backward_euler", "least_squares")
#: Controller inputs, in the order of the rows of every response array.
CHANNELS = ("r", "y_m")
#: Default sample time [s] (4 kHz; see the module docstring).
DEFAULT_TS = 2.5e-4

# scipy.signal.cont2discrete's names for the methods it implements
_SCIPY_METHOD = {"zoh": "zoh", "tustin": "bilinear", "tustin_prewarp": "bilinear",
                 "backward_euler": "backward_diff"}
_FIT_POINTS = 400  # log-spaced frequencies of the least-squares fit
_FIT_DECADES = 4.0  # the fit grid spans band * 1e-4 ... band


def default_omega_d(Ts: float) -> float:
    """Default derivative roll-off ``omega_d = 2 / Ts`` [rad/s] (module docstring)."""
    return 2.0 / Ts


def _is_real_number(x: Any) -> bool:
    return isinstance(x, (int, float, np.floating, np.integer)) and not isinstance(x, bool)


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
    if not _is_real_number(Ts) or not math.isfinite(Ts) or Ts <= 0:
        raise ValidationError(f"`simulation.Ts` must be a positive, finite sample time (s), got {Ts!r}")
    if Ts >= math.pi / wc:
        raise ValidationError(
            f"`simulation.Ts` must be < pi / w_c = {math.pi / wc:.6g} s (the Nyquist frequency pi / Ts "
            f"must exceed the DOB cut-off w_c = {wc:g} rad/s), got {Ts!r}"
        )


def _check_frequency(name: str, value: Any, upper: float | None = None) -> float:
    if not _is_real_number(value) or not math.isfinite(value) or value <= 0:
        raise ValidationError(
            f"`simulation.{name}` must be a positive, finite frequency (rad/s), got {value!r}"
        )
    if upper is not None and value >= upper:
        raise ValidationError(f"`simulation.{name}` must be < pi / Ts = {upper:.6g} rad/s, got {value!r}")
    return float(value)


def _pd_polys(design: Design, omega_d: float) -> tuple[Coeffs, Coeffs]:
    """Numerator and denominator of ``C = K_p + K_d s / (1 + s / omega_d)``."""
    if not _is_real_number(omega_d) or not omega_d > 0:  # math.inf allowed: the ideal derivative
        raise ValidationError(f"`simulation.omega_d` must be a positive frequency (rad/s), got {omega_d!r}")
    if design.Kd == 0.0:
        return [design.Kp], [1.0]
    if math.isinf(omega_d):
        return [design.Kd, design.Kp], [1.0]
    roll = [1.0 / omega_d, 1.0]
    return polyadd(polyscale(roll, design.Kp), [design.Kd, 0.0]), roll


def controller_tf(
    spec: LoopSpec, design: Design, omega_d: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Continuous controller ``u = (num_r r + num_y y_m) / den`` as polynomials in ``s``.

    Over the common denominator ``den = C_d P_n,num (1 - Q)_num``::

        num_r = (lambda + K_p) Q_den C_d P_n,num
        num_y = -(C_n Q_den P_n,num + Q_num P_n,den C_d)

    with ``C = C_n / C_d``; without a DOB (``Q = 0``) ``P_n`` is replaced by 1.

    Parameters
    ----------
    spec, design : LoopSpec, Design
        Loop structure (``spec.nominal`` is ``P_n``, ``spec.filt`` is ``Q``) and tunables
        ``K_p`` [-], ``K_d`` [s], ``w_c`` [rad/s].
    omega_d : float
        Derivative roll-off [rad/s], > 0; ``math.inf`` for the ideal (improper) derivative.

    Returns
    -------
    num_r, num_y, den : numpy.ndarray
        Coefficients, highest power first, padded with leading zeros to one length
        (``deg(den) + 1`` unless improper), scaled so that ``den`` is monic; with the DOB,
        ``den[-1]`` is exactly 0 (the integrator).

    Examples
    --------
    >>> from seaopt.loop.controller import NO_DOB
    >>> from seaopt.loop.model import TABLE1, lumped_actuator
    >>> act = lumped_actuator(TABLE1)
    >>> nr, ny, d = controller_tf(LoopSpec(act, act, NO_DOB), Design(Kp=2.0, Kd=0.01, wc=1.0), 1e3)
    >>> nr.tolist(), ny.tolist(), d.tolist()
    ([3.0, 3000.0], [-12.0, -2000.0], [1.0, 1000.0])
    """
    filt, nom = spec.filt, spec.nominal
    c_num, c_den = _pd_polys(design, omega_d)
    pn, pd = (nom.torque_num, nom.den) if filt.active else ([1.0], [1.0])
    qn, qd, sq = filt.num(design.wc), filt.den(design.wc), filt.complement_num(design.wc)
    den = real_coeffs(polymul(c_den, pn, sq))
    num_r = polymul([spec.lam + design.Kp], qd, c_den, pn)
    num_y = polyscale(polyadd(polymul(c_num, qd, pn), polymul(qn, pd, c_den)), -1.0)
    nums = [real_coeffs(n) for n in (num_r, num_y)]
    width = max(len(den), *(len(n) for n in nums))
    padded = [np.concatenate([np.zeros(width - len(p)), p]) / den[0] for p in (*nums, den)]
    return padded[0], padded[1], padded[2]


def controller_response(spec: LoopSpec, design: Design, omega: np.ndarray, omega_d: float) -> np.ndarray:
    """Continuous controller at ``s = j omega`` [rad/s], shape ``(2, n_omega)``: ``u/r``, ``u/y_m``.

    ``spec``, ``design`` and the roll-off ``omega_d`` [rad/s] as in :func:`controller_tf`.
    """
    s = 1j * np.asarray(omega, dtype=float)
    num_r, num_y, den = controller_tf(spec, design, omega_d)
    d = np.polyval(den, s)
    return np.vstack([np.polyval(num_r, s) / d, np.polyval(num_y, s) / d])


@dataclass(frozen=True, kw_only=True, eq=False)
class DiscreteController:
    """A discrete controller ``u = (num[0] r + num[1] y_m) / den``, polynomials in ``z^-1``.

    Parameters
    ----------
    num, den : numpy.ndarray
        Numerators of the ``r`` and ``y_m`` channels, shape ``(2, n + 1)``, and the common
        denominator, shape ``(n + 1,)``, ``den[0] = 1``; ascending powers of ``z^-1``.
    Ts : float
        Sample time [s].
    method : str
        One of :data:`METHODS`.
    omega_d : float
        Derivative roll-off of the continuous controller it approximates [rad/s].
    integrators : int
        Number of factors ``(1 - z^-1)`` of ``den`` (1 with the DOB, else 0).
    """

    num: np.ndarray
    den: np.ndarray
    Ts: float
    method: str
    omega_d: float
    integrators: int

    @property
    def order(self) -> int:
        """Number of states (``len(den) - 1``)."""
        return len(self.den) - 1

    def poles(self) -> np.ndarray:
        """Roots of the denominator in ``z``."""
        return np.roots(self.den) if self.order else np.zeros(0, dtype=complex)

    def frequency_response(self, omega: np.ndarray) -> np.ndarray:
        """Response at ``z = exp(j omega Ts)``, shape ``(2, n_omega)``; ``omega`` in rad/s.

        The integrators are evaluated as the factor ``1 - z^-1 = -expm1(-j omega Ts)``: the
        expanded denominator would lose ``log10(1 / (omega Ts))`` digits to cancellation.
        """
        jwT = 1j * np.asarray(omega, dtype=float) * self.Ts
        d = den_at(_deflate(self.den, self.integrators), self.integrators, jwT)
        return np.vstack([np.polyval(b[::-1], np.exp(-jwT)) / d for b in self.num])

    @functools.cached_property
    def _matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        sys = realise(list(self.num), list(self.den), list(CHANNELS), "u")
        return (np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C), np.asarray(sys.D))

    def state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Realisation ``x+ = A x + B [r, y_m]``, ``u = C x + D [r, y_m]`` (balanced observable form)."""
        return tuple(m.copy() for m in self._matrices)  # type: ignore[return-value]

    def step(self, x: np.ndarray, r: float, y_m: float) -> tuple[float, np.ndarray]:
        """One sample: command ``u`` [N m] now and the next state, from state ``x``."""
        A, B, C, D = self._matrices
        v = np.array([r, y_m], dtype=float)
        return float((C @ x + D @ v)[0]), A @ x + B @ v


def _origin_roots(p: np.ndarray) -> int:
    """Multiplicity of the exact root ``s = 0`` (trailing exact zeros)."""
    nz = np.flatnonzero(p)
    return int(len(p) - 1 - nz[-1]) if nz.size else 0


def _deflate(den: np.ndarray, k: int) -> np.ndarray:
    """Quotient of ``den`` (ascending ``z^-1``) by ``(1 - z^-1)^k``, the remainders checked to vanish."""
    for _ in range(k):
        if abs(den.sum()) > 1e-8 * np.abs(den).sum():
            raise SeaoptError(f"the discrete denominator lost the integrator (den(1) = {den.sum():.3g})")
        den = np.cumsum(den)[:-1]
    return den


def _via_scipy(nums: np.ndarray, den: np.ndarray, dt: float, method: str) -> tuple[np.ndarray, np.ndarray]:
    """``scipy.signal.cont2discrete`` on a balanced realisation, back to polynomials."""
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
    b = _origin_roots(den)
    den0 = den[: len(den) - b]
    den_d0 = np.real(np.poly(np.exp(np.roots(den0) * Ts)))
    den_d = np.convolve(unit_roots(b), den_d0)
    out = []
    for num in nums:
        num = real_coeffs(num)
        a = _origin_roots(num)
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
    rest = np.roots(_deflate(den, k))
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
    wd = default_omega_d(Ts) if omega_d is None else _check_frequency("omega_d", omega_d)
    num_r, num_y, den = controller_tf(spec, design, wd)
    nums, k = np.vstack([num_r, num_y]), _origin_roots(den)
    order = len(den) - 1 if fit_order is None else _check_order(fit_order, k)
    top = nyquist * (1.0 + 1e-12)  # the band may reach pi / Ts itself
    band = 0.8 * nyquist if fit_band is None else _check_frequency("fit_band", fit_band, top)
    wp = design.wc if prewarp is None else _check_frequency("prewarp", prewarp, nyquist)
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
    den_d = np.convolve(_deflate(den_d, k), unit_roots(k))  # the integrator exactly at z = 1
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
    wd = default_omega_d(Ts) if omega_d is None else _check_frequency("omega_d", omega_d)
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
