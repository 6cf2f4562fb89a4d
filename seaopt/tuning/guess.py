"""Gridded initial guess: the report's Algorithm 1, vectorised.

The objective and every requirement are evaluated on an ``N1 x N2`` grid of
``(K_p, w_c)`` (bounds included; ``w_c = 0`` is replaced by ``1e-3`` times its
upper bound, since ``Q = 0`` is no DOB at all). All designs of the grid are
evaluated in one numpy call per map and load (:func:`seaopt.loop.batch_responses.batch_response`);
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

from ..goals.batch import GuessBatch
from ..loop.characteristic import batch_stable
from ..loop.metrics import stability
from ..problem import TuningProblem

__all__ = ["GridPoint", "GridGuess", "Landscape", "landscape", "grid_bounds", "grid_guess", "warm_guess"]

OMEGA = np.geomspace(1e-1, 1e6, 351)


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

    @property
    def searched(self) -> bool:
        """A grid was evaluated (``False`` for :func:`warm_guess`: ``feasible`` then says nothing)."""
        return self.shape != (0, 0)


@dataclass(frozen=True)
class Landscape:
    """Sampled objective and requirement slacks on a ``(K_p, w_c)`` grid.

    Attributes
    ----------
    Kp, wc, Kd : numpy.ndarray
        The grid, shape ``(N1, N2)`` each (``Kd`` from the damping rule given).
    objective : numpy.ndarray
        Report eq. 14 at the design load (``inf`` where a crossing is missing).
    slack : dict of str to numpy.ndarray
        Per requirement (and ``"stable"``), the worst slack over the scenarios,
        relative to the level: >= 0 where it holds.
    """

    Kp: np.ndarray
    wc: np.ndarray
    Kd: np.ndarray
    objective: np.ndarray
    slack: dict[str, np.ndarray]

    @property
    def violation(self) -> np.ndarray:
        """Sum of the relative violations (0 where every requirement holds)."""
        total = np.zeros(self.Kp.shape)
        for v in self.slack.values():
            total += np.where(np.isnan(v), 1.0, np.maximum(0.0, -v))
        return total


def landscape(
    problem: TuningProblem, kd_of: Callable[[np.ndarray], np.ndarray], kp: np.ndarray, wc: np.ndarray
) -> Landscape:
    """Evaluate objective and every requirement on the grid ``kp x wc`` (vectorised).

    Parameters
    ----------
    problem : TuningProblem
        Problem (loads, requirements, objective).
    kd_of : callable
        ``K_d`` for an array of ``K_p`` (the damping rule or its fit).
    kp, wc : numpy.ndarray
        1-D grids of ``K_p`` [-] and ``w_c`` [rad/s] (``w_c > 0``).
    """
    spec = problem.spec()
    kp1, wc1 = np.asarray(kp, float), np.asarray(wc, float)
    KP, WC = np.meshgrid(kp1, wc1, indexing="ij")
    Kp, wcs = KP.ravel(), WC.ravel()
    # a fit can dip below 0 between its samples; K_d >= 0 is physical
    kd1 = np.clip(np.asarray(kd_of(kp1), dtype=float).ravel(), 0.0, None)
    Kd = np.repeat(kd1, wc1.size)  # K_d depends on K_p alone: the same numbers, row by row
    grid = (kp1[:, None], kd1[:, None], wc1[None, :])  # Q is evaluated once per w_c, C once per K_p
    batch = GuessBatch(spec, Kp, Kd, wcs, OMEGA, grid)
    # every plant variant is a set of scenarios too (a goal of the nominal loop alone: nominal only)
    plants = [batch, *(GuessBatch(vs, Kp, Kd, wcs, OMEGA, grid) for vs in problem.variant_specs())]
    slack: dict[str, np.ndarray] = {}
    soft = np.zeros(Kp.size)  # the worst normalised value of the soft goals
    for goal in problem.requirements:
        worst = np.full(Kp.size, np.inf)
        scenarios = [(pb, ld) for pb in plants for ld in problem.loads] if goal.per_scenario else \
            [(batch, problem.loads[0])]
        for pb, load in scenarios:
            value = goal.sampled(pb, load)
            if goal.soft:
                soft = np.maximum(soft, np.where(np.isnan(value), np.inf, goal.normalised_value(value)))
                continue
            rel = goal.normalised(value)
            worst = np.minimum(worst, np.where(np.isnan(rel), -np.inf, rel))
        if not goal.soft:
            slack[goal.key] = worst
    stable = np.ones(Kp.size, dtype=bool)
    for pb in plants:
        for load in problem.loads:
            stable &= batch_stable(pb.spec, Kp, Kd, wcs, load)
            if pb.spec.delay > 0.0:  # and the delay margin of the delay-free loop above the delay
                stable &= np.array([s and stability(pb.spec, d, load).stable
                                    for s, d in zip(stable, pb.designs, strict=True)])
    slack["stable"] = np.where(stable, 0.0, -1.0)
    dload = problem.objective.design_load
    wb = batch.first_crossing("H_ry", dload, batch.dc("H_ry", dload) / math.sqrt(2))
    w0 = batch.first_crossing("H_qly", dload, np.ones(Kp.size))
    w = problem.objective.weight
    obj = soft if problem.requirements.soft else w / wb + (1 - w) / w0
    shape = KP.shape
    return Landscape(
        Kp=KP, wc=WC, Kd=Kd.reshape(shape),
        objective=np.where(np.isnan(obj), np.inf, obj).reshape(shape),
        slack={k: v.reshape(shape) for k, v in slack.items()},
    )


def grid_bounds(problem: TuningProblem, shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """The guess grid: ``N1`` values of ``K_p`` and ``N2`` of ``w_c``, bounds included."""
    b = problem.bounds
    return (np.linspace(b.Kp[0], b.Kp[1], shape[0]),
            np.linspace(max(b.wc[0], 1e-3 * b.wc[1]), b.wc[1], shape[1]))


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
    land = landscape(problem, kd_of, *grid_bounds(problem, shape))
    viol = land.violation.ravel()
    obj = land.objective.ravel()
    columns = (land.Kp.ravel().tolist(), land.Kd.ravel().tolist(), land.wc.ravel().tolist(), obj.tolist(),
               viol.tolist())  # Python floats in one call each, not one numpy scalar at a time
    points = tuple(GridPoint(a, c, e, o, v, v == 0.0 and math.isfinite(o))
                   for a, c, e, o, v in zip(*columns, strict=True))
    feasible = [p for p in points if p.feasible]
    if feasible:
        starts = tuple(sorted(feasible, key=lambda p: p.objective)[:k])
    else:
        starts = tuple(sorted(points, key=lambda p: (p.violation, p.objective))[:k])
    return GridGuess(points=points, starts=starts, feasible=bool(feasible), shape=shape)


def warm_guess(Kp: float, Kd: float, wc: float) -> GridGuess:
    """The caller's warm start standing in for the grid, which was not searched (shape ``(0, 0)``)."""
    point = GridPoint(float(Kp), float(Kd), float(wc), math.nan, math.nan, False)
    return GridGuess(points=(point,), starts=(point,), feasible=False, shape=(0, 0))
