"""The unit-step response in CasADi: an exact discretisation on a doubling time grid.

For the tuning NLP the step response of ``H_ry`` or ``H_dy`` is written as CasADi SX in the
design and the load. The realisation is that of :func:`seaopt.loop.step.realise` without the
power-of-two balancing (the coefficient-ratio scaling is a smooth function of the design): the
observable form of the monic denominator with state ``i`` divided by ``a_i``, every entry the size
of a pole. With ``xi = [x; q; u]`` (``q = int_0^t (y - y_f)``, ``u = 1``) the augmented matrix
``M`` gives ``xi(t + h) = expm(M h) xi(t)`` exactly.

CasADi SX has no matrix exponential, and it is not needed at more than one step: the first
step ``h_0`` is ``1 / (8 omega_max)`` of the problem's grid, so ``||M h_0||`` is a fraction of a
pole over ``omega_max`` and a degree-:data:`TAYLOR` Taylor polynomial is exact to rounding (its
remainder, ``(||M h_0||)^9 / 9!``, is below 1e-16 for ``||M h_0|| <= 0.2``, i.e. poles up to
``1.6 omega_max``). Every later step doubles: ``expm(M 2^{j+1} h_0) = expm(M 2^j h_0)^2`` (the
*ladder*), exact up to rounding. The grid (:func:`doubling_grid`) has ``2 K`` steps of ``h_0``
then ``K`` (:data:`PER_DOUBLING`) steps of each ``2^j h_0``: its relative spacing stays between
``1 / (2K)`` and ``1 / K`` from ``h_0`` to past ``HORIZON / omega_min``.

A sample at a *parametric* time ``t`` (a movable sample, a level, or a decision variable such as
a rise-time crossing) is the ladder's product over the binary digits of ``floor(t / h_0)`` times a
Taylor step over the remainder ``t - h_0 floor(t / h_0) < h_0``. The digits are piecewise constant
(derivative 0) and the product is ``expm(M t)`` on either side of a multiple of ``h_0``, so the
sample is smooth in the design and in ``t`` (its ``t``-derivative is the impulse response).

Accuracy: ~1e-13 of the step against :class:`seaopt.loop.step.StepResponse` (tests/test_step.py).
Size: :data:`PER_DOUBLING` = 4 gives 84 samples and 24 rungs for the grid 1 ... 1e5 rad/s (8 per
doubling, 176 samples, made the re-solves of the step goals' test cases 1.1 to 2.2 times slower; the
exchange step puts samples where the 84 miss).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from .responses import LoopSpec
from .step import step_polynomials

__all__ = ["PER_DOUBLING", "HORIZON", "TAYLOR", "doubling_grid", "sx_expm", "StepChain"]

#: grid points per doubling of time
PER_DOUBLING = 4
#: the grid reaches past ``HORIZON / omega_min`` [s with omega in rad/s]
HORIZON = 8.0
#: Taylor degree of the first step's (and the remainders') matrix exponential
TAYLOR = 8


@dataclass(frozen=True)
class DoublingGrid:
    """Sample times ``t_k`` [s] of the symbolic step response.

    Attributes
    ----------
    h0 : float
        First step [s].
    steps : tuple of int
        Ladder rung (step ``2^j h0``) of each step, in order.
    times : numpy.ndarray
        ``t_1 < t_2 < ...`` (``t_0 = 0`` not included).
    rungs : int
        Ladder rungs needed for a parametric time up to ``times[-1]``.
    """

    h0: float
    steps: tuple[int, ...]
    times: np.ndarray
    rungs: int


def doubling_grid(omega_min: float, omega_max: float, per_doubling: int = PER_DOUBLING) -> DoublingGrid:
    """The doubling grid from ``h0 = 1 / (8 omega_max)`` to past ``HORIZON / omega_min``."""
    h0 = 1.0 / (8.0 * omega_max)
    blocks = max(1, math.ceil(math.log2(HORIZON * omega_max / omega_min)))
    steps = [0] * (2 * per_doubling) + [j for j in range(1, blocks) for _ in range(per_doubling)]
    times = np.cumsum([h0 * 2.0**j for j in steps])
    rungs = math.ceil(math.log2(times[-1] / h0 + 1.0)) + 1
    return DoublingGrid(h0, tuple(steps), times, rungs)


def sx_expm(X: ca.SX, degree: int = TAYLOR) -> ca.SX:
    """``sum_{j <= degree} X^j / j!`` (Paterson-Stockmeyer in blocks of four): ``expm(X)`` for small ``X``."""
    n = X.shape[0]
    eye = ca.SX.eye(n)
    powers = [eye, X]
    for _ in range(2, 4):
        powers.append(ca.mtimes(powers[-1], X))
    X4 = ca.mtimes(powers[2], powers[2])
    out: Any = None
    for j in range(degree // 4, -1, -1):
        part = sum((powers[i] / math.factorial(4 * j + i) for i in range(4) if 4 * j + i <= degree),
                   ca.SX.zeros(n, n))
        out = part if out is None else part + ca.mtimes(X4, out)
    return out


def _taylor_apply(X: ca.SX, v: ca.SX, degree: int = TAYLOR) -> ca.SX:
    """``sum_{j <= degree} X^j v / j!`` by Horner's rule on the vector (matrix-vector products only)."""
    acc = v
    for j in range(degree, 0, -1):
        acc = v + ca.mtimes(X, acc) / j
    return acc


class StepChain:
    """The symbolic step response of one map at one load on a :class:`DoublingGrid`.

    Parameters
    ----------
    spec : LoopSpec
        The loop.
    name : {"H_ry", "H_dy"}
        The map.
    Kp, Kd, wc, I_l : casadi.SX
        Symbolic design and load inertia.
    d_l : float
        Load viscous friction (structural).
    grid : DoublingGrid
        The sample times.

    Attributes
    ----------
    y, q : casadi.SX
        ``y(t_k)`` and ``q(t_k) = int_0^{t_k} (y - y_f)`` at ``grid.times`` (column vectors).
    final : casadi.SX
        ``y_f = H(0)``.
    q_inf : casadi.SX
        ``int_0^inf (y - y_f) dt = H'(0)``.
    """

    def __init__(self, spec: LoopSpec, name: str, Kp: Any, Kd: Any, wc: Any, I_l: Any, d_l: float,
                 grid: DoublingGrid) -> None:
        num, den = step_polynomials(spec, name, Kp, Kd, wc, I_l, d_l)
        n = len(den) - 1
        a = [c / den[0] for c in den]
        b = [0.0] * (len(den) - len(num)) + [c / den[0] for c in num]
        scale = [1.0, *a[1:n]]  # state i divided by a_i (a_0 = 1)
        M = ca.SX.zeros(n + 2, n + 2)
        for i in range(n):
            M[i, 0] = -a[i + 1] / scale[i]
            if i + 1 < n:
                M[i, i + 1] = scale[i + 1] / scale[i]
            M[i, n + 1] = (b[i + 1] - b[0] * a[i + 1]) / scale[i]
        self.final = b[n] / a[n]
        self.q_inf = (b[n - 1] * a[n] - b[n] * a[n - 1]) / (a[n] * a[n])
        M[n, 0] = 1.0  # q' = y - y_f (CasADi drops it from every row that does not read q)
        M[n, n + 1] = b[0] - self.final
        self.n, self.M, self.grid, self.direct = n, M, grid, b[0]
        ladder = [sx_expm(M * grid.h0)]
        for _ in range(1, grid.rungs):
            ladder.append(ca.mtimes(ladder[-1], ladder[-1]))
        self.ladder = ladder
        xi = ca.SX.zeros(n + 2)
        xi[n + 1] = 1.0
        states = []
        for j in grid.steps:
            xi = ca.mtimes(ladder[j], xi)
            states.append(xi)
        X = ca.horzcat(*states)
        self.y = (X[0, :] + b[0]).T
        self.q = X[n, :].T

    def at(self, t: Any) -> tuple[ca.SX, ca.SX]:
        """``(y(t), q(t))`` at a parametric time ``t`` [s] in ``[0, grid.times[-1]]`` (an SX parameter)."""
        v = self.state(t)
        return v[0] + self.direct, v[self.n]

    def slope(self, t: Any) -> tuple[ca.SX, ca.SX]:
        """``(y, y')`` at a parametric time ``t > 0`` [s]: the step response and its slope [1/s]."""
        v = self.state(t)
        return v[0] + self.direct, ca.mtimes(self.M[0, :], v)

    def state(self, t: Any) -> ca.SX:
        """The augmented state ``xi(t)`` at a parametric time ``t`` [s] (see the module docstring)."""
        h0 = self.grid.h0
        t = ca.fmin(ca.fmax(t, 0.0), float(self.grid.times[-1]))
        count = ca.floor(t / h0)
        v = ca.SX.zeros(self.n + 2)
        v[self.n + 1] = 1.0
        for j in range(self.grid.rungs):
            bit = ca.fmod(ca.floor(count / 2.0**j), 2.0)
            v = v + bit * (ca.mtimes(self.ladder[j], v) - v)
        return _taylor_apply(self.M * (t - count * h0), v)
