"""What fixes the shape of a built tuning NLP, and what one solve of it returned."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from ..problem import TuningProblem

__all__ = ["Mode", "NLPStructure", "RawSolve"]

Mode = Literal["rule", "free"]


@dataclass(frozen=True)
class NLPStructure:
    """What fixes the shape of the NLP; everything else is a parameter."""

    mode: Mode
    n_scenarios: int
    d_l: float
    goals: tuple[tuple[Any, ...], ...]
    grid: tuple[float, float, int]
    damping: Literal["at_least", "equal"]
    delay: float = 0.0  # baked into the sampled maps as the exact factor e^{-j omega T}
    #: the plant variants, whose parameters are constants of the built maps
    plants: tuple[Any, ...] = ()
    #: the measured plant, whose responses are constants of the built maps (compared by identity)
    measured: Any = None

    @staticmethod
    def of(problem: TuningProblem, mode: Mode, damping: str = "at_least") -> NLPStructure:
        """Structure of ``problem`` in ``mode``."""
        g = problem.grid
        return NLPStructure(
            mode=mode,
            n_scenarios=len(problem.loads),
            d_l=problem.loads[0].d_l,
            goals=tuple((*goal.structure(), goal.soft) for goal in problem.requirements),
            grid=(g.omega_min, g.omega_max, g.points),
            damping=damping,  # type: ignore[arg-type]
            delay=problem.loop_delay_s,
            plants=problem.uncertainty.variants,
            measured=problem.measured,
        )


@dataclass(frozen=True)
class RawSolve:
    """What the NLP solver returned for one solve (before any exact check).

    ``multipliers`` maps every named row block to the largest ``|lambda|`` of its rows
    (0 for an inactive block): which goals bind, and how much they cost. ``solver`` names the
    solver whose result this is (``"sqpmethod+qpoases"``, ``"ipopt"``, or ``"exact bound"``
    for a certificate found before any solve).
    """

    x: np.ndarray
    Kp: float
    Kd: float
    wc: float
    objective: float
    return_status: str
    success: bool
    iterations: int
    solve_s: float
    omega_b: float
    omega_0: float
    max_violation: float
    multipliers: dict[str, float]
    certificate: str | None = None
    solver: str = "ipopt"
