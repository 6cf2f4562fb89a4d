"""The closed-loop maps of the PD + DOB torque loop as formulas, written once (formulation.md section 3).

Each map is one function of a :class:`Factors` record: the plant, the nominal model, the
filter and the PD law as *values* of any arithmetic type that has ``+``, ``-``, ``*`` and ``/``.
:mod:`seaopt.loop.responses` evaluates them on numpy arrays, Python complex numbers and leading
terms at ``s = 0``; :mod:`seaopt.loop.responses_cx` and :mod:`seaopt.loop.batch_responses` on
CasADi values and on arrays of designs.

The return difference is written ``D = (1 - Q) + P (Q / P_n + C)`` rather
than ``1 + delta Q + P C``: the two are equal, but every term of the former
vanishes like ``s`` at the origin for a free load, so nothing cancels there.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

__all__ = ["MAPS", "Factors", "MAP_FUNCTIONS", "map_formula", "return_difference", "h_ry", "h_dy", "h_ny",
           "h_ru", "h_qly", "loop_gain", "sensitivity", "complementary", "h_nu"]

#: Names of the closed-loop maps, in a fixed order.
MAPS = ("H_ry", "H_dy", "H_ny", "H_ru", "H_qly", "L", "S", "T", "H_nu")


class Factors(NamedTuple):
    """The building blocks of every map, as values of one arithmetic type.

    ``P`` is the loaded plant (``P_n``-like for the nominal loop), ``Pact`` the
    load-locked actuator, ``Pql`` the load-motion-to-torque map, ``Sq = 1 - Q``
    and ``gain = lambda + K_p``. A named tuple rather than a dataclass: root finding makes one
    per evaluation at a single frequency, and a tuple is made in half the time.
    """

    P: Any
    Pn: Any
    Pact: Any
    Pql: Any
    Q: Any
    Sq: Any
    C: Any
    gain: Any


def return_difference(f: Factors) -> Any:
    """``D = 1 + delta Q + P C``; ``1 + L = D / (1 - Q)``."""
    return f.Sq + f.P * (f.Q / f.Pn + f.C)


def h_ry(f: Factors) -> Any:
    """Reference tracking ``H_ry = (lambda + K_p) P / D``."""
    return f.gain * f.P / return_difference(f)


def h_dy(f: Factors) -> Any:
    """Input-disturbance rejection ``H_dy = (1 - Q) P / D``."""
    return f.Sq * f.P / return_difference(f)


def h_ny(f: Factors) -> Any:
    """Measurement-noise transmission ``H_ny = -P (C + Q P_n^-1) / D``."""
    return -(f.P * (f.C + f.Q / f.Pn)) / return_difference(f)


def h_ru(f: Factors) -> Any:
    """Effort ``H_ru = (lambda + K_p) / D`` (plant input per reference)."""
    return f.gain / return_difference(f)


def h_qly(f: Factors) -> Any:
    """Transparency ``H_qly = (1 - Q) P_ql / (1 + P_n C)``: torque per imposed load motion.

    Written with the load-locked actuator ``Pact`` in place of ``P`` in ``D``;
    for the lumped model ``Pact = P_n`` and the denominator is ``1 + P_n C``.
    """
    return f.Sq * f.Pql / (f.Sq + f.Pact * (f.Q / f.Pn + f.C))


def loop_gain(f: Factors) -> Any:
    """Loop gain broken at the plant input ``L = P (C + Q P_n^-1) / (1 - Q)``."""
    return f.P * (f.C + f.Q / f.Pn) / f.Sq


def sensitivity(f: Factors) -> Any:
    """Sensitivity at the plant input ``S = 1 / (1 + L) = (1 - Q) / D``."""
    return f.Sq / return_difference(f)


def complementary(f: Factors) -> Any:
    """Complementary sensitivity ``T = L / (1 + L) = P (C + Q P_n^-1) / D`` (``T = -H_ny``)."""
    return f.P * (f.C + f.Q / f.Pn) / return_difference(f)


def h_nu(f: Factors) -> Any:
    """Noise to command ``H_nu = -(C + Q P_n^-1) / D``: what torque-sensor noise does to ``u``.

    The PD differentiates the measured torque, so for ``K_d > 0`` it grows like ``K_d w``.
    """
    return -(f.C + f.Q / f.Pn) / return_difference(f)


MAP_FUNCTIONS: dict[str, Callable[[Factors], Any]] = {
    "H_ry": h_ry,
    "H_dy": h_dy,
    "H_ny": h_ny,
    "H_ru": h_ru,
    "H_qly": h_qly,
    "L": loop_gain,
    "S": sensitivity,
    "T": complementary,
    "H_nu": h_nu,
}


def map_formula(name: str) -> Callable[[Factors], Any]:
    """The formula of map ``name`` (one of :data:`MAPS`) on :class:`Factors`; ``ValueError`` otherwise."""
    try:
        return MAP_FUNCTIONS[name]
    except KeyError:
        raise ValueError(f"unknown map {name!r}; choose one of {', '.join(MAPS)}") from None
