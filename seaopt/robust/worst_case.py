"""The worst plant of a box for a design, and a Monte-Carlo validation over the box.

:func:`worst_case` searches a :class:`~seaopt.robust.variants.ParameterBox` for the point where
each hard goal is furthest from its level, on the exact metrics (every load of the problem):
every corner and the centre first, then a bounded local search (scipy's Powell method, which
needs no derivatives of these piecewise-smooth metrics) from the best few of them, in the box's
logarithmic coordinates. A local search can miss an interior worst point that none of its
starts leads to; the record says how the box was searched, and :func:`monte_carlo` is the
independent check.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize

from ..loop.controller import Design
from ..problem import TuningProblem
from .variants import ParameterBox, PlantVariant, VariantCheck, evaluate_variant

__all__ = ["GoalWorst", "WorstCase", "MonteCarlo", "worst_case", "monte_carlo", "LOCAL_STARTS"]

#: local searches per goal, from its worst corners (or centre)
LOCAL_STARTS = 2


@dataclass(frozen=True)
class GoalWorst:
    """The worst point of the box for one goal (``"stable"``: stability)."""

    goal: str
    normalised: float
    value: float
    variant: PlantVariant


@dataclass(frozen=True)
class WorstCase:
    """What :func:`worst_case` found.

    Attributes
    ----------
    goals : tuple of GoalWorst
        Per hard goal (and stability), the worst point found.
    evaluations : int
        Exact evaluations of the design (each on every load).
    method : str
        How the box was searched.
    """

    goals: tuple[GoalWorst, ...]
    evaluations: int
    method: str

    @property
    def violated(self) -> tuple[GoalWorst, ...]:
        """The goals whose worst point breaks them."""
        return tuple(g for g in self.goals if not g.normalised <= 1.0)


@dataclass(frozen=True)
class MonteCarlo:
    """A design checked on random points of the box.

    Attributes
    ----------
    samples : int
        Points drawn (seeded).
    met : int
        Points where every hard goal and stability hold.
    worst : tuple of VariantCheck
        The five points with the largest worst normalised value, worst first.
    normalised : numpy.ndarray
        Worst normalised hard-goal value per sample (<= 1: met; inf: unstable), for a histogram.
    per_goal : dict of str to numpy.ndarray
        The normalised value of each hard goal (and ``"stable"``) per sample.
    """

    samples: int
    met: int
    worst: tuple[VariantCheck, ...]
    normalised: np.ndarray
    per_goal: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def fraction(self) -> float:
        """Share of samples meeting every hard goal."""
        return self.met / self.samples


def worst_case(problem: TuningProblem, design: Design, box: ParameterBox,
               local_starts: int = LOCAL_STARTS) -> WorstCase:
    """The worst point of ``box`` for every hard goal of ``problem`` at ``design``."""
    bounds = box.bounds()
    seen: list[tuple[np.ndarray, dict[str, tuple[float, float]]]] = []

    def scores(point: np.ndarray) -> dict[str, tuple[float, float]]:
        s = evaluate_variant(problem, design, box.variant(point)).scores()
        seen.append((np.array(point, dtype=float), s))
        return s

    for point in [*box.corners(), box.centre()]:
        scores(point)
    goals = sorted(seen[0][1])
    lo, hi = _log(bounds[:, 0]), _log(bounds[:, 1])
    for goal in goals:
        starts = sorted(seen, key=lambda e: -e[1][goal][0])[:local_starts]
        for point, _ in starts:
            def objective(z: np.ndarray, goal: str = goal) -> float:
                value = scores(_exp(np.clip(z, lo, hi), bounds))[goal][0]
                return -min(value, 1e6)
            minimize(objective, _log(point), method="Powell", bounds=list(zip(lo, hi, strict=True)),
                     options={"xtol": 1e-3, "ftol": 1e-6, "maxfev": 60})
    out = []
    for goal in goals:
        point, s = max(seen, key=lambda e: e[1][goal][0])
        out.append(GoalWorst(goal, s[goal][0], s[goal][1], box.variant(point)))
    method = (f"{2 ** len(box.names)} corners and the centre, then Powell searches from the {local_starts} "
              f"worst of them per goal in log coordinates ({len(seen)} exact evaluations)")
    return WorstCase(tuple(out), len(seen), method)


def monte_carlo(problem: TuningProblem, design: Design, box: ParameterBox, n: int = 1000,
                seed: int = 0) -> MonteCarlo:
    """``design`` checked exactly on ``n`` uniform random points of ``box`` (seeded)."""
    if not (isinstance(n, int) and 1 <= n <= 100_000):
        raise ValueError(f"n must be an integer in [1, 100000], got {n!r}")
    points = box.sample(np.random.default_rng(seed), n)
    checks = [evaluate_variant(problem, design, box.variant(p)) for p in points]
    normalised = np.array([c.worst_normalised() for c in checks])
    order = np.argsort(-normalised, kind="stable")[:5]
    scores = [c.scores() for c in checks]
    per_goal = {g: np.array([sc[g][0] for sc in scores]) for g in scores[0]}
    return MonteCarlo(n, int(sum(c.feasible for c in checks)), tuple(checks[i] for i in order), normalised,
                      per_goal)


def _log(x: np.ndarray) -> np.ndarray:
    """Log coordinates (a zero lower bound, only ``I_g``'s, maps to a small floor)."""
    return np.log(np.maximum(np.asarray(x, dtype=float), 1e-9))


def _exp(z: np.ndarray, bounds: np.ndarray) -> np.ndarray:
    return np.clip(np.exp(z), bounds[:, 0], bounds[:, 1])
