"""The python-control route of the step goals: the block-diagram loop simulated by python-control.

Independent of :mod:`seaopt.loop.step` (polynomials, modal horizon, root finding): the system is
the channel of :func:`seaopt.loop.systems.closed_loop` (``y`` per ``r`` or ``d``), augmented with
``q = int (y - y_f)`` where ``y_f`` is :meth:`ControlScenario.dc` (Richardson extrapolation of the
frequency response), simulated by ``control.forced_response`` (an exact discretisation at its samples)
on a piecewise uniform grid chained through the state:

- horizon ``30 / sigma_min`` over the poles of the interconnection (``e^-30 ~ 1e-13``), the
  explained origin mode of a free load left out (:func:`seaopt.loop.sampled.split_origin`);
- :data:`PER_RADIAN` samples per radian of the fastest mode that has not yet decayed by ``e^-30``.

Between samples ``y`` is the cubic Hermite interpolant of ``y`` and ``dy/dt = C (A x + B)``
(and ``q`` that of ``q`` and ``y - y_f``): extrema are its stationary points, crossings its roots.
Its error is at most ``h^4 max|y''''| / 384``, i.e. ``(1/32)^4 / 384 ~ 3e-9`` of a mode's amplitude
(a time error of that over the slope); the tolerances of the goals (rtol 1e-6, the overshoot's atol
1e-5 %, i.e. 1e-7 of y_f) hold with a factor of ~30 to spare.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..loop.sampled import split_origin

if TYPE_CHECKING:  # python-control loads where it is used
    import control as ct

__all__ = ["PER_RADIAN", "DECAY", "Y_ERROR", "ControlStep"]

#: samples per radian of the fastest mode still present
PER_RADIAN = 32
#: a mode counts as gone after ``DECAY / sigma`` (``e^-30 ~ 1e-13``)
DECAY = 30.0
#: the route's error in ``y`` relative to the largest excursion: 30 times the interpolant's bound
#: (``3e-9``, above), as the goals' rtol of 1e-6 has to spare
Y_ERROR = 1e-7


def _cubic(y0: float, y1: float, d0: float, d1: float, h: float) -> np.ndarray:
    """Coefficients (highest first, in ``tau`` = time from the cell start) of the Hermite cubic."""
    a = (2.0 * (y0 - y1) + h * (d0 + d1)) / h**3
    b = (3.0 * (y1 - y0) - h * (2.0 * d0 + d1)) / h**2
    return np.array([a, b, d0, y0])


def _roots_in(p: np.ndarray, h: float) -> list[float]:
    r = np.roots(p) if np.any(p[:-1] != 0.0) else np.zeros(0)
    return sorted(float(z.real) for z in r if abs(z.imag) <= 1e-12 * max(h, abs(z)) and 0.0 <= z.real <= h)


class ControlStep:
    """The unit-step response of one channel of a python-control system, sampled and interpolated.

    Parameters
    ----------
    sys : control.StateSpace
        The closed loop (:func:`seaopt.loop.systems.closed_loop`).
    out, inp : str
        Output and input labels (``"y"`` and ``"r"`` or ``"d"``).
    final : float
        ``y_f``, the DC value of the channel (from python-control's frequency response).
    origin : int
        Poles at the origin that are explained (:func:`seaopt.loop.sampled.expected_origin_poles`);
        any further one makes the response drift: no metric.
    """

    def __init__(self, sys: ct.StateSpace, out: str, inp: str, final: float, origin: int = 1) -> None:
        import control as ct

        self._knots: tuple[np.ndarray, np.ndarray] | None = None
        i, j = sys.output_labels.index(out), sys.input_labels.index(inp)
        A, B = np.asarray(sys.A, float), np.asarray(sys.B, float)[:, j]
        C, D = np.asarray(sys.C, float)[i], float(np.asarray(sys.D, float)[i, j])
        n = A.shape[0]
        self.final = final
        at_origin, rest = split_origin(np.linalg.eigvals(A))
        # only the explained origin pole (a free load's, cancelled by the DOB) is not a drift
        self.stable = bool(at_origin <= origin and (rest.size == 0 or np.all(rest.real < 0.0)))
        if not self.stable or not rest.size:
            self.t = np.zeros(1)
            return
        sigma, rho = -rest.real, np.abs(rest)
        aug = ct.ss(np.block([[A, np.zeros((n, 1))], [C[None, :], np.zeros((1, 1))]]),
                    np.concatenate([B, [D - final]])[:, None], np.eye(n + 1), np.zeros((n + 1, 1)))
        horizon = DECAY / float(np.min(sigma))
        gone = np.minimum(DECAY / sigma, horizon)
        ends = np.unique(np.concatenate([[0.0, horizon], gone]))
        x = np.zeros(n + 1)
        ts, xs = [np.zeros(1)], [x[None, :]]
        for a, b in zip(ends[:-1], ends[1:], strict=True):
            rate = float(np.max(rho[gone > a]))
            steps = max(1, math.ceil((b - a) * PER_RADIAN * rate))
            T = np.linspace(a, b, steps + 1)
            res = ct.forced_response(aug, T=T, U=np.ones(T.size), X0=x, return_x=True)
            states = np.asarray(res.states).T
            ts.append(T[1:])
            xs.append(states[1:])
            x = states[-1]
        self.t = np.concatenate(ts)
        X = np.concatenate(xs)
        self.y = X[:, :n] @ C + D
        self.dy = (X[:, :n] @ A.T + B) @ C
        self.q = X[:, n]

    def knots(self) -> tuple[np.ndarray, np.ndarray]:
        """Samples and the interpolant's stationary points (times [s], values), in time order.

        Computed once: every step goal of the scenario reads the same knots.
        """
        if self._knots is None:
            self._knots = self._stationary_points()
        return self._knots

    def _stationary_points(self) -> tuple[np.ndarray, np.ndarray]:
        h = np.diff(self.t)
        t, y = list(self.t), list(self.y)
        for k in np.flatnonzero(self.dy[:-1] * self.dy[1:] < 0.0):
            p = _cubic(self.y[k], self.y[k + 1], self.dy[k], self.dy[k + 1], h[k])
            for tau in _roots_in(np.polyder(p), h[k]):
                t.append(self.t[k] + tau)
                y.append(float(np.polyval(p, tau)))
        order = np.argsort(t, kind="stable")
        return np.asarray(t)[order], np.asarray(y)[order]

    def peak(self) -> tuple[float, float]:
        """``(max y, argmax)`` over the samples and the interpolant's extrema."""
        if not self.stable:
            return math.nan, math.nan
        t, y = self.knots()
        i = int(np.argmax(y))
        return float(y[i]), float(t[i])

    def peak_abs(self) -> tuple[float, float]:
        """``(max |y|, argmax)`` over the samples and the interpolant's extrema."""
        if not self.stable:
            return math.nan, math.nan
        t, y = self.knots()
        i = int(np.argmax(np.abs(y)))
        return float(abs(y[i])), float(t[i])

    def first_crossing(self, level: float) -> float:
        """First time ``y`` reaches ``level`` [s] (inf if never)."""
        if not self.stable:
            return math.nan
        t, y = self.knots()
        hit = np.flatnonzero(np.sign(y - level) != np.sign(y[0] - level))
        if not hit.size:
            return math.inf
        a, b = t[hit[0] - 1], t[hit[0]]
        k = int(np.searchsorted(self.t, a, side="right")) - 1
        h = self.t[k + 1] - self.t[k]
        p = _cubic(self.y[k] - level, self.y[k + 1] - level, self.dy[k], self.dy[k + 1], h)
        roots = [self.t[k] + r for r in _roots_in(p, h) if a - 1e-15 * h <= self.t[k] + r <= b + 1e-15 * h]
        return float(roots[0]) if roots else float(b)

    def last_outside(self, centre: float, band: float) -> float:
        """Last time ``|y - centre| >= band`` [s]: 0 if never, inf if it settles outside."""
        if not self.stable:
            return math.nan
        if abs(self.final - centre) >= band:
            return math.inf
        t, y = self.knots()
        out = np.flatnonzero(np.abs(y - centre) >= band)
        if not out.size:
            return 0.0
        j = int(out[-1])
        level = centre + math.copysign(band, y[j] - centre)
        k = min(int(np.searchsorted(self.t, t[j], side="right")) - 1, self.t.size - 2)
        h = self.t[k + 1] - self.t[k]
        p = _cubic(self.y[k] - level, self.y[k + 1] - level, self.dy[k], self.dy[k + 1], h)
        roots = [self.t[k] + r for r in _roots_in(p, h) if self.t[k] + r >= t[j] - 1e-15 * h]
        return float(roots[0]) if roots else float(t[j])

    def iae(self) -> float:
        """``int |y - y_f| dt`` [s per unit step]: the sum over sign intervals of ``y - y_f`` of ``|dq|``."""
        if not self.stable:
            return math.nan
        e, h = self.y - self.final, np.diff(self.t)
        qs = [0.0]
        for k in np.flatnonzero(e[:-1] * e[1:] <= 0.0):
            p = _cubic(e[k], e[k + 1], self.dy[k], self.dy[k + 1], h[k])
            pq = _cubic(self.q[k], self.q[k + 1], e[k], e[k + 1], h[k])
            qs += [float(np.polyval(pq, tau)) for tau in _roots_in(p, h[k])]
        qs.append(float(self.q[-1]))
        return float(np.sum(np.abs(np.diff(qs))))
