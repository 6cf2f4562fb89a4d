"""D-K iteration (mu-synthesis) for complex full-block uncertainty.

The iteration (report section 2.3; Zhou, Doyle and Glover, 1996, ch. 11) alternates

- *K step*: full-order H-infinity synthesis on the D-scaled plant ``diag(D, I) P diag(D^-1, I)``,
  by SLICOT SB10AD (slycot) at trial gammas of a bisection. A trial counts only if its closed loop is
  stable and its norm, verified on a dense grid, is at most the trial gamma: python-control's
  ``hinfsyn`` scans gamma itself from 1e100 and was measured unreliable on these plants
  (:mod:`seaopt.robust.hinf_synthesis`), and on the Skogestad-Postlethwaite example it took 15 s per call.
- *D step*: mu of the unscaled closed loop ``N = F_l(P, K)`` on a frequency grid by
  :func:`seaopt.robust.mu.mu_bounds` (upper and lower bound and the optimal scalings ``d_i(omega)``, the last
  block's fixed to 1); each ``d_i`` is fitted by a stable, minimum-phase rational function of the chosen
  order (:func:`seaopt.robust.dk_scaling.fit_scaling`, log-magnitude least squares; stability and
  minimum phase hold by construction and are re-checked).

It stops when the mu peak improves by less than ``tol`` (relative) or after ``max_iter`` K steps, and
returns the controller of the lowest mu peak; an optional ``progress`` callback receives a line as each
iteration starts and one with its gamma, mu peak and time as it ends (the result is data only).
Frequencies are normalised by ``omega_scale`` during the iteration (conditioning of SB10AD); every
result is in physical frequency.

The SEA's generalised plant and its D-K problem are in :mod:`seaopt.robust.dk_plant`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import control as ct
import numpy as np

from ..errors import SeaoptError, ValidationError
from ..loop.systems import state_space_response
from .dk_scaling import fit_scaling, scaled_plant
from .hinf_synthesis import synthesise
from .mu import MuBound, mu_bounds
from .norms import rescale, verified_norm

__all__ = ["KStep", "DKIterate", "DKResult", "dk_iteration", "hinf_bisection"]


# ------------------------------------------------------------------ K step: verified bisection
@dataclass(frozen=True, eq=False)
class KStep:
    """Outcome of :func:`hinf_bisection`: verified norm, controller, closed loop, SB10AD calls, route."""

    gamma: float
    controller: ct.StateSpace
    closed_loop: ct.StateSpace
    calls: int
    route: str


def hinf_bisection(P: ct.StateSpace, nmeas: int, ncon: int, *, rtol: float = 1e-3, gamma_start: float = 1.0,
                   gamma_max: float = 1e6) -> KStep:
    """Smallest verified H-infinity level of ``F_l(P, K)`` over the controllers SB10AD returns.

    A trial gamma is achieved when SB10AD (``job=4``) returns a controller whose closed loop is stable with
    a grid-verified norm at most ``gamma (1 + rtol)``; bisection in ``log gamma`` to relative width ``rtol``.
    On the SEA plants SB10AD declared levels "not admissible" whose central controllers it returns at a
    higher level verify far below them (cover plant, first K step: every level below about 100 refused,
    while the controller returned at 146 verifies at 2.92 and SLICOT's own bisection reaches 1.969; the
    Riccati condition estimates were 1e-10). When the bisection ends more than 1 %
    above the best verified norm, SLICOT's own bisection from 1e100 is run as well (``job=1``: it tests
    closed-loop stability, not the admissibility that fails; about 10 s here; ``job=3``, what
    ``control.hinfsyn`` runs, adds a scan that ran for over 15 minutes on a D-scaled SEA plant); the
    smaller verified norm is kept and ``route`` says which.

    Raises
    ------
    SeaoptError
        If no route gives a stabilising controller with a norm below ``gamma_max``.
    """
    found: list[tuple[float, ct.StateSpace, ct.StateSpace]] = []

    def accept(gamma: float, job: int = 4) -> bool:
        got = synthesise(P, nmeas, ncon, gamma, job=job)
        if got is None:
            return False
        norm = verified_norm(got[1])
        if math.isfinite(norm):
            found.append((norm, *got))
        return norm <= gamma * (1.0 + rtol)

    hi, calls = gamma_start, 1
    ok = accept(hi)
    while not ok and hi <= gamma_max:
        hi *= 4.0
        ok, calls = accept(hi), calls + 1
    lo = 0.0
    while ok and (lo == 0.0 or hi / lo - 1.0 > rtol) and hi > 1e-9:
        mid = math.sqrt(lo * hi) if lo > 0.0 else hi / 4.0
        got, calls = accept(mid), calls + 1
        lo, hi = (lo, mid) if got else (mid, hi)
    route = "sb10ad bisection"
    if not found or (ok and hi > 1.01 * min(f[0] for f in found)) or not ok:
        n_before = len(found)
        accept(1e100, job=1)
        calls += 1
        route = "sb10ad job=1" if len(found) > n_before and found[-1][0] <= min(f[0] for f in found) \
            else route
    if not found or min(f[0] for f in found) > gamma_max:
        raise SeaoptError(f"no stabilising controller verifies an H-infinity norm below {gamma_max:g}")
    norm, K, cl = min(found, key=lambda f: f[0])
    return KStep(norm, K, cl, calls, route)


# ------------------------------------------------------------------ the iteration
@dataclass(frozen=True)
class DKIterate:
    """One D-K iteration.

    Attributes
    ----------
    iteration : int
        0 for the unscaled start (``D = I``).
    gamma : float
        Verified H-infinity norm of the scaled closed loop [-].
    mu_peak, mu_lower_peak : float
        Largest mu upper and lower bound of the unscaled closed loop on the grid [-].
    omega_peak : float
        Frequency of the upper-bound peak [rad/s].
    fit_order : int
        Order of each fitted D-scale used by this K step (0 at iteration 0).
    controller_order : int
        States of the controller.
    bisection_steps : int
        SB10AD calls.
    route : str
        K-step route (:func:`hinf_bisection`).
    elapsed_s : float
        Wall time of the iteration [s].
    """

    iteration: int
    gamma: float
    mu_peak: float
    mu_lower_peak: float
    omega_peak: float
    fit_order: int
    controller_order: int
    bisection_steps: int
    route: str
    elapsed_s: float


_COLUMNS = ("iteration", "gamma", "mu_peak", "mu_lower_peak", "omega_peak", "fit_order", "controller_order",
            "bisection_steps", "route", "elapsed_s")


@dataclass(frozen=True, kw_only=True, eq=False)
class DKResult:
    """Outcome of :func:`dk_iteration` (physical frequency throughout).

    Data only: its per-iteration table as text is :func:`seaopt.report.dk.dk_result_markdown`.

    Attributes
    ----------
    controller : control.StateSpace
        Controller of the lowest mu peak (inputs: the measurements, outputs: the controls).
    closed_loop : control.StateSpace
        ``F_l(P, controller)``.
    iterations : tuple of DKIterate
        Per-iteration record.
    best : int
        Index of the returned controller in ``iterations``.
    omega : numpy.ndarray
        Frequency grid of the D step [rad/s].
    mu : tuple of MuBound
        mu bounds of each iteration's closed loop on ``omega``.
    stop_reason : str
        Why the iteration stopped.
    reduced_controller : control.StateSpace or None
        Balanced truncation of ``controller`` (when requested), with ``reduced_mu`` its mu bounds.
    """

    controller: ct.StateSpace
    closed_loop: ct.StateSpace
    iterations: tuple[DKIterate, ...]
    best: int
    omega: np.ndarray
    mu: tuple[MuBound, ...]
    stop_reason: str
    reduced_controller: ct.StateSpace | None = None
    reduced_mu: MuBound | None = None

    @property
    def mu_peak(self) -> float:
        """Upper-bound mu peak of the returned controller [-]."""
        return self.iterations[self.best].mu_peak

    def table(self) -> list[dict[str, float]]:
        """One row per iteration (the fields of :class:`DKIterate`)."""
        return [{c: getattr(it, c) for c in _COLUMNS} for it in self.iterations]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary."""
        return {"iterations": self.table(), "best": self.best, "mu_peak": self.mu_peak,
                "stop_reason": self.stop_reason, "controller_order": self.controller.nstates,
                "reduced_order": None if self.reduced_controller is None else self.reduced_controller.nstates,
                "reduced_mu_peak": None if self.reduced_mu is None else self.reduced_mu.peak}


def _mu(cl: ct.StateSpace, omega: np.ndarray, blocks: Sequence[tuple[int, int]]) -> MuBound:
    return mu_bounds(state_space_response(cl, 1j * omega), blocks)


def _check_args(P: ct.StateSpace, blocks: Sequence[tuple[int, int]], nmeas: int, ncon: int,
                omega: np.ndarray, fit_order: int, max_iter: int, tol: float) -> None:
    n_z, n_w = sum(c for _, c in blocks), sum(r for r, _ in blocks)
    if (P.noutputs, P.ninputs) != (n_z + nmeas, n_w + ncon):
        raise ValidationError(f"`P` must have {n_z + nmeas} outputs and {n_w + ncon} inputs for blocks "
                              f"{list(blocks)}, nmeas = {nmeas}, ncon = {ncon}; got "
                              f"{P.noutputs} x {P.ninputs}")
    if omega.ndim != 1 or omega.size < 2 or np.any(omega <= 0.0) or np.any(np.diff(omega) <= 0.0):
        raise ValidationError("`omega` must be an increasing grid of positive frequencies (rad/s)")
    if isinstance(max_iter, bool) or not isinstance(max_iter, int) or not 1 <= max_iter <= 50:
        raise ValidationError(f"`max_iter` must be an integer in [1, 50], got {max_iter!r}")
    if not (isinstance(tol, (int, float)) and 0.0 <= tol < 1.0):
        raise ValidationError(f"`tol` must be in [0, 1), got {tol!r}")
    if isinstance(fit_order, bool) or not isinstance(fit_order, int) or not 0 <= fit_order <= 12:
        raise ValidationError(f"`fit_order` must be an integer in [0, 12], got {fit_order!r}")


def dk_iteration(
    P: ct.StateSpace, blocks: Sequence[tuple[int, int]], nmeas: int, ncon: int, omega: np.ndarray, *,
    fit_order: int = 4, max_iter: int = 5, tol: float = 5e-3, omega_scale: float = 1.0,
    gamma_rtol: float = 1e-3, reduce_to: int | None = None, progress: Callable[[str], None] | None = None,
) -> DKResult:
    """mu-synthesis by D-K iteration (module docstring).

    Parameters
    ----------
    P : control.StateSpace
        Generalised plant: outputs ``[z_1, ..., z_F, y]``, inputs ``[w_1, ..., w_F, u]``, the measurements
        ``y`` (``nmeas``) and controls ``u`` (``ncon``) last.
    blocks : sequence of (int, int)
        ``(rows, cols)`` of each complex full block, the performance block last (:mod:`seaopt.robust.mu`).
    nmeas, ncon : int
        Number of measurements and controls.
    omega : numpy.ndarray
        D-step grid [rad/s].
    fit_order : int
        Order of each fitted D-scale (0 ... 12).
    max_iter : int
        Largest number of K steps (the unscaled start included).
    tol : float
        Stop when the mu peak improves by less than this fraction.
    omega_scale : float
        Frequency unit of the synthesis [rad/s] (conditioning only).
    gamma_rtol : float
        Relative width of the gamma bisection.
    reduce_to : int, optional
        Also return a balanced truncation of the controller to this order.
    progress : callable, optional
        Receives one line of text as each iteration starts (``"D-K iteration 2/5: K step (SB10AD)
        and D step ..."``) and one as it ends (``"D-K iteration 2/5: gamma 1.627, mu peak 1.627,
        11.3 s"``), then the stop reason; ``None``: silent.

    Returns
    -------
    DKResult

    Raises
    ------
    ValidationError
        On inconsistent sizes or bad options.
    SeaoptError
        If slycot is missing or no stabilising controller is found.
    """
    omega = np.asarray(omega, dtype=float)
    _check_args(P, blocks, nmeas, ncon, omega, fit_order, max_iter, tol)
    Pn = rescale(P, 1.0 / omega_scale)
    w = omega / omega_scale
    iterations: list[DKIterate] = []
    mus: list[MuBound] = []
    controllers: list[ct.StateSpace] = []
    Ps, gamma0, stop = Pn, 1.0, f"reached max_iter = {max_iter}"
    for k in range(max_iter):
        start = time.perf_counter()
        if progress is not None:
            progress(f"D-K iteration {k + 1}/{max_iter}: K step (SB10AD) and D step ...")
        kstep = hinf_bisection(Ps, nmeas, ncon, rtol=gamma_rtol, gamma_start=gamma0)
        K = kstep.controller
        bound = _mu(Pn.lft(K, ncon, nmeas), w, blocks)
        i = int(np.argmax(bound.upper))
        iterations.append(DKIterate(k, kstep.gamma, bound.peak, bound.lower_peak, float(omega[i]),
                                    0 if k == 0 else fit_order, K.nstates, kstep.calls, kstep.route,
                                    time.perf_counter() - start))
        mus.append(bound)
        controllers.append(K)
        if progress is not None:
            progress(f"D-K iteration {k + 1}/{max_iter}: gamma {kstep.gamma:.4g}, mu peak {bound.peak:.4g}, "
                     f"{iterations[-1].elapsed_s:.1f} s")
        if k and bound.peak > (1.0 - tol) * min(it.mu_peak for it in iterations[:-1]):
            stop = f"mu peak improved by less than tol = {tol:g}"
            break
        weight = bound.upper / bound.peak  # fit the scalings best where mu matters
        fits = [fit_scaling(w, bound.d[:, j], fit_order, weight) for j in range(len(blocks) - 1)]
        Ps, gamma0 = scaled_plant(Pn, fits, blocks, nmeas, ncon), bound.peak
    best = int(np.argmin([it.mu_peak for it in iterations]))
    if progress is not None:
        progress(f"D-K stopped: {stop}; kept the controller of mu peak {iterations[best].mu_peak:.4g}")
    K = rescale(controllers[best], omega_scale)
    reduced, reduced_mu = None, None
    if reduce_to is not None and reduce_to < K.nstates:
        reduced = ct.balred(K, reduce_to)
        reduced_mu = _mu(P.lft(reduced, ncon, nmeas), omega, blocks)
    return DKResult(controller=K, closed_loop=P.lft(K, ncon, nmeas), iterations=tuple(iterations), best=best,
                    omega=omega, mu=tuple(mus), stop_reason=stop, reduced_controller=reduced,
                    reduced_mu=reduced_mu)
