"""The closed-loop maps of :mod:`seaopt.loop.responses` evaluated in CasADi, for the tuning NLP.

The same written-once formulas (:func:`seaopt.loop.maps.map_formula`) on CasADi values:
``(re, im)`` pairs (:class:`seaopt.loop.cx.Cx`) for the frequency responses, and leading terms
(:class:`seaopt.loop.poly.Leading`) with CasADi coefficients for the exact DC limits.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import casadi as ca

from .cx import Cx
from .maps import map_formula
from .poly import Leading
from .responses import LoopSpec, build_factors

__all__ = ["casadi_map", "cx_polyval", "casadi_dc_value"]


def casadi_map(spec: LoopSpec, name: str, nominal: bool = False) -> ca.Function:
    """CasADi function ``(omega, Kp, Kd, wc, I_l, d_l) -> (re, im)`` of one map.

    Built with SX; call it with numbers or symbols, or ``.map(N)`` it over a grid.
    With ``nominal=True`` the load inputs are accepted but unused.
    """
    fn = map_formula(name)
    w, Kp, Kd, wc, I_l, d_l = (ca.SX.sym(n) for n in ("omega", "Kp", "Kd", "wc", "I_l", "d_l"))
    s = Cx(0.0 * w, w)

    def ratio(num: Sequence[Any], den: Sequence[Any]) -> Cx:
        return cx_polyval(num, s) / cx_polyval(den, s)

    delay = Cx(ca.cos(w * spec.delay), -ca.sin(w * spec.delay)) if spec.delay > 0.0 else None
    corr = None if nominal or spec.correction is None else spec.correction.cx(w, I_l)
    f = build_factors(spec, ratio, Kp, Kd, wc, None if nominal else (I_l, d_l), delay, corr)
    h = Cx.lift(fn(f))
    return ca.Function(
        name, [w, Kp, Kd, wc, I_l, d_l], [h.re, h.im],
        ["omega", "Kp", "Kd", "wc", "I_l", "d_l"], ["re", "im"],
    )


def cx_polyval(p: Sequence[Any], s: Cx) -> Cx:
    """Polynomial ``p`` (highest power first, numbers or CasADi expressions) at ``s`` by Horner's rule.

    Examples
    --------
    >>> v = cx_polyval([1.0, 0.0, 1.0], Cx(0.0, 2.0))  # s^2 + 1 at s = 2j
    >>> (v.re, v.im)
    (-3.0, 0.0)
    """
    acc = Cx.lift(p[0])
    for c in p[1:]:
        acc = acc * s + c
    return acc


def casadi_dc_value(spec: LoopSpec, name: str, nominal: bool = False, d_l: float = 0.0) -> ca.Function:
    """CasADi function ``(Kp, Kd, wc, I_l) -> value at s = 0`` of one map (finite limits only).

    ``d_l`` is structural (a free load and a viscous one have different leading
    orders), so it is fixed when the function is built.
    """
    fn = map_formula(name)
    Kp, Kd, wc, I_l = (ca.SX.sym(n) for n in ("Kp", "Kd", "wc", "I_l"))
    f = build_factors(spec, Leading.ratio, Kp, Kd, wc, None if nominal else (I_l, d_l))
    lead = Leading.lift(fn(f))
    if lead.order < 0:
        raise ValueError(f"{name} is unbounded at s = 0 for this loop")
    value = lead.coef if lead.order == 0 else ca.SX(0.0)
    return ca.Function(f"{name}_dc", [Kp, Kd, wc, I_l], [value], ["Kp", "Kd", "wc", "I_l"], ["dc"])
