"""A plant known from measured frequency responses: the loop's ``P`` from data, everything else from a model.

A :class:`MeasuredPlant` holds one measured response per load configuration (a known load inertia,
or the load locked). On a loop with a measured plant (``LoopSpec.measured``) the loaded plant the
controller sees is

    ``P(j w) = P_model(j w) e^{-j w T} R(w)``,  ``R = measured / model``,

with ``log |R|`` and the unwrapped ``arg R`` interpolated between the measured frequencies by cubic
B-splines over ``log w`` (CasADi's interpolating ``bspline``), and held at their values at the band's
ends beyond them (so ``P`` is the measurement at every measured point, and the fitted model,
rescaled, outside the band). The model stays the model's where data cannot reach: the DOB's
``P_n``, the load-locked actuator and load-motion maps of ``H_qly``, DC values, poles, state space
and step responses.

The NLP (:meth:`Correction.cx`, symbolic) and the exact check (:meth:`Correction.at`, numbers)
evaluate the same splines: smooth in ``w`` as the optimiser needs, and one interpolation, so that
what the NLP meets the exact check sees (with noisy data, a linear and a cubic interpolation differ
by the noise between points, more than the NLP's back-off). A locked load is the scenario
``I_l`` = :data:`LOCKED_I_L`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ..errors import ValidationError
from .cx import Cx
from .frf_data import FRFData
from .model import Actuator, loaded_plant
from .poly import polyval

if TYPE_CHECKING:  # scipy loads where it is used
    from scipy.interpolate import BSpline

__all__ = ["MeasuredPlant", "Correction", "LOCKED_I_L", "SAME_LOAD_RTOL"]

#: the load inertia standing for a locked load [kg m^2] (the largest allowed)
LOCKED_I_L = 1e5
#: two load inertias closer than this (relative) are the same configuration
SAME_LOAD_RTOL = 1e-9


@dataclass(frozen=True, eq=False)
class MeasuredPlant:
    """Measured responses of the plant, motor-torque command -> measured torque, one per load.

    Parameters
    ----------
    data : tuple of FRFData
        One measurement per load configuration (different load inertias; at most one locked).
    d_l : float
        Load viscous friction [N m s/rad] of the scenarios the data stand for.
    """

    data: tuple[FRFData, ...]
    d_l: float = 0.0
    inertias: tuple[float, ...] = field(init=False)
    #: corrections made so far, per (model, delay): a loop is specified anew for every evaluation
    _made: dict[tuple[Actuator, float], Correction] = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self) -> None:
        if not self.data:
            raise ValidationError("`plant.frf` must name at least one measured response")
        inertias = tuple(LOCKED_I_L if d.I_l is None else float(d.I_l) for d in self.data)
        for i, a in enumerate(inertias):
            for b in inertias[:i]:
                if abs(a - b) <= SAME_LOAD_RTOL * max(a, b):
                    raise ValidationError(f"`plant.frf`: two measurements at the same load "
                                          f"({_load_text(a)}); give one response per load configuration")
        object.__setattr__(self, "inertias", inertias)

    def index(self, I_l: float) -> int | None:
        """Which measurement stands for the load inertia ``I_l`` [kg m^2] (``None``: none)."""
        for i, v in enumerate(self.inertias):
            if abs(v - I_l) <= SAME_LOAD_RTOL * max(v, I_l):
                return i
        return None

    def measurement(self, I_l: float) -> FRFData:
        """The measurement at the load inertia ``I_l`` [kg m^2]; a ValidationError if there is none."""
        return self.data[self._at(I_l)]

    def band(self, I_l: float) -> tuple[float, float]:
        """The measured band ``(w_min, w_max)`` [rad/s] at ``I_l``."""
        d = self.measurement(I_l)
        return float(d.omega[0]), float(d.omega[-1])

    def resolution(self, I_l: float, widest: bool = False) -> float:
        """The median gap (``widest``: the widest) between neighbouring measured frequencies [decades]."""
        gaps = np.diff(np.log10(self.measurement(I_l).omega))
        return float(np.max(gaps) if widest else np.median(gaps))

    def _at(self, I_l: float) -> int:
        i = self.index(I_l)
        if i is None:
            measured = ", ".join(_load_text(v) for v in self.inertias)
            raise ValidationError(f"no measured response at the load {_load_text(I_l)} "
                                  f"(measured: {measured})")
        return i

    def correction(self, actuator: Actuator, delay: float) -> Correction:
        """``R = measured / model`` of every measurement; the model is ``actuator`` behind ``delay`` [s]."""
        if (actuator, delay) not in self._made:
            self._made[(actuator, delay)] = self._correction(actuator, delay)
        return self._made[(actuator, delay)]

    def _correction(self, actuator: Actuator, delay: float) -> Correction:
        logs, phases = [], []
        for d, inertia in zip(self.data, self.inertias, strict=True):
            num, den = loaded_plant(actuator, inertia, self.d_l)
            s = 1j * d.omega
            model = polyval(num, s) / polyval(den, s) * np.exp(-delay * s)
            ratio = d.response / model
            logs.append(np.log(np.abs(ratio)))
            phases.append(_unwrapped_near_zero(np.angle(ratio)))
        return Correction(self, tuple(np.log(d.omega) for d in self.data), tuple(logs), tuple(phases))


def _unwrapped_near_zero(angle: np.ndarray) -> np.ndarray:
    """``np.unwrap`` shifted by whole turns so that the median phase lies in (-pi, pi]."""
    phase = np.unwrap(angle)
    turns = np.round(np.median(phase) / (2.0 * math.pi))
    return phase - 2.0 * math.pi * turns


def _load_text(I_l: float) -> str:
    return "locked" if I_l >= LOCKED_I_L else f"I_l = {I_l:.6g} kg m^2"


@dataclass(frozen=True, eq=False)
class Correction:
    """``R(w) = measured / model`` at each measured load, in the two forms the evaluators need.

    Attributes
    ----------
    plant : MeasuredPlant
        The measurements.
    log_omega, log_mag, phase : tuple of numpy.ndarray
        Per measurement: ``log w``, ``log |R|`` and the unwrapped ``arg R`` [rad] at the measured points.
    """

    plant: MeasuredPlant
    log_omega: tuple[np.ndarray, ...]
    log_mag: tuple[np.ndarray, ...]
    phase: tuple[np.ndarray, ...]
    numeric: tuple[tuple[BSpline, BSpline], ...] = field(init=False, repr=False)
    symbolic: list[ca.Function] = field(default_factory=list, init=False, repr=False)

    def __post_init__(self) -> None:
        # scipy's interpolating cubic with not-a-knot ends is the function CasADi's "bspline"
        # interpolant builds from the same points (unique; they agree to ~1e-13, see the tests)
        from scipy.interpolate import make_interp_spline

        numeric = tuple((make_interp_spline(x, m, k=3), make_interp_spline(x, a, k=3))
                        for x, m, a in zip(self.log_omega, self.log_mag, self.phase, strict=True))
        object.__setattr__(self, "numeric", numeric)

    def at(self, omega: np.ndarray, I_l: float) -> np.ndarray:
        """``R(j omega)`` at the load ``I_l`` [kg m^2] (``omega`` [rad/s], any shape)."""
        i = self.plant._at(I_l)
        x = self.log_omega[i]
        inside = np.clip(np.log(np.maximum(np.asarray(omega, dtype=float), 1e-300)), x[0], x[-1])
        f_mag, f_arg = self.numeric[i]
        return np.exp(f_mag(inside) + 1j * f_arg(inside))

    def cx(self, omega: ca.SX, I_l: ca.SX) -> Cx:
        """``R(j omega)`` as a CasADi value, the load chosen by ``I_l``.

        ``I_l`` is a parameter of the NLP (the problem's load), so the choice costs nothing in its
        derivatives; a load without a measurement gets ``R = nan``.
        """
        if not self.symbolic:
            z = ca.SX.sym("log_omega")
            for i, x in enumerate(self.log_omega):
                f_mag = ca.interpolant(f"logmag{i}", "bspline", [x], self.log_mag[i])
                f_arg = ca.interpolant(f"phase{i}", "bspline", [x], self.phase[i])
                inside = ca.fmin(ca.fmax(z, x[0]), x[-1])  # held beyond the band
                self.symbolic.append(ca.Function(f"R{i}", [z], [f_mag(inside), f_arg(inside)]))
        mag, arg = ca.SX(math.nan), ca.SX(math.nan)
        for spline, inertia in zip(self.symbolic, self.plant.inertias, strict=True):
            here = ca.fabs(I_l - inertia) <= SAME_LOAD_RTOL * inertia
            m, a = spline(ca.log(omega))
            mag, arg = ca.if_else(here, m, mag), ca.if_else(here, a, arg)
        scale = ca.exp(mag)
        return Cx(scale * ca.cos(arg), scale * ca.sin(arg))
