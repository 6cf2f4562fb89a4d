"""The plant responses an identification fits, symbolic in the parameters (CasADi).

The same polynomials as every other route (:func:`seaopt.loop.model.lumped_actuator`,
:func:`~seaopt.loop.model.three_body_polynomials`, :func:`~seaopt.loop.model.loaded_plant`), given
CasADi symbols instead of numbers: the load-locked plant ``torque_num / den`` or, at a known load
inertia, the loaded plant ``P`` of docs/formulation.md section 1, times a known delay ``e^{-j w T}``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ..loop.cx import Cx
from ..loop.model import PLANT_RANGES, SEAParams, loaded_plant, lumped_actuator, three_body_polynomials

__all__ = ["Chain", "MODELS", "FIELDS", "DEFAULT_FREE", "RANGES", "response", "chain_of", "plant_values",
           "log_bounds"]

#: model -> its parameters, in the order of the fit's vector
FIELDS = {"lumped": ("k_b", "I_m", "d_m", "d_mg", "k_g", "d_gl"),
          "three_body": ("k_b", "I_m", "d_m", "d_mg", "k_g", "d_gl", "I_g")}
MODELS = tuple(FIELDS)
#: model -> the parameters fitted unless fixed (``d_gl``, the sensor's damping, stays at its given value)
DEFAULT_FREE = {"lumped": ("k_b", "I_m", "d_m", "d_mg", "k_g"),
                "three_body": ("k_b", "I_m", "d_m", "d_mg", "k_g", "I_g")}
#: bounds of every parameter in the fit: the plant's ranges, a zero lower end raised to 1e-6 (the
#: fit is in log coordinates), ``I_g`` over the range of ``I_m``
RANGES = {**{n: (max(PLANT_RANGES[n].lo, 1e-6), PLANT_RANGES[n].hi) for n in FIELDS["lumped"]},
          "I_g": (PLANT_RANGES["I_m"].lo, PLANT_RANGES["I_m"].hi)}


@dataclass(frozen=True)
class Chain:
    """The chain's parameters as numbers or CasADi symbols (a :class:`~seaopt.loop.model.ChainParams`)."""

    I_m: Any
    d_m: Any
    d_mg: Any
    d_gl: Any
    k_g: Any
    k_b: Any


def chain_of(values: dict[str, Any]) -> Chain:
    """The chain of ``values`` (every field of :data:`FIELDS` ``["lumped"]``)."""
    return Chain(values["I_m"], values["d_m"], values["d_mg"], values["d_gl"], values["k_g"], values["k_b"])


def _poly_at(coeffs: Any, s: Cx) -> Cx:
    """``sum_k c_k s^(n-k)`` (highest power first) by Horner's rule."""
    acc = Cx.lift(0.0 * s.re + coeffs[0])
    for c in coeffs[1:]:
        acc = acc * s + c
    return acc


def response(values: dict[str, Any], omega: np.ndarray, I_l: float | None, delay_s: float = 0.0,
             model: str = "lumped", hold_s: float = 0.0) -> Cx:
    """The plant's response at ``omega`` [rad/s]: load locked (``I_l`` None) or at a known load inertia.

    Parameters
    ----------
    values : dict
        Every parameter of ``FIELDS[model]``, numbers or CasADi symbols.
    omega : numpy.ndarray
        Frequencies [rad/s].
    I_l : float or None
        Known load inertia [kg m^2] (free load, no friction); ``None``: the load is locked.
    delay_s : float
        A known pure delay of the measurement [s] (a filter's, a transport delay).
    model : {"lumped", "three_body"}
        The plant model.
    hold_s : float
        Sample time [s] of a zero-order hold on the command and sampling of the torque (0: none):
        the factor ``e^{-j w h/2} sin(w h/2) / (w h/2)``, the hold's own response (its aliases,
        ``P`` beyond the Nyquist frequency, are left out: ``P`` rolls off there).

    Returns
    -------
    Cx
        Real and imaginary parts, one entry per frequency.
    """
    chain = chain_of(values)
    act = lumped_actuator(chain) if model == "lumped" else three_body_polynomials(chain, values["I_g"])
    num, den = (act.torque_num, act.den) if I_l is None else loaded_plant(act, I_l, 0.0)
    w = ca.DM(np.asarray(omega, dtype=float))
    s = Cx(0.0 * w, w)
    p = _poly_at(num, s) / _poly_at(den, s)
    lag = delay_s + 0.5 * hold_s
    if lag:
        p = p * Cx(ca.cos(w * lag), -ca.sin(w * lag))
    if hold_s:
        x = 0.5 * hold_s * np.asarray(omega, dtype=float)
        p = p * ca.DM(np.sinc(x / math.pi))  # numpy's sinc is sin(pi x) / (pi x)
    return p


def plant_values(plant: SEAParams, I_g: float = 0.0) -> dict[str, float]:
    """The fit's parameter values of a plant (``I_g``: its gear inertia, three-body)."""
    return {**{n: float(getattr(plant, n)) for n in FIELDS["lumped"]}, "I_g": I_g}


def log_bounds(name: str) -> tuple[float, float]:
    """Bounds of ``log(name)`` in the fit."""
    lo, hi = RANGES[name]
    return math.log(lo), math.log(hi)
