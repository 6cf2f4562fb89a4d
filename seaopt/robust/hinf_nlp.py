"""Route (a) of the H-infinity DOB design: the CasADi/IPOPT epigraph NLP, refined on the exact peaks.

Variables ``(log omega_c, gamma)``; minimise ``gamma`` subject to ``|W_T Q(j w_k)|^2 <= gamma^2`` and
``|W_S (1 - Q)(j w_k)|^2 <= gamma^2`` (or their sum, reading "column") on a log grid ``w_k``, with
:class:`~seaopt.loop.cx.Cx` arithmetic and the :class:`~seaopt.loop.controller.QFilter` polynomials
symbolic in ``omega_c``. The epigraph form is what handles the minimax kink of the "max" reading (the two
branches peak equally at the optimum). The grid then grows by the exact peak frequencies of the solved
design (:func:`seaopt.robust.mixed_sensitivity.stack_peaks`) and the NLP is re-solved, a bounded number of
times, until the sampled ``gamma`` equals the exact peak (:func:`epigraph_route`).

Route (b), python-control's norm, is :mod:`seaopt.robust.hinf_control`; the design that runs and
compares both is :func:`seaopt.robust.hinf.hinf_dob_design`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ..errors import SeaoptError
from ..loop.controller import QFilter
from ..loop.cx import Cx
from ..loop.metrics import MetricGrid
from ..loop.poly import polyval
from ..tuning.status import IPOPT_STATUS
from .mixed_sensitivity import MixedSensitivityWeights, Reading, branch_responses, stack_peaks

__all__ = ["RefinementStep", "branch_function", "epigraph_route"]


def branch_function(filt: QFilter, weights: MixedSensitivityWeights) -> ca.Function:
    """``(omega, log omega_c) -> (|W_T Q|^2, |W_S (1 - Q)|^2)`` as one CasADi function (rad/s)."""
    w, lwc = ca.SX.sym("omega"), ca.SX.sym("log_wc")
    wc = ca.exp(lwc)
    s = Cx(0.0 * w, w)
    den = polyval(filt.den(wc), s)
    q = Cx.lift(polyval(filt.num(wc), s)) / den
    one_minus_q = polyval(filt.complement_num(wc), s) / den
    wt = polyval(weights.wt_num(), s) / polyval(weights.wt_den(), s)
    ws = Cx.lift(polyval(weights.ws_num(), s)) / polyval(weights.ws_den(), s)
    return ca.Function("branches", [w, lwc], [(wt * q).abs2(), (ws * one_minus_q).abs2()])


@dataclass(frozen=True)
class RefinementStep:
    """One IPOPT solve of the epigraph NLP: design [rad/s], sampled and exact peak [-], grid size."""

    wc: float
    gamma: float
    peak: float
    n_grid: int
    iterations: int
    return_status: str


def _solve_epigraph(branches: ca.Function, grid: np.ndarray, reading: Reading, x0: np.ndarray,
                    wc_bounds: tuple[float, float], options: dict[str, Any]) -> tuple[float, float, str, int]:
    """One IPOPT solve on ``grid``: ``(wc, gamma, return_status, iterations)``."""
    lwc, gamma = ca.SX.sym("log_wc"), ca.SX.sym("gamma")
    row = ca.DM(grid).T
    a2, b2 = branches.map(grid.size)(row, lwc)
    g = ca.vertcat(ca.vec(a2), ca.vec(b2)) if reading == "max" else ca.vec(a2 + b2)
    g = g - gamma * gamma
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.tol": 1e-12,
            # IPOPT relaxes every bound by 1e-8 by default, which lets |.|^2 exceed gamma^2 by 1e-8
            "ipopt.bound_relax_factor": 0.0, "ipopt.max_iter": 300, **options}
    solver = ca.nlpsol("hinf_dob", "ipopt", {"x": ca.vertcat(lwc, gamma), "f": gamma, "g": g}, opts)
    sol = solver(x0=x0, lbx=[math.log(wc_bounds[0]), 0.0], ubx=[math.log(wc_bounds[1]), math.inf],
                 lbg=-math.inf, ubg=0.0)
    stats = solver.stats()
    x = np.asarray(sol["x"]).ravel()
    wc = float(np.clip(math.exp(x[0]), *wc_bounds))
    return wc, float(x[1]), str(stats.get("return_status", "unknown")), int(stats.get("iter_count", -1))


def _sampled_peak(wc: float, filt: QFilter, weights: MixedSensitivityWeights, grid: np.ndarray,
                  reading: Reading) -> float:
    a, b = map(np.abs, branch_responses(wc, filt, grid, weights))
    return float(np.max(np.maximum(a, b) if reading == "max" else np.hypot(a, b)))


def _initial_guess(filt: QFilter, weights: MixedSensitivityWeights, grid: np.ndarray, reading: Reading,
                   wc_bounds: tuple[float, float]) -> np.ndarray:
    """Best ``(log wc, gamma)`` of a 61-point scan of the sampled problem (the minimax is quasi-convex)."""
    candidates = np.geomspace(*wc_bounds, 61)
    values = [_sampled_peak(wc, filt, weights, grid, reading) for wc in candidates]
    i = int(np.argmin(values))
    return np.array([math.log(candidates[i]), values[i]])


def _exact_peaks(wc: float, filt: QFilter, weights: MixedSensitivityWeights,
                 reading: Reading) -> tuple[float, list[float]]:
    """Exact stack peak at ``wc`` and the frequencies of the refined local maxima [rad/s]."""
    peaks = stack_peaks(wc, filt, weights, reading, MetricGrid().omega())
    return peaks[0][0], [w for _, w in peaks]


def epigraph_route(filt: QFilter, weights: MixedSensitivityWeights, reading: Reading,
                   wc_bounds: tuple[float, float], grid: np.ndarray, max_refinements: int,
                   refine_rtol: float, options: dict[str, Any]) -> list[RefinementStep]:
    """Solve, add the exact peak frequencies to the grid, re-solve; the history of solves.

    Parameters
    ----------
    filt : QFilter
        Shape of ``Q``.
    weights : MixedSensitivityWeights
        ``W_T`` and ``W_S``.
    reading : {"max", "column"}
        Per-frequency norm of the stack.
    wc_bounds : tuple of float
        Bounds of ``wc`` [rad/s].
    grid : numpy.ndarray
        Initial frequency grid of the constraints [rad/s].
    max_refinements : int
        Largest number of re-solves after the first.
    refine_rtol : float
        Stop once the exact peak exceeds the sampled ``gamma`` by at most this fraction.
    options : dict
        Extra CasADi/IPOPT options.

    Returns
    -------
    list of RefinementStep
        One per solve, the last one the design.

    Raises
    ------
    SeaoptError
        If IPOPT neither solves nor reaches an acceptable point.
    """
    branches = branch_function(filt, weights)
    x0 = _initial_guess(filt, weights, grid, reading, wc_bounds)
    history: list[RefinementStep] = []
    for _ in range(max_refinements + 1):
        wc, gamma, status, nit = _solve_epigraph(branches, grid, reading, x0, wc_bounds, options)
        if IPOPT_STATUS.get(status, "failure") not in ("solved", "inaccurate"):
            raise SeaoptError(f"IPOPT stopped with {status} on the epigraph NLP ({grid.size} points)")
        peak, where = _exact_peaks(wc, filt, weights, reading)
        history.append(RefinementStep(wc, gamma, peak, grid.size, nit, status))
        if peak <= gamma * (1.0 + refine_rtol):
            break
        grid = np.unique(np.concatenate([grid, where]))
        x0 = np.array([math.log(wc), peak])
    return history
