"""Crossings and peaks of a response on a log grid, refined exactly (formulation.md section 4).

A crossing is bracketed between two grid points where the sampled function changes sign (or
found between them where a dip hides a pair, see :func:`crossings`) and root-found with
Brent's method in ``log omega``; a peak is the grid maximum refined by a bounded search between
its neighbours, with the DC limit and the value at infinity in the comparison (:func:`peak`).
The exact metrics of :mod:`seaopt.loop.metrics` are built from these two.

The functions refined here are called with the whole grid (an array) and, while refining, with
one frequency as a Python ``float``; there they may return a number or a one-element array
(:func:`at`). Root finding and peak searches call them hundreds of times per design, and a
response that answers a float with a Python ``complex``
(:func:`seaopt.loop.responses.response_function`) spares each call the cost of one-element arrays.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["OMEGA_INF", "Response", "at", "crossings", "peak"]

#: ``omega -> value``: the grid (an array) gives an array, one frequency (a float) a number or a
#: one-element array
Response = Callable[[Any], Any]


def at(g: Response, omega: float) -> Any:
    """``g`` at the one frequency ``omega`` [rad/s], as a number (the element of a one-element array)."""
    value = g(omega)
    return value.reshape(-1)[0] if isinstance(value, np.ndarray) else value


def crossings(g: Response, omega: np.ndarray,
              values: np.ndarray | None = None) -> list[float]:
    """Every sign change of the real function ``g`` on ``omega``, root-found in ``log omega``.

    Sign changes between neighbouring grid points are bracketed directly. A pair of
    crossings that fits between grid points (a shallow dip of ``|H|`` through a level,
    say) leaves no sign change on the grid, so every grid point where ``|g|`` has a
    local minimum without a sign change beside it, and where the parabola through it
    and its neighbours comes within half of its value of zero, is refined by a bounded
    search; if ``g`` changes sign there, both crossings are bracketed on either side
    of that extremum. Exact zeros on grid points count once. Returned in increasing order.
    ``values``: ``g(omega)`` when the caller has it already.
    """
    from scipy.optimize import minimize_scalar

    values = g(omega) if values is None else values
    logw = np.log(omega)

    def h(x: float) -> float:
        return float(at(g, math.exp(x)))

    out = [float(w) for w in omega[values == 0.0]]
    brackets = [(logw[i], logw[i + 1]) for i in np.flatnonzero(values[:-1] * values[1:] < 0.0)]
    mag, sign = np.abs(values), np.sign(values)
    hidden = ((mag[1:-1] < mag[:-2]) & (mag[1:-1] <= mag[2:])
              & (sign[:-2] == sign[1:-1]) & (sign[1:-1] == sign[2:]) & (sign[1:-1] != 0.0))
    for j in np.flatnonzero(hidden) + 1:
        s = float(sign[j])
        y0, y1, y2 = s * values[j - 1], s * values[j], s * values[j + 1]
        curv, slope = 0.5 * (y0 + y2) - y1, 0.5 * (y2 - y0)
        if not curv > 0.0 or y1 - slope * slope / (4.0 * curv) > 0.5 * y1:
            continue  # the parabola through the three samples stays well clear of zero
        res = minimize_scalar(lambda x, s=s: s * h(x), bounds=(logw[j - 1], logw[j + 1]), method="bounded",
                              options={"xatol": 1e-12})
        if res.fun < 0.0:  # g crosses zero and back between logw[j - 1] and logw[j + 1]
            brackets += [(logw[j - 1], float(res.x)), (float(res.x), logw[j + 1])]
    out += [_root(h, lo, hi) for lo, hi in brackets]
    return sorted(out)


def _root(h: Callable[[float], float], lo: float, hi: float) -> float:
    """The crossing in ``[lo, hi]`` (log frequency) as a frequency [rad/s].

    The bracket comes from vectorised values; a one-frequency call of the same map may round
    differently, so where it sees no sign change the crossing is within rounding of an end:
    the end with the smaller ``|h|`` is returned instead of letting Brent's method fail.
    """
    from scipy.optimize import brentq

    a, b = h(lo), h(hi)
    if a == 0.0 or b == 0.0 or (a > 0.0) == (b > 0.0):
        return math.exp(lo if abs(a) <= abs(b) else hi)

    def known(x: float) -> float:  # brentq starts at both ends, whose values are in hand
        return a if x == lo else b if x == hi else h(x)
    return math.exp(brentq(known, lo, hi, xtol=1e-13, rtol=1e-13))


def peak(h: Response, omega: np.ndarray, dc: float, at_infinity: bool = False,
         values: np.ndarray | None = None) -> tuple[float, float]:
    """Supremum of ``|h(jw)|`` over ``w >= 0``: ``(value, omega_at_peak)``.

    The grid maximum is refined by a bounded search between its neighbours;
    the DC limit ``dc`` counts too (frequency 0), and with ``at_infinity`` (a
    continuous-time map; a sampled one is periodic) so does the value at
    :data:`OMEGA_INF` (returned as ``omega = inf``): a map that is largest at DC or
    approaches its supremum as ``w -> inf`` (the nominal effort tends to
    ``lambda + K_p`` from below) is not under-estimated. ``values``: ``h(omega)`` when the
    caller has it already.
    """
    from scipy.optimize import minimize_scalar

    mag = np.abs(h(omega) if values is None else values)
    i = int(np.argmax(mag))
    best, where = float(mag[i]), float(omega[i])
    if 0 < i < len(omega) - 1:
        res = minimize_scalar(
            lambda x: -float(abs(at(h, math.exp(x)))),
            bounds=(math.log(omega[i - 1]), math.log(omega[i + 1])),
            method="bounded",
            options={"xatol": 1e-12},
        )
        if -res.fun > best:
            best, where = float(-res.fun), math.exp(res.x)
    if abs(dc) >= best:
        best, where = abs(dc), 0.0
    at_inf = float(abs(at(h, OMEGA_INF))) if at_infinity else -math.inf
    if at_inf > best:
        return at_inf, math.inf
    return best, where


#: frequency [rad/s] standing for ``w -> inf`` in :func:`peak`: far above any mode of an actuator loop,
#: where a proper rational map is at its limit to ~1e-10 (relative) and float64 still holds its powers
OMEGA_INF = 1e12
