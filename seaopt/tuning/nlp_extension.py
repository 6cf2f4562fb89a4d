"""What another formulation appends to the tuning NLP (:class:`seaopt.tuning.nlp.TuningNLP`).

The project keeps one definition of the report's sampled requirements and objective
(:mod:`seaopt.tuning.nlp`). A formulation that needs more (the mu epigraph of
:mod:`seaopt.robust.mu_nlp`) does not copy them: it hands the tuning NLP an
:data:`ExtensionBuilder`, which receives the symbolic design once while the NLP is
built and returns an :class:`Extension` of extra variables, parameters, rows and
objective parts. The extended NLP is still built once and re-solved with new values.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

__all__ = ["Extension", "ExtensionBuilder"]


def _column(name: str, value: Any, n: int) -> np.ndarray:
    """``value`` as a float vector of length ``n`` (a scalar is broadcast)."""
    arr = np.broadcast_to(np.asarray(value, dtype=float), (n,)) if np.ndim(value) == 0 else \
        np.asarray(value, dtype=float).ravel()
    if arr.size != n:
        raise ValueError(f"`Extension.{name}` must have {n} entries, got {arr.size}")
    return np.array(arr)


@dataclass(frozen=True, kw_only=True, eq=False)  # eq=False: == of CasADi symbols builds an expression
class Extension:
    """What another formulation appends to a :class:`~seaopt.tuning.nlp.TuningNLP` (built once, with it).

    The report's decision variables, parameters, rows and objective stay as they are;
    an extension adds its own after them. Everything here is symbolic CasADi ``SX`` of
    the design symbols its builder receives (see :data:`ExtensionBuilder`) or fixed
    numbers; its parameter values and starts are passed to :meth:`~seaopt.tuning.nlp.TuningNLP.solve`.

    Parameters
    ----------
    x : casadi.SX
        Extra decision variables, a column of purely symbolic entries (may be empty).
    lbx, ubx : float or array_like
        Their box bounds (scalars broadcast), in the variables' own units.
    x0 : float or array_like
        Their default start (:meth:`~seaopt.tuning.nlp.TuningNLP.start` uses it unless told otherwise).
    p : casadi.SX
        Extra parameters, a column of purely symbolic entries (may be empty); their values
        are ``extra_p`` of :meth:`~seaopt.tuning.nlp.TuningNLP.parameters` /
        :meth:`~seaopt.tuning.nlp.TuningNLP.solve`.
    g : casadi.SX
        Extra constraint rows ``lbg <= g <= ubg``, appended after the report's rows.
    lbg, ubg : float or array_like
        Their bounds (scalars broadcast; ``+-inf`` for one-sided rows).
    objective : casadi.SX, optional
        Replaces the report's objective (eq. 14) when given.
    objective_term : casadi.SX, optional
        Added to the objective (the report's, or ``objective``).

    Raises
    ------
    ValueError
        If ``x`` or ``p`` is not purely symbolic, or a bound has the wrong length.

    Examples
    --------
    >>> t = ca.SX.sym("t")
    >>> Extension(x=t, lbx=0.0, ubx=1.0, x0=0.5, g=t, lbg=0.0, ubg=1.0, objective=t).lbx
    array([0.])
    """

    x: ca.SX = field(default_factory=lambda: ca.SX(0, 1))
    lbx: Any = -math.inf
    ubx: Any = math.inf
    x0: Any = 0.0
    p: ca.SX = field(default_factory=lambda: ca.SX(0, 1))
    g: ca.SX = field(default_factory=lambda: ca.SX(0, 1))
    lbg: Any = -math.inf
    ubg: Any = math.inf
    objective: ca.SX | None = None
    objective_term: ca.SX | None = None

    def __post_init__(self) -> None:
        for name in ("x", "p", "g"):
            object.__setattr__(self, name, ca.vec(ca.SX(getattr(self, name))))
        for name in ("x", "p"):
            value = getattr(self, name)
            if value.numel() and not value.is_valid_input():
                raise ValueError(f"`Extension.{name}` must be purely symbolic (a column of SX.sym)")
        n_x, n_g = self.x.numel(), self.g.numel()
        for name, n in (("lbx", n_x), ("ubx", n_x), ("x0", n_x), ("lbg", n_g), ("ubg", n_g)):
            object.__setattr__(self, name, _column(name, getattr(self, name), n))


#: ``(Kp, Kd, wc) -> Extension``: called once while the NLP is built, with the design as CasADi
#: expressions of its decision variables (``Kd = fit(Kp)`` in mode "rule", ``wc = exp(log wc)``)
ExtensionBuilder = Callable[[ca.SX, ca.SX, ca.SX], Extension]
