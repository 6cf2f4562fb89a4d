"""Passivity of the interaction port: the actuator as the load feels it.

The port impedance is ``Z_p(s) = -H_qly(s) / s`` [N m s/rad]: the torque the actuator exerts
on the load per load velocity, signed so that the PD loop without DOB is passive
(``Re Z_p(jw) >= 0`` at every frequency; a spring and a damper pushing back). A linear port
is passive iff ``Re Z_p(jw) >= 0`` for every ``w``; the goal measures the worst
``cos(arg Z_p(jw)) = Re Z_p / |Z_p|`` over a band, which is scale-free.

The sign changes need no grid: with ``Z_p = N / D``, ``Re Z_p(jw) = Re[N(jw) conj D(jw)] /
|D(jw)|^2``, and the numerator is an even polynomial in ``w``, i.e. a polynomial in ``w^2``.
Its positive real roots are the candidates; because polynomial roots of high degree lose
digits, each candidate only brackets a crossing, which is then root-found on the accurate
map (and signs between candidates are read off the map too).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .controller import Design
from .maps import h_qly
from .metrics import MetricGrid
from .model import Load
from .poly import Rational
from .responses import LoopSpec, evaluate_factors, factor_polynomials, response_function

__all__ = ["Passivity", "port_cosine", "port_impedance", "real_part_roots", "passivity"]


@dataclass(frozen=True)
class Passivity:
    """The passivity of one design's interaction port over a band.

    Attributes
    ----------
    index : float
        ``min cos(arg Z_p(jw))`` over the band, in [-1, 1]; ``>= 0`` iff passive there.
    worst_omega : float
        Where that minimum lies [rad/s].
    crossings : tuple of float
        Every frequency in the band where ``Re Z_p`` changes sign [rad/s], increasing.
    band : tuple of float
        The band ``(lo, hi)`` [rad/s].
    """

    index: float
    worst_omega: float
    crossings: tuple[float, ...]
    band: tuple[float, float]

    @property
    def passive(self) -> bool:
        """``Re Z_p(jw) >= 0`` everywhere in the band."""
        return self.index >= 0.0


def port_cosine(h: np.ndarray) -> np.ndarray:
    """``cos(arg Z_p)`` from values of ``H_qly(jw)``: ``Z_p = -H_qly / (jw)`` has ``Re = -Im H / w``."""
    return -h.imag / np.abs(h)


def port_impedance(spec: LoopSpec, design: Design, load: Load | None) -> tuple[np.ndarray, np.ndarray]:
    """``(num, den)`` of ``Z_p = -H_qly / s``, highest power first (common factors not cancelled)."""
    pair = None if load is None else (load.I_l, load.d_l)
    polys = factor_polynomials(spec, design.Kp, design.Kd, design.wc, pair)
    h = h_qly(evaluate_factors(polys, Rational.ratio))
    z = -Rational.lift(h) / Rational([1.0, 0.0])
    return np.asarray(z.num, dtype=float), np.asarray(z.den, dtype=float)


def _on_axis(p: np.ndarray, scale: float) -> np.ndarray:
    """Coefficients of ``p(j scale x)`` in ``x``, highest power first (complex)."""
    k = np.arange(p.size - 1, -1, -1)
    return p * (1j * scale) ** k


def real_part_roots(num: np.ndarray, den: np.ndarray, scale: float) -> np.ndarray:
    """Positive ``w`` where ``Re[N(jw) conj D(jw)]`` may vanish (candidates, increasing) [rad/s].

    ``scale`` [rad/s] normalises the frequency so the coefficients stay within float range.
    """
    prod = np.polymul(_on_axis(num, scale), np.conj(_on_axis(den, scale))).real
    even = prod[::-1][::2][::-1]  # the odd powers of x vanish exactly: a polynomial in x^2
    nz = np.flatnonzero(even)
    if nz.size == 0:
        return np.zeros(0)
    even = even[nz[0]:] / np.max(np.abs(even))
    y = np.roots(even)
    keep = (np.abs(y.imag) <= 1e-6 * np.maximum(np.abs(y), 1.0)) & (y.real > 0.0)
    return np.sort(scale * np.sqrt(y.real[keep]))


def passivity(spec: LoopSpec, design: Design, load: Load | None = None,
              band: tuple[float, float] = (0.0, math.inf)) -> Passivity:
    """The passivity of ``design``'s interaction port over ``band`` [rad/s] (see module)."""
    from scipy.optimize import minimize_scalar

    h = response_function(spec, "H_qly", design, load)

    def cos_arg(w: float) -> float:
        value = h(np.array([w]))
        return float(port_cosine(value)[0]) if value[0] != 0.0 else 0.0

    lo, hi = band
    num, den = port_impedance(spec, design, load)
    candidates = real_part_roots(num, den, max(design.wc, 1.0))
    crossings = _crossings(cos_arg, candidates)
    inside = tuple(w for w in crossings if lo <= w <= hi)
    grid = MetricGrid().omega()
    edges = [w for w in (lo, hi) if 0.0 < w < math.inf]
    points = np.unique(np.concatenate([grid[(grid > lo) & (grid < hi)], edges,
                                       candidates[(candidates > lo) & (candidates < hi)]]))
    values = port_cosine(h(points))
    i = int(np.argmin(values))
    index, worst = float(values[i]), float(points[i])
    if 0 < i < points.size - 1:
        res = minimize_scalar(lambda x: cos_arg(math.exp(x)), bounds=(math.log(points[i - 1]),
                              math.log(points[i + 1])), method="bounded", options={"xatol": 1e-12})
        if res.fun < index:
            index, worst = float(res.fun), math.exp(float(res.x))
    return Passivity(index=index, worst_omega=worst, crossings=inside, band=band)


def _crossings(f: Callable[[float], float], candidates: np.ndarray) -> tuple[float, ...]:
    """The sign changes of ``f`` at the candidate roots, each bracketed between its neighbours."""
    from scipy.optimize import brentq

    if candidates.size == 0:
        return ()
    edges = np.concatenate([[candidates[0] / 10.0], np.sqrt(candidates[:-1] * candidates[1:]),
                            [candidates[-1] * 10.0]])
    signs = [f(float(w)) for w in edges]
    out = []
    for a, b, fa, fb in zip(edges[:-1], edges[1:], signs[:-1], signs[1:], strict=True):
        if fa == 0.0 or fb == 0.0 or (fa > 0.0) != (fb > 0.0):
            out.append(float(brentq(f, a, b, xtol=1e-14 * a, rtol=1e-13)) if fa * fb < 0.0 else
                       float(a if fa == 0.0 else b))
    return tuple(out)
