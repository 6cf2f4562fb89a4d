"""The free mode's damping rows: the nominal PD loop's cubic matched to a damped pair and a real pole.

``chi(s) = den(s) + num(s) (K_d s + K_p)`` (the nominal loop's characteristic polynomial) is
matched coefficient by coefficient to ``(s^2 + 2 zeta w_n s + w_n^2)(s + p)``: three exact
equalities in ``K_p, K_d, w_n, zeta, p``; the damping requirement is then the bound on ``zeta``.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ..goals.context import Block, RowBuilder
from ..loop.poly import polyadd, polymul
from ..loop.responses import LoopSpec

__all__ = ["add_free_damping", "cubic_factors"]


def add_free_damping(b: RowBuilder, spec: LoopSpec) -> None:
    """``Kd`` and the cubic's factors ``(w_n, zeta, p)`` as variables, with the three matching rows."""
    cubic = ca.vertcat(*(ca.SX.sym(n) for n in ("omega_n", "zeta", "p")))
    n = cubic.numel()
    b.variables.append(Block("Kd", b.Kd, np.full(1, -math.inf), np.full(1, math.inf),
                             start=lambda s: np.array([s.design.Kd])))
    b.variables.append(Block("damping_cubic", cubic, np.full(n, -math.inf), np.full(n, math.inf),
                             start=lambda s: np.array(cubic_factors(spec, s.design.Kp, s.design.Kd))))
    nom = spec.nominal
    chi = polyadd(list(nom.den), polymul(list(nom.torque_num), [b.Kd, b.Kp]))
    target = polymul([1.0, 2.0 * cubic[1] * cubic[0], cubic[0] * cubic[0]], [1.0, cubic[2]])
    for k in range(1, 4):  # relative residuals of the monic cubic's coefficients
        residual = (chi[k] / chi[0] - target[k]) / (abs(float(nom.den[k] / nom.den[0])) + 1.0)
        b.add(f"damping[{k - 1}]", residual, 0.0, 0.0)


def cubic_factors(spec: LoopSpec, Kp: float, Kd: float) -> tuple[float, float, float]:
    """``(omega_n, zeta, p)`` of the nominal PD cubic: the least-damped pair and the real pole."""
    nom = spec.nominal
    chi = np.asarray(polyadd(list(nom.den), polymul(list(nom.torque_num), [Kd, Kp])), dtype=float)
    roots = np.roots(chi)
    order = np.argsort(np.abs(roots.imag) < 1e-9 * np.abs(roots))  # complex pair first
    pair, real = roots[order[:2]], roots[order[2]]
    wn = math.sqrt(abs(pair[0] * pair[1]))
    return wn, float(-(pair[0] + pair[1]).real / (2.0 * wn)), float(-real.real)
