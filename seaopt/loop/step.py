"""Exact unit-step responses of the closed-loop maps ``H_ry`` and ``H_dy`` (numpy/scipy).

Route, for one design at one load:

1. *Polynomials* (:func:`step_polynomials`): ``H_ry = (lambda + K_p) N_p D_q N_n / chi`` and
   ``H_dy = (1 - Q)_num N_p N_n / chi`` with ``chi`` the characteristic polynomial of
   :func:`seaopt.loop.characteristic.characteristic_polynomial`. Exact common factors are cancelled
   structurally: ``N_n`` when the plant's torque numerator is the model's (the lumped loop), and one
   ``s`` for a free load with a DOB (the origin mode). Written with ``+`` and ``*`` only, so the same
   function serves floats, numpy arrays of designs and CasADi symbols.
2. *Realisation* (:func:`realise`): observable canonical form scaled by the coefficient ratios (every
   entry of ``A`` the size of a pole), then balanced by an exact power-of-two diagonal scaling.
3. *Horizon*: with the modes ``y(t) - y_f = sum_i r_i e^{lambda_i t}``, every later ``|y - y_f|``
   is below ``R(T) = sum_i |r_i| e^{Re lambda_i T}`` and every later integral of ``|y - y_f|``
   below ``R(T) / min |Re lambda_i|``; ``T`` makes both at most :data:`TAIL`.
4. *Grid*: piecewise uniform, :data:`PER_RADIAN` points per radian of the fastest mode whose
   amplitude still exceeds :data:`ACTIVE` (so 50 per period of every mode that matters).
5. *Exact discretisation*: ``xi = [x; q; u]`` with ``q = int_0^t (y - y_f)`` and ``u = 1``,
   ``xi_{k+1} = expm(M h) xi_k`` (the augmented matrix exponential: no ``A^{-1}``, no quadrature).
6. *Extrema*: every sign change of the impulse response ``dy/dt = C (A x + B)`` on the grid is
   root-found (Brent's method on the modal sum, the value then from the exact state); between the
   grid points and these extrema (the *knots*) ``y`` is monotone, so every level crossing is
   bracketed by a sign change on the knots and root-found, then polished by Newton steps on the
   exact state.

Accuracy: rounding (``expm`` and the recursion, ~1e-13), Brent/Newton to ~1e-15 relative in time,
:data:`TAIL` beyond the horizon. Grid caveat: two extrema within one grid step (1/8 rad of the fastest
mode still above :data:`ACTIVE`) leave no sign change: only a near-stationary inflection does that,
and it moves a value by far less than the step's variation. The python-control cross-check
(:mod:`seaopt.goals.step_control`) covers it independently.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .controller import Design
from .model import Load
from .poly import Coeffs, polyadd, polymul, polyscale, real_coeffs, strip_leading
from .responses import LoopSpec

__all__ = ["STEP_MAPS", "TAIL", "ACTIVE", "PER_RADIAN", "step_polynomials", "realise", "StepResponse",
           "step_response"]

#: the maps with a step metric: reference -> torque, input disturbance -> torque
STEP_MAPS = ("H_ry", "H_dy")
#: bound on ``|y - y_f|`` and on the integral of ``|y - y_f|`` beyond the horizon [per unit step]
TAIL = 1e-12
#: a mode is resolved by the grid while its amplitude in ``y`` exceeds this [per unit step]
ACTIVE = 1e-12
#: grid points per radian of the fastest active mode
PER_RADIAN = 8
#: most grid points of one response (a mode with damping below ~1e-4 would need more)
MAX_POINTS = 400_000
#: modal evaluation is trusted for locating roots while cond(V) stays below this
MODAL_COND = 1e8


def step_polynomials(spec: LoopSpec, name: str, Kp: Any, Kd: Any, wc: Any, I_l: Any,
                     d_l: float = 0.0) -> tuple[Coeffs, Coeffs]:
    """Numerator and denominator of ``H_ry`` or ``H_dy`` with the exact common factors cancelled.

    Parameters
    ----------
    spec : LoopSpec
        The loop (``spec.delay`` is ignored: the maps are those of the delay-free loop).
    name : {"H_ry", "H_dy"}
        The map.
    Kp, Kd, wc, I_l : float, numpy.ndarray or casadi.SX
        Design [-, s, rad/s] and load inertia [kg m^2]; arrays broadcast (one design per entry).
    d_l : float
        Load viscous friction [N m s/rad]; structural (0 cancels the origin mode).

    Returns
    -------
    num, den : list
        Coefficients, highest power first.
    """
    if name not in STEP_MAPS:
        raise ValueError(f"no step response for map {name!r}; choose one of {', '.join(STEP_MAPS)}")
    act, nom, filt = spec.actuator, spec.nominal, spec.filt
    # a plant variant's polynomials keep the nominal's length: a leading 0 * s^k would become a
    # leading zero of the closed loop's denominator (a division by 0 in the realisations)
    tn, dn = strip_leading(nom.torque_num), strip_leading(nom.den)
    nq, dq, sq = filt.num(wc), filt.den(wc), filt.complement_num(wc)
    cancel = d_l == 0.0 and filt.active  # 1 - Q and the free load's plant both vanish like s
    lin = [I_l, d_l]
    lin_c, sq_c = ([I_l], sq[:-1]) if cancel else (lin, sq)
    dp = polyadd(polymul(strip_leading(act.den), lin), polyscale(strip_leading(act.velocity_num), -1.0))
    inner = polyadd(polymul(nq, dn), polymul([Kd, Kp], dq, tn))
    gain = [spec.lam + Kp]
    if tuple(act.torque_num) == tuple(nom.torque_num):  # N_p = N_n (I_l s + d_l): N_n cancels
        den = polyadd(polymul(sq_c, dp), polymul(lin_c, inner))
        num = polymul(gain, lin_c, dq, tn) if name == "H_ry" else polymul(sq_c, lin, tn)
    else:
        ta = strip_leading(act.torque_num)
        den = polyadd(polymul(sq_c, dp, tn), polymul(ta, lin_c, inner))
        num = polymul(gain, ta, lin_c, dq, tn) if name == "H_ry" else polymul(sq_c, ta, lin, tn)
    return num, den


def _trim(num: Sequence[float], den: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    b, d = real_coeffs(num), real_coeffs(den)  # leading exact zeros dropped
    if b.size > d.size:
        raise ValueError("improper map")
    return np.concatenate([np.zeros(d.size - b.size), b]) / d[0], d / d[0]


def realise(num: Sequence[float], den: Sequence[float]) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """``(A, B, C, D)`` of ``num / den``: observable form scaled by the coefficient ratios, balanced.

    The states of the observable form are divided by ``1, a_1, ..., a_{n-1}`` (the monic
    denominator's coefficients): the first column becomes ``-a_i / a_{i-1}`` and the
    superdiagonal ``a_i / a_{i-1}``, each of the size of one pole when the poles are spread.
    A non-positive coefficient (the loop is then unstable) leaves that state unscaled.
    """
    from scipy.linalg import matrix_balance

    b, a = _trim(num, den)
    n = a.size - 1
    A = np.zeros((n, n))
    A[:, 0] = -a[1:]
    A[np.arange(n - 1), np.arange(1, n)] = 1.0
    B = b[1:] - b[0] * a[1:]
    C = np.zeros(n)
    C[0] = 1.0
    t = np.concatenate([[1.0], np.where(a[1:-1] > 0.0, a[1:-1], 1.0)])  # x = diag(t) z
    A, B, C = A * t[None, :] / t[:, None], B / t, C * t
    _, (scale, _) = matrix_balance(A, permute=False, separate=True)
    return A * scale[None, :] / scale[:, None], B / scale, C * scale, float(b[0])


_TAYLOR = [1.0 / math.factorial(j) for j in range(13)]


def expm(X: np.ndarray) -> np.ndarray:
    """Matrix exponential: degree-12 Taylor (Paterson-Stockmeyer) after scaling to norm 1/4, squared back.

    Truncation 0.25^13 / 13! ~ 1e-15 relative; five products per evaluation. Small numpy products
    avoid LAPACK's thread start-up, which made ``scipy.linalg.expm`` vary from 0.05 to 10 ms per
    9 x 9 call on a loaded machine.
    """
    norm = float(np.max(np.sum(np.abs(X), axis=0)))
    s = max(0, math.ceil(math.log2(norm / 0.25))) if norm > 0.25 else 0
    Y = X * 2.0**-s
    eye = np.eye(X.shape[0])
    Y2 = Y @ Y
    Y3, Y4 = Y2 @ Y, Y2 @ Y2
    f = _TAYLOR

    def part(j: int) -> np.ndarray:
        return f[4 * j] * eye + f[4 * j + 1] * Y + f[4 * j + 2] * Y2 + f[4 * j + 3] * Y3

    E = part(0) + Y4 @ (part(1) + Y4 @ (part(2) + f[12] * Y4))
    for _ in range(s):
        E = E @ E
    return E


def _propagate(phi: np.ndarray, xi: np.ndarray, steps: int, block: int = 32) -> np.ndarray:
    """``[phi xi, phi^2 xi, ..., phi^steps xi]`` in blocks of ``block`` powers (rows)."""
    powers = [phi]
    for _ in range(min(block, steps) - 1):
        powers.append(phi @ powers[-1])
    P = np.stack(powers)
    out = np.empty((steps, xi.size))
    for at in range(0, steps, P.shape[0]):
        m = min(P.shape[0], steps - at)
        out[at:at + m] = P[:m] @ xi
        xi = out[at + m - 1]
    return out


class StepResponse:
    """The exact unit-step response of ``num / den`` (see the module docstring).

    Attributes
    ----------
    final : float
        ``y(inf) = num(0) / den(0)`` (nan when unstable).
    stable : bool
        Every pole has ``Re < 0`` and the grid resolves them (damping above ~1e-4); otherwise every
        metric is nan.
    poles : numpy.ndarray
        Poles [rad/s].
    horizon : float
        ``T`` [s]: beyond it ``|y - y_f|`` and the integral of ``|y - y_f|`` are below :data:`TAIL`.
    t, y : numpy.ndarray
        The knots [s] (grid points and extrema, increasing) and ``y`` there; ``y`` is monotone
        between consecutive knots.
    """

    def __init__(self, num: Sequence[float], den: Sequence[float]) -> None:
        A, B, C, D = realise(num, den)
        self.A, self.B, self.C, self.D = A, B, C, D
        n = A.shape[0]
        self.poles, V = np.linalg.eig(A)
        self.stable = bool(n == 0 or np.all(self.poles.real < 0.0))
        ratio = float(np.asarray(num, float)[-1] / np.asarray(den, float)[-1])
        self.final = ratio if self.stable else math.nan
        if not self.stable or n == 0:
            self.horizon, self.t, self.y = math.nan, np.zeros(1), np.array([D if n == 0 else math.nan])
            return
        x_inf = -np.linalg.solve(A, B)
        self.modal_ok = bool(np.linalg.cond(V) < MODAL_COND)
        self.r = -(C @ V) * np.linalg.solve(V, x_inf.astype(complex))
        sigma, rho, amp = -self.poles.real, np.abs(self.poles), np.abs(self.r)
        with np.errstate(divide="ignore"):
            reach = np.log(n * amp / (TAIL * np.minimum(1.0, sigma))) / sigma
            active = np.log(amp / ACTIVE) / sigma
        self.horizon = float(max(np.max(reach, initial=0.0), 1.0 / np.max(rho)))
        self.q_inf = float(-C @ np.linalg.solve(A, np.linalg.solve(A, B)))  # int_0^inf (y - y_f)
        M = np.zeros((n + 2, n + 2))
        M[:n, :n], M[:n, n + 1], M[n, :n], M[n, n + 1] = A, B, C, D - self.final
        self.M = M
        try:
            self._grid(np.clip(active, 0.0, self.horizon), rho, sigma)
        except OverflowError:  # too lightly damped to resolve: no metric
            self.stable, self.final = False, math.nan
            return
        self._knots()

    # ------------------------------------------------------------------ grid and knots
    def _grid(self, active: np.ndarray, rho: np.ndarray, sigma: np.ndarray) -> None:
        ends = np.unique(np.concatenate([[0.0, self.horizon], active[active > 0.0]]))
        times, states = [np.zeros(1)], [np.eye(self.M.shape[0])[-1][None, :]]
        xi = states[0][0]
        for a, b in zip(ends[:-1], ends[1:], strict=True):
            on = active > a
            rate = float(np.max(rho[on])) if np.any(on) else float(np.min(sigma))
            steps = max(1, math.ceil((b - a) * PER_RADIAN * rate))
            if sum(s.shape[0] for s in states) + steps > MAX_POINTS:
                raise OverflowError(f"more than {MAX_POINTS} grid points")
            seg = _propagate(expm(self.M * ((b - a) / steps)), xi, steps)
            xi = seg[-1]
            times.append(a + (b - a) * np.arange(1, steps + 1) / steps)
            states.append(seg)
        self.grid_t = np.concatenate(times)
        self.grid_xi = np.concatenate(states)
        n = self.A.shape[0]
        x = self.grid_xi[:, :n]
        self.grid_y = x @ self.C + self.D
        self.grid_g = (x @ self.A.T + self.B) @ self.C

    def _knots(self) -> None:
        g = self.grid_g
        cells = np.flatnonzero(g[:-1] * g[1:] < 0.0)
        ext = [self._root(lambda tt: self._modal(tt, 1), lambda tt: self.at(tt)[1], int(i)) for i in cells]
        ty = [(tt, self.at(tt)[0]) for tt in ext]
        t = np.concatenate([self.grid_t, [p[0] for p in ty]])
        y = np.concatenate([self.grid_y, [p[1] for p in ty]])
        order = np.argsort(t, kind="stable")
        self.t, self.y = t[order], y[order]

    # ------------------------------------------------------------------ evaluation
    def _modal(self, t: float, derivative: int = 0) -> float:
        """``y - y_f`` (``derivative = 1``: ``dy/dt``) from the modal sum (used to locate roots only)."""
        z = self.r * self.poles**derivative * np.exp(self.poles * t)
        return float(np.sum(z).real)

    def at(self, t: float) -> tuple[float, float, float]:
        """``(y, dy/dt, q)`` at ``t`` [s] from the nearest grid state below (``expm`` of the rest).

        ``q = int_0^t (y - y_f)``; beyond the horizon the last grid state is propagated.
        """
        k = int(np.searchsorted(self.grid_t, t, side="right")) - 1
        k = min(max(k, 0), self.grid_t.size - 1)
        dt = t - self.grid_t[k]
        xi = self.grid_xi[k] if dt == 0.0 else expm(self.M * dt) @ self.grid_xi[k]
        n = self.A.shape[0]
        x = xi[:n]
        return float(self.C @ x + self.D), float(self.C @ (self.A @ x + self.B)), float(xi[n])

    def _root(self, modal: Callable[[float], float], exact: Callable[[float], float], i: int,
              lo: float | None = None, hi: float | None = None) -> float:
        """A root of ``exact`` in ``[lo, hi]`` (default: grid cell ``i``) with a sign change there."""
        from scipy.optimize import brentq

        a = self.grid_t[i] if lo is None else lo
        b = self.grid_t[i + 1] if hi is None else hi
        fa, fb = exact(a), exact(b)
        if fa == 0.0 or fb == 0.0:
            return a if fa == 0.0 else b
        if (fa > 0.0) == (fb > 0.0):
            # the bracket came from other values (the knots) that rounded differently: the crossing
            # is within rounding of an end, as in seaopt.loop.refine.crossings
            return a if abs(fa) <= abs(fb) else b
        if self.modal_ok:
            ma, mb = modal(a), modal(b)
            if ma * fa > 0.0 and mb * fb > 0.0:
                return brentq(modal, a, b, xtol=1e-15 * max(b, 1e-300), rtol=4 * np.finfo(float).eps)
        return brentq(exact, a, b, xtol=1e-15 * max(b, 1e-300), rtol=4 * np.finfo(float).eps)

    def _level_root(self, level: float, j: int) -> float:
        """The time in knots ``[j, j + 1]`` where ``y = level`` (``y`` monotone there), Newton-polished."""
        a, b = float(self.t[j]), float(self.t[j + 1])
        if self.y[j] == level:
            return a
        t = self._root(lambda tt: self._modal(tt) + self.final - level,
                       lambda tt: self.at(tt)[0] - level, 0, a, b)
        for _ in range(2):  # Newton on the exact state: quadratic from the modal root
            y, dy, _ = self.at(t)
            if dy == 0.0 or y == level:
                break
            t = min(max(t - (y - level) / dy, a), b)
        return t

    # ------------------------------------------------------------------ metrics
    def peak(self) -> tuple[float, float]:
        """``(max_t y, argmax)`` over ``t >= 0`` (beyond the horizon ``y <= y_f + TAIL``)."""
        if not self.stable:
            return math.nan, math.nan
        i = int(np.argmax(self.y))
        return float(self.y[i]), float(self.t[i])

    def peak_abs(self) -> tuple[float, float]:
        """``(max_t |y|, argmax)`` over ``t >= 0``."""
        if not self.stable:
            return math.nan, math.nan
        i = int(np.argmax(np.abs(self.y)))
        return float(abs(self.y[i])), float(self.t[i])

    def first_crossing(self, level: float) -> float:
        """First ``t`` where ``y`` reaches ``level`` from ``y(0)`` [s] (inf if never)."""
        if not self.stable:
            return math.nan
        f = self.y - level
        if f[0] == 0.0:
            return 0.0
        hit = np.flatnonzero(np.sign(f[1:]) != np.sign(f[0]))
        return self._level_root(level, int(hit[0])) if hit.size else math.inf

    def last_outside(self, centre: float, band: float) -> float:
        """Last ``t`` with ``|y - centre| >= band`` [s]: 0 if never, inf if ``y`` settles outside."""
        if not self.stable:
            return math.nan
        if abs(self.final - centre) >= band - TAIL:
            return math.inf
        out = np.flatnonzero(np.abs(self.y - centre) >= band)
        if not out.size:
            return 0.0
        j = int(out[-1])
        return self._level_root(centre + math.copysign(band, self.y[j] - centre), j)

    def crossings(self, level: float) -> list[float]:
        """Every ``t`` [s] where ``y - level`` changes sign or touches 0 at a knot, increasing."""
        if not self.stable:
            return []
        f = self.y - level
        cut = np.flatnonzero(f[:-1] * f[1:] < 0.0)
        touch = [float(self.t[j]) for j in np.flatnonzero(f[1:-1] == 0.0) + 1]
        return sorted([self._level_root(level, int(j)) for j in cut] + touch)

    def iae(self) -> float:
        """``int_0^inf |y - y_f| dt`` [s per unit step], exact over the sign intervals of ``y - y_f``."""
        if not self.stable:
            return math.nan
        q = [0.0, *(self.at(z)[2] for z in self.crossings(self.final)),
             float(self.grid_xi[-1, self.A.shape[0]]), self.q_inf]
        return float(np.sum(np.abs(np.diff(q))))


@functools.lru_cache(maxsize=256)
def step_response(spec: LoopSpec, name: str, design: Design, load: Load) -> StepResponse:
    """The exact unit-step response of ``name`` (``"H_ry"`` or ``"H_dy"``) for one design and load.

    Cached: every step goal of a scenario reads the same response.
    """
    num, den = step_polynomials(spec, name, design.Kp, design.Kd, design.wc, load.I_l, load.d_l)
    return StepResponse(num, den)
