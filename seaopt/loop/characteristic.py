"""The closed-loop characteristic polynomial: the poles of the minimal loop, in any arithmetic.

:func:`characteristic_coefficients` works on floats, numpy arrays and CasADi symbols (the pole
goals' NLP rows, :mod:`seaopt.goals.poles`); :func:`characteristic_polynomial` is its float form
with the leading exact zeros stripped (stability, :func:`seaopt.loop.metrics.stability`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .controller import Design
from .model import Load, loaded_plant
from .poly import polyadd, polymul
from .responses import LoopSpec

__all__ = ["characteristic_polynomial", "characteristic_coefficients"]


def characteristic_polynomial(spec: LoopSpec, design: Design, load: Load | None) -> np.ndarray:
    """Closed-loop characteristic polynomial, highest power first.

    ``chi = D * den(Q) * den(P) * num(P_n)``; with ``P = N_p / D_p``,
    ``P_n = N_n / D_n``, ``Q = N_q / D_q`` and ``C = c(s)``:

        chi = (D_q - N_q) D_p N_n + N_p (N_q D_n + c D_q N_n)

    It ignores ``spec.delay`` (a delay has no characteristic polynomial; see
    :func:`seaopt.loop.metrics.stability`). Its roots are the poles of the minimal loop
    (plant with the factor ``s``
    cancelled, controller of order ``deg D_q + deg N_n``). A test holds
    ``chi(jw)`` to ``D(jw) D_q D_p N_n`` from :func:`seaopt.loop.responses.return_difference`.
    """
    pair = None if load is None else (load.I_l, load.d_l)
    chi = characteristic_coefficients(spec, design.Kp, design.Kd, design.wc, pair)
    arr = np.asarray(chi, dtype=float)
    nz = np.flatnonzero(arr)
    return arr[nz[0]:]


def characteristic_coefficients(
    spec: LoopSpec, Kp: Any, Kd: Any, wc: Any, load: tuple[Any, Any] | None
) -> list[Any]:
    """The coefficients of :func:`characteristic_polynomial` in any arithmetic, highest power first.

    ``Kp, Kd, wc`` and ``load = (I_l, d_l)`` (``None``: the nominal loop) may be floats, numpy
    arrays (one design per entry, broadcast) or CasADi symbols: the formula uses only ``+`` and
    ``*`` (:mod:`seaopt.loop.poly`). Nothing is stripped: leading coefficients that are exact
    zeros (e.g. ``d_gl = 0``) and the exact zero constant term of a free load with a DOB (its
    structural origin pole) are left in place for the caller.
    """
    nom, filt = spec.nominal, spec.filt
    if load is None:
        Np, Dp = list(nom.torque_num), list(nom.den)
    else:
        Np, Dp = loaded_plant(spec.actuator, load[0], load[1])
    Nn, Dn = list(nom.torque_num), list(nom.den)
    c = [Kd, Kp]
    if not filt.active:  # PD only: no DOB states, chi = D_p + N_p c
        return polyadd(Dp, polymul(Np, c))
    Nq, Dq, Sq = filt.num(wc), filt.den(wc), filt.complement_num(wc)
    return polyadd(polymul(Sq, Dp, Nn), polymul(Np, polyadd(polymul(Nq, Dn), polymul(c, Dq, Nn))))
