"""Gridded initial guess: the report's Algorithm 1, vectorised.

The objective and every requirement are evaluated on an ``N1 x N2`` grid of
``(K_p, w_c)`` (bounds included; ``w_c = 0`` is replaced by ``1e-3`` times its
upper bound, since ``Q = 0`` is no DOB at all). All designs of the grid are
evaluated in one numpy call per map and load (:func:`seaopt.responses.batch_response`);
crossings are interpolated between samples of a log grid, which is accurate
enough to *rank* designs, and stability comes from the exact poles. Infeasible
points are discarded and the best feasible one is the start; if none is
feasible, the least-violating point is returned and flagged.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .controller import Design
from .metrics import stability
from .problem import TuningProblem
from .responses import batch_response, dc_value

__all__ = ["GridPoint", "GridGuess", "grid_guess"]

OMEGA = np.geomspace(1e-1, 1e6, 701)


@dataclass(frozen=True)
class GridPoint:
    """One grid design with its sampled objective and requirement violation."""

    Kp: float
    Kd: float
    wc: float
    objective: float
    violation: float
    feasible: bool


@dataclass(frozen=True)
class GridGuess:
    """Result of the gridded search.

    Attributes
    ----------
    points : tuple of GridPoint
        Every grid point, in row-major ``(K_p, w_c)`` order.
    starts : tuple of GridPoint
        The ``k`` best feasible points (or the least-violating one), best first.
    feasible : bool
        At least one grid point met every sampled requirement.
    shape : tuple of int
        ``(N1, N2)``.
    """

    points: tuple[GridPoint, ...]
    starts: tuple[GridPoint, ...]
    feasible: bool
    shape: tuple[int, int]

    @property
    def best(self) -> GridPoint:
        """The start point."""
        return self.starts[0]


def _first_crossing(mag: np.ndarray, level: np.ndarray) -> np.ndarray:
    """First ``omega`` where each row of ``mag`` crosses its ``level`` (log interpolation)."""
    g = np.log(mag) - np.log(level)[:, None]
    out = np.full(mag.shape[0], np.nan)
    lw = np.log(OMEGA)
    for r in range(mag.shape[0]):
        idx = np.flatnonzero(np.sign(g[r, :-1]) != np.sign(g[r, 1:]))
        if idx.size:
            i = idx[0]
            out[r] = math.exp(lw[i] - g[r, i] * (lw[i + 1] - lw[i]) / (g[r, i + 1] - g[r, i]))
    return out


def _margins(L: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sampled PM [deg] and DM [s] over all crossovers of each row of ``L``."""
    lm = np.log(np.abs(L))
    pm = np.full(L.shape[0], np.inf)
    dm = np.full(L.shape[0], np.inf)
    for r in range(L.shape[0]):
        for i in np.flatnonzero(np.sign(lm[r, :-1]) != np.sign(lm[r, 1:])):
            t = lm[r, i] / (lm[r, i] - lm[r, i + 1])
            w = OMEGA[i] * (OMEGA[i + 1] / OMEGA[i]) ** t
            theta = np.angle(L[r, i]) + t * np.angle(L[r, i + 1] / L[r, i])
            theta = (theta + math.pi) % (2 * math.pi) - math.pi
            pm[r] = min(pm[r], 180.0 - abs(math.degrees(theta)))
            dm[r] = min(dm[r], ((theta + math.pi) % (2 * math.pi)) / w)
    return pm, dm


def grid_guess(
    problem: TuningProblem,
    kd_of: Callable[[np.ndarray], np.ndarray],
    shape: tuple[int, int] = (10, 10),
    k: int = 1,
) -> GridGuess:
    """Evaluate the report's Algorithm 1 on ``problem``.

    Parameters
    ----------
    problem : TuningProblem
        Problem (bounds, loads, requirements, objective).
    kd_of : callable
        ``K_d`` for an array of ``K_p`` (the damping rule or its fit).
    shape : (int, int)
        ``(N1, N2)`` grid points in ``K_p`` and ``w_c``.
    k : int
        Number of starts to return (multi-start).
    """
    spec, b, req = problem.spec(), problem.bounds, problem.requirements
    kp1 = np.linspace(b.Kp[0], b.Kp[1], shape[0])
    wc1 = np.linspace(max(b.wc[0], 1e-3 * b.wc[1]), b.wc[1], shape[1])
    Kp, wc = (a.ravel() for a in np.meshgrid(kp1, wc1, indexing="ij"))
    Kd = np.asarray(kd_of(Kp), dtype=float).ravel()
    Kd = np.clip(Kd, 0.0, None)  # a fit can dip below 0 between samples; K_d >= 0 is physical
    designs = [Design(Kp=float(a), Kd=float(c), wc=float(w)) for a, c, w in zip(Kp, Kd, wc, strict=True)]
    viol = np.zeros(Kp.size)

    def need(value: np.ndarray, limit: float, sense: str) -> None:
        slack = (value - limit) if sense == "min" else (limit - value)
        viol[:] += np.where(np.isnan(slack), 1.0, np.maximum(0.0, -slack) / max(abs(limit), 1e-12))

    active = req.active()
    if "effort_max_db" in active and req.effort_map == "nominal":
        h = np.abs(batch_response(spec, "H_ru", Kp, Kd, wc, OMEGA, None))
        peak = np.maximum(h.max(axis=1), spec.lam + Kp)
        need(20 * np.log10(peak), active["effort_max_db"], "max")
    for load in problem.loads:
        L = batch_response(spec, "L", Kp, Kd, wc, OMEGA, load)
        pm, dm = _margins(L)
        if "phase_margin_deg" in active:
            need(pm, active["phase_margin_deg"], "min")
        if "delay_margin_s" in active:
            need(dm, active["delay_margin_s"], "min")
        if "bandwidth_min" in active:
            dc = np.array([dc_value(spec, "H_ry", d, load) for d in designs])
            h_ry = np.abs(batch_response(spec, "H_ry", Kp, Kd, wc, OMEGA, load))
            need(_first_crossing(h_ry, dc / math.sqrt(2)), active["bandwidth_min"], "min")
        for key, name in (("peak_ry_max_db", "H_ry"), ("peak_dy_max_db", "H_dy"), ("peak_ny_max_db", "H_ny"),
                          ("effort_max_db", "H_ru")):
            if key in active and (name != "H_ru" or req.effort_map == "loaded"):
                h = np.abs(batch_response(spec, name, Kp, Kd, wc, OMEGA, load)).max(axis=1)
                need(20 * np.log10(h), active[key], "max")
        unstable = np.array([not stability(spec, d, load).stable for d in designs])
        viol += unstable.astype(float)
    dload = problem.objective.design_load
    dc = np.array([dc_value(spec, "H_ry", d, dload) for d in designs])
    wb = _first_crossing(np.abs(batch_response(spec, "H_ry", Kp, Kd, wc, OMEGA, dload)), dc / math.sqrt(2))
    w0 = _first_crossing(np.abs(batch_response(spec, "H_qly", Kp, Kd, wc, OMEGA, dload)), np.ones(Kp.size))
    w = problem.objective.weight
    obj = w / wb + (1 - w) / w0
    obj = np.where(np.isnan(obj), np.inf, obj)
    points = tuple(
        GridPoint(float(a), float(c), float(e), float(o), float(v), bool(v == 0.0 and np.isfinite(o)))
        for a, c, e, o, v in zip(Kp, Kd, wc, obj, viol, strict=True)
    )
    feasible = [p for p in points if p.feasible]
    if feasible:
        starts = tuple(sorted(feasible, key=lambda p: p.objective)[:k])
    else:
        starts = tuple(sorted(points, key=lambda p: (p.violation, p.objective))[:k])
    return GridGuess(points=points, starts=starts, feasible=bool(feasible), shape=shape)
