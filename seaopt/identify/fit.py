"""Fit the SEA's parameters to measured frequency responses: weighted nonlinear least squares.

:func:`identify` minimises, over the logarithms of the free parameters within their ranges,

    sum over measurements and frequencies of |log(P_meas(jw) / P(jw; theta))|^2 / sigma^2

(``log`` complex: the real part is the log-magnitude error, the imaginary part the phase error in
rad; ``sigma`` from the data's coherence or standard deviation, :meth:`FRFData.sigma_log`), in
CasADi with IPOPT and exact derivatives, from a multi-start of :data:`STARTS` points (the given
plant and a seeded Latin hypercube over a decade and a half either side of it). The best fit gives:

- standard errors from the Jacobian ``J`` of the whitened residuals: ``cov(log theta) =
  s^2 (J^T J)^-1`` with ``s^2`` the residual variance per degree of freedom (the data's weights are
  relative), so the error of ``theta_i`` is ``theta_i sqrt(cov_ii)``;
- the directions the data cannot see: right singular vectors of ``J`` whose singular value is
  below :data:`UNSEEN_RTOL` of the largest (structurally unseen), or along which ``log theta`` has
  a standard error above :data:`UNSEEN_LOG_SE` (seen too faintly to say). The load-locked lumped
  response, for one, is fixed by four coefficients (``P_n(0) = 1``: scaling every parameter alike
  leaves it unchanged), so with five free parameters one direction is unseen; then the result is
  ``"underdetermined"``, names the direction and reports no values along it: fix a parameter
  (``fixed``) or add a measurement at a known load.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
from scipy.stats import qmc

from ..errors import ValidationError
from ..loop.frf_data import FRFData
from ..loop.model import SEAParams
from .model import DEFAULT_FREE, FIELDS, MODELS, RANGES, log_bounds, plant_values, response

__all__ = ["Estimate", "Identification", "identify", "STARTS", "UNSEEN_RTOL", "UNSEEN_LOG_SE",
           "SPREAD_DECADES", "MISFIT_SCALE"]

#: starts of the multi-start (the given plant is the first)
STARTS = 24
#: a singular value of the Jacobian below this fraction of the largest is a direction the data do not see
UNSEEN_RTOL = 1e-7
#: a direction along which ``log theta`` has a standard error above this (28 %) is not seen either
UNSEEN_LOG_SE = 0.25
#: the Latin hypercube covers the given value times 10^(+-SPREAD_DECADES)
SPREAD_DECADES = 1.5
#: with weights from the data (std or coherence), a whitened RMS residual above this is a misfit
MISFIT_SCALE = 5.0


@dataclass(frozen=True)
class Estimate:
    """One parameter of a fit.

    Attributes
    ----------
    name : str
        Field name (``k_b``, ``I_m``, ..., ``I_g``).
    value : float
        Fitted value (the given one when fixed) [SI units]; nan when the data do not determine it.
    std_error : float
        Standard error [same unit]; 0 when fixed, nan when the data do not determine it.
    fixed : bool
        Held at its given value.
    """

    name: str
    value: float
    std_error: float
    fixed: bool


@dataclass(frozen=True)
class Identification:
    """What :func:`identify` found.

    Attributes
    ----------
    status : {"identified", "underdetermined", "at_bound", "misfit", "failed"}
        Every free parameter determined; some direction unseen; the best fit at the end of a
        parameter's range; residuals far above the data's own scatter (:data:`MISFIT_SCALE`;
        the model does not explain the data); no start converged.
    message : str
        Why, in one line.
    model : str
        ``"lumped"`` or ``"three_body"``.
    estimates : tuple of Estimate
        Every parameter of the model, in :data:`~seaopt.identify.model.FIELDS` order.
    unseen : tuple of dict
        Each direction the data cannot see: parameter -> component of a unit vector in ``log theta``.
    plant : SEAParams or None
        The given plant with the fitted values (``I_m`` the rotor's and the gear's together);
        ``None`` unless ``"identified"``.
    I_g : float
        Fitted gear inertia [kg m^2] (0 for the lumped model).
    misfit_db, misfit_deg : float
        Root-mean-square magnitude [dB] and phase [deg] error of the fit over every point.
    residuals : tuple of numpy.ndarray
        Per measurement, ``log(P_meas / P_fit)`` per frequency (complex: log-magnitude, phase in rad).
    starts, converged : int
        Multi-start points, and how many IPOPT solved.
    scale : float
        Root-mean-square whitened residual (1: the fit is as good as the data's weights say; it
        scales the standard errors).
    """

    status: str
    message: str
    model: str
    estimates: tuple[Estimate, ...]
    unseen: tuple[dict[str, float], ...]
    plant: SEAParams | None
    I_g: float
    misfit_db: float
    misfit_deg: float
    residuals: tuple[np.ndarray, ...]
    starts: int
    converged: int
    scale: float = math.nan

    def value(self, name: str) -> float:
        """The fitted (or fixed) value of ``name``."""
        return next(e.value for e in self.estimates if e.name == name)


def identify(data: Sequence[FRFData], plant: SEAParams, *, model: str = "lumped",
             fixed: Mapping[str, float] | None = None, I_g: float = 0.0, delay_s: float = 0.0,
             hold_s: float = 0.0, starts: int = STARTS, seed: int = 0) -> Identification:
    """Fit ``model`` to the measurements ``data`` (module docstring).

    Parameters
    ----------
    data : sequence of FRFData
        Measurements, load-locked or at known load inertias.
    plant : SEAParams
        Given values: the first start, and the values of the parameters not fitted (``n``,
        ``k_tau``, ``d_cm``, ``d_gl`` unless freed by the model's defaults, and ``fixed``).
    model : {"lumped", "three_body"}
        The plant model fitted.
    fixed : mapping of str to float, optional
        Parameters held at these values.
    I_g : float
        Given gear inertia [kg m^2] of the three-body model (its first start; default I_m / 4).
    delay_s : float
        A known delay in every measurement [s] (a filter's, a transport delay).
    hold_s : float
        Sample time [s] of the zero-order hold of sampled data (0: continuous data), its response
        modelled (:func:`seaopt.identify.model.response`).
    starts : int
        Multi-start points, in [1, 1000].
    seed : int
        Seed of the Latin hypercube.
    """
    if model not in MODELS:
        raise ValidationError(f"`model` must be one of {', '.join(MODELS)}, got {model!r}")
    if not data:
        raise ValidationError("identify needs at least one measurement")
    if not (isinstance(starts, int) and 1 <= starts <= 1000):
        raise ValidationError(f"`starts` must be an integer in [1, 1000], got {starts!r}")
    fixed = dict(fixed or {})
    for name, v in fixed.items():
        if name not in FIELDS[model]:
            raise ValidationError(f"`fix` names {name!r}, not a parameter of the {model} model "
                                  f"({', '.join(FIELDS[model])})")
        lo, hi = RANGES[name]
        if not lo <= v <= hi:
            raise ValidationError(f"`fix.{name}` must be in [{lo:g}, {hi:g}], got {v!r}")
    given = {**plant_values(plant, I_g or plant.I_m / 4.0), **fixed}
    free = tuple(n for n in DEFAULT_FREE[model] if n not in fixed)
    if not free:
        raise ValidationError("every parameter is fixed: nothing to fit")
    for label, v in (("delay_s", delay_s), ("hold_s", hold_s)):
        if not (math.isfinite(v) and 0.0 <= v <= 0.1):
            raise ValidationError(f"`{label}` must be in [0, 0.1] s, got {v!r}")
    problem = _Problem(data, given, free, model, delay_s, hold_s)
    return problem.solve(starts, seed, plant, fixed)


class _Problem:
    """The least-squares NLP, built once and solved from every start."""

    def __init__(self, data: Sequence[FRFData], given: dict[str, float], free: tuple[str, ...], model: str,
                 delay_s: float, hold_s: float) -> None:
        self.data, self.given, self.free, self.model = data, given, free, model
        self.delay_s, self.hold_s = delay_s, hold_s
        z = ca.SX.sym("log_theta", len(free))
        values: dict[str, Any] = {**given, **{n: ca.exp(z[i]) for i, n in enumerate(free)}}
        parts = []
        for d in data:
            p = response(values, d.omega, d.I_l, delay_s, model, hold_s)
            meas = ca.DM(d.response.real), ca.DM(d.response.imag)
            den = p.re * p.re + p.im * p.im
            ratio_re = (meas[0] * p.re + meas[1] * p.im) / den  # meas / p
            ratio_im = (meas[1] * p.re - meas[0] * p.im) / den
            sigma = ca.DM(d.sigma_log())
            parts += [0.5 * ca.log(ratio_re * ratio_re + ratio_im * ratio_im) / sigma,
                      ca.atan2(ratio_im, ratio_re) / sigma]
        r = ca.vertcat(*parts)
        self.residual = ca.Function("r", [z], [r])
        self.jacobian = ca.Function("J", [z], [ca.jacobian(r, z)])
        # three-body: the rotor keeps I_m - I_g > 0 (at least 1e-3 of I_m)
        g = ca.SX(0, 1)
        if model == "three_body":
            g = ca.log(values["I_m"] + 0.0 * z[0]) - ca.log(values["I_g"] + 0.0 * z[0])
        self.lbg = np.full(g.numel(), math.log(1.0 / (1.0 - 1e-3)))
        self.solver = ca.nlpsol("fit", "ipopt", {"x": z, "f": 0.5 * ca.dot(r, r), "g": g},
                                {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                                 "ipopt.tol": 1e-12, "ipopt.max_iter": 300})
        self.lo = np.array([log_bounds(n)[0] for n in free])
        self.hi = np.array([log_bounds(n)[1] for n in free])

    def _starts(self, n: int, seed: int) -> np.ndarray:
        centre = np.clip(np.log([self.given[k] for k in self.free]), self.lo, self.hi)
        if n == 1:
            return centre[None, :]
        unit = qmc.LatinHypercube(d=len(self.free), seed=seed).random(n - 1)
        spread = SPREAD_DECADES * math.log(10.0)
        points = centre + (2.0 * unit - 1.0) * spread
        return np.vstack([centre, np.clip(points, self.lo, self.hi)])

    def solve(self, starts: int, seed: int, plant: SEAParams, fixed: dict[str, float]) -> Identification:
        best, best_f, converged = None, math.inf, 0
        for x0 in self._starts(starts, seed):
            sol = self.solver(x0=x0, lbx=self.lo, ubx=self.hi, lbg=self.lbg, ubg=math.inf)
            if not self.solver.stats()["success"]:
                continue
            converged += 1
            if float(sol["f"]) < best_f:
                best, best_f = np.asarray(sol["x"]).ravel(), float(sol["f"])
        if best is None:
            return _failed(self, plant, starts)
        # IPOPT relaxes bounds by ~1e-8; the plant's ranges are exact
        return _result(self, np.clip(best, self.lo, self.hi), plant, fixed, starts, converged)


def _failed(p: _Problem, plant: SEAParams, starts: int) -> Identification:
    est = tuple(Estimate(n, p.given[n], math.nan, n not in p.free) for n in FIELDS[p.model])
    return Identification("failed", f"IPOPT converged from none of {starts} starts", p.model, est, (), None,
                          0.0, math.nan, math.nan, (), starts, 0)


def _result(p: _Problem, z: np.ndarray, plant: SEAParams, fixed: dict[str, float], starts: int,
            converged: int) -> Identification:
    r = np.asarray(p.residual(z)).ravel()
    _, sv, vt = np.linalg.svd(np.asarray(p.jacobian(z)), full_matrices=False)
    s2 = float(r @ r) / max(r.size - len(p.free), 1)
    unseen_rows = [k for k in range(sv.size)
                   if sv[k] <= UNSEEN_RTOL * sv[0] or math.sqrt(s2) > UNSEEN_LOG_SE * sv[k]]
    seen = [k for k in range(sv.size) if k not in unseen_rows]
    cov = (vt[seen].T / sv[seen] ** 2) @ vt[seen] * s2  # pseudo-inverse on the seen directions
    values = {**p.given, **{n: float(math.exp(z[i])) for i, n in enumerate(p.free)}}
    blind = {n for k in unseen_rows for i, n in enumerate(p.free) if abs(vt[k, i]) > 1e-3}
    unseen = tuple({n: float(vt[k, i]) for i, n in enumerate(p.free) if abs(vt[k, i]) > 1e-3}
                   for k in unseen_rows)
    residuals = tuple(_log_residual(p, d, values) for d in p.data)
    every = np.concatenate(residuals)
    misfit_db = float(20.0 / math.log(10.0) * np.sqrt(np.mean(every.real ** 2)))
    misfit_deg = float(np.degrees(np.sqrt(np.mean(every.imag ** 2))))
    at_bound = [n for i, n in enumerate(p.free) if min(z[i] - p.lo[i], p.hi[i] - z[i]) < 1e-6]
    status, message = _verdict(unseen, blind, len(p.free), converged, starts)
    weighted = all(d.std is not None or d.coherence is not None for d in p.data)
    if weighted and math.sqrt(s2) > MISFIT_SCALE:
        status = "misfit"
        message = (f"the {p.model} model does not explain these data: its residuals are {math.sqrt(s2):.3g} "
                   f"times the data's own scatter ({misfit_db:.3g} dB, {misfit_deg:.3g} deg RMS); no values "
                   "are reported" + ("" if p.model == "three_body" else " (try --model three_body)"))
    elif at_bound and not unseen:
        status = "at_bound"
        message = (f"the best fit puts {', '.join(at_bound)} at the end of its range: the {p.model} model "
                   "does not explain these data (see the misfit); no values are reported")
    return Identification(status, message, p.model, _estimates(p, values, cov, blind), unseen,
                          _fitted_plant(p, plant, values) if status == "identified" else None,
                          values["I_g"] if p.model == "three_body" else 0.0,
                          misfit_db, misfit_deg, residuals, starts, converged, math.sqrt(s2))


def _estimates(p: _Problem, values: dict[str, float], cov: np.ndarray,
               blind: set[str]) -> tuple[Estimate, ...]:
    est = []
    for name in FIELDS[p.model]:
        if name not in p.free:
            est.append(Estimate(name, values[name], 0.0, True))
        elif name in blind:  # any value along an unseen direction fits as well: report none
            est.append(Estimate(name, math.nan, math.nan, False))
        else:
            i = p.free.index(name)
            est.append(Estimate(name, values[name], values[name] * math.sqrt(max(cov[i, i], 0.0)), False))
    return tuple(est)


def _fitted_plant(p: _Problem, plant: SEAParams, values: dict[str, float]) -> SEAParams:
    fitted = {n: (float(np.clip(values[n], *RANGES[n])) if n in p.free else values[n])
              for n in FIELDS["lumped"]}
    return SEAParams(**{**{f: getattr(plant, f) for f in SEAParams.field_names()}, **fitted})


def _log_residual(p: _Problem, d: FRFData, values: dict[str, float]) -> np.ndarray:
    model = response(values, d.omega, d.I_l, p.delay_s, p.model, p.hold_s)
    fit = np.asarray(model.re).ravel() + 1j * np.asarray(model.im).ravel()
    return np.log(d.response / fit)


def _verdict(unseen: tuple[dict[str, float], ...], blind: set[str], n_free: int, converged: int,
             starts: int) -> tuple[str, str]:
    if unseen:
        names = ", ".join(sorted(blind))
        return ("underdetermined", f"the data determine {n_free - len(unseen)} combinations of the {n_free} "
                f"free parameters; not seen: {len(unseen)} direction(s) involving {names}: fix one of them "
                "(e.g. --fix k_g=...) or add a measurement at a known load (FILE@I_l)")
    return "identified", (f"every free parameter determined (IPOPT converged from {converged} of {starts} "
                          "starts)")
