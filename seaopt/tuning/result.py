"""The result of a tuning run: the design, seaopt's verdict, and what the solver did.

:func:`result_of` turns a solve, its exact evaluation and the cross-check into a
:class:`TuneResult` whose status is one of :data:`~seaopt.tuning.status.STATUSES`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from ..evaluate import Evaluation, check_dict, requirement_dict, scenario_dict
from ..loop.controller import Design
from .guess import GridGuess, GridPoint
from .nlp import RawSolve
from .status import CHECK_FAILED, INFEASIBLE, OPTIMAL, SOLVER_FAILURE, Status

__all__ = ["SolverInfo", "TuneResult", "Binding", "result_of", "AGREEMENT_RTOL", "ACTIVE_RTOL",
           "ACTIVE_MULTIPLIER"]

#: relative tolerance of "sampled values agree with the exact ones"
AGREEMENT_RTOL = 1e-3
#: a goal binds when its exact relative slack is below this (its level is met with equality) ...
ACTIVE_RTOL = 1e-5
#: ... or when the NLP's multiplier of its rows exceeds this: a smooth form that implies the goal
#: (the gain margin's ellipse) is active while the exact metric keeps a little slack; an inactive
#: row's multiplier is of the order of IPOPT's barrier parameter at convergence (~1e-11)
ACTIVE_MULTIPLIER = 1e-7


@dataclass(frozen=True)
class SolverInfo:
    """What the NLP solver did: name, raw status, iterations and times [s].

    ``refinements`` counts the re-solves the exact check asked for: samples moved onto a
    peak or dip it found between them (no rebuild), or a grid twice as fine (a rebuild).
    """

    name: str
    return_status: str
    outcome: str
    iterations: int
    build_s: float
    solve_s: float
    solves: int
    refinements: int
    rebuilt: bool


@dataclass(frozen=True)
class Binding:
    """A goal active at the returned design: its relative slack and Lagrange multiplier.

    ``multiplier`` is the largest ``|lambda|`` of its NLP rows (or of the bound it
    imposes), in units of the objective per unit of the row's scaled residual.
    """

    key: str
    slack: float
    multiplier: float


@dataclass(frozen=True)
class TuneResult:
    """Result of :func:`seaopt.tune`.

    Attributes
    ----------
    problem : str
        Problem name.
    mode : {"rule", "free"}
        ``Kd`` from the damping-rule fit, or free with damping as a constraint.
    status : {"optimal", "infeasible", "solver_failure", "check_failed"}
        seaopt's verdict (see :mod:`seaopt.tuning.status`).
    message : str
        One sentence saying why.
    design : Design
        The design returned (the optimum, or the least-violating design found).
    objective : float
        Exact objective (report eq. 14) at the design load [s/rad].
    solver : SolverInfo
        Raw IPOPT status, iterations, build and solve times.
    initial_guess : GridPoint
        The start point from the gridded search.
    guess_feasible : bool
        Whether any grid point met every sampled goal.
    evaluation : Evaluation
        Exact metrics of every scenario, every goal, and the python-control check.
    sampled : dict of str to (float, float)
        Quantities the NLP carries as variables, as ``(sampled, exact)``.
    max_sampling_error : float
        Largest relative difference between sampled and exact values.
    binding : tuple of Binding
        The goals active at the design, with their multipliers.
    """

    problem: str
    mode: str
    status: Status
    message: str
    design: Design
    objective: float
    solver: SolverInfo
    initial_guess: GridPoint
    guess_feasible: bool
    evaluation: Evaluation
    sampled: dict[str, tuple[float, float]]
    max_sampling_error: float
    binding: tuple[Binding, ...] = ()

    def __repr__(self) -> str:
        d = self.design
        bind = ", ".join(b.key for b in self.binding) or "none"
        return (f"TuneResult({self.problem!r}, {self.status}: Kp={d.Kp:.6g}, Kd={d.Kd:.6g} s, "
                f"wc={d.wc:.6g} rad/s, objective={self.objective:.6g} s/rad, binding: {bind}; "
                f"{self.solver.iterations} iterations, {self.solver.solve_s * 1e3:.1f} ms solve)")

    @property
    def success(self) -> bool:
        """``status == "optimal"``: solver converged and the exact check passed."""
        return self.status == OPTIMAL

    @property
    def violated(self) -> tuple[str, ...]:
        """Goals the returned design violates (exact)."""
        return self.evaluation.violated

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary."""
        ev = self.evaluation
        return {
            "problem": self.problem,
            "status": self.status,
            "message": self.message,
            "mode": self.mode,
            "design": self.design.as_dict(),
            "objective": self.objective,
            "solver": dataclasses.asdict(self.solver),
            "initial_guess": {**dataclasses.asdict(self.initial_guess), "any_feasible": self.guess_feasible},
            "check": {
                **(check_dict(ev.check) if ev.check else {"agrees": None}),
                "sampled_vs_exact": {k: {"sampled": a, "exact": b} for k, (a, b) in self.sampled.items()},
                "max_sampling_error": self.max_sampling_error,
            },
            "violated": list(self.violated),
            "binding": [dataclasses.asdict(b) for b in self.binding],
            "scenarios": [scenario_dict(m) for m in ev.scenarios],
            "requirements": [requirement_dict(r) for r in ev.requirements],
        }


def _binding(raw: RawSolve, ev: Evaluation) -> tuple[Binding, ...]:
    out = []
    for r in ev.requirements:
        if r.name == "stable" or math.isnan(r.slack):
            continue
        rel = r.slack / max(abs(r.limit), 1e-12)
        lam = max((v for k, v in raw.multipliers.items() if k.split("[")[0].split(":")[0] == r.name),
                  default=0.0)
        if 0.0 <= rel and (rel <= ACTIVE_RTOL or lam > ACTIVE_MULTIPLIER):
            out.append(Binding(r.name, rel, lam))
    return tuple(out)


def result_of(
    problem: Any, mode: str, raw: RawSolve, ev: Evaluation, info: SolverInfo, guess: GridGuess
) -> TuneResult:
    """Seaopt's verdict on a solve (status and message), with the evaluation and the solver's record."""
    dp = ev.design_point
    sampled = {"bandwidth": (raw.omega_b, dp.bandwidth), "w0db": (raw.omega_0, dp.w0db)}
    errors = [abs(a - b) / abs(b) if math.isfinite(b) and b != 0 else math.inf for a, b in sampled.values()]
    max_err = max(errors)
    outcome = info.outcome
    if raw.certificate is not None:
        status: Status = INFEASIBLE
        message = "proven infeasible: " + raw.certificate
    elif outcome != "solved" and ev.feasible:
        status = SOLVER_FAILURE  # never "infeasible" while a feasible design is in hand
        message = (f"IPOPT stopped with {raw.return_status}, yet the design returned meets every "
                   "requirement exactly (feasible, not proven optimal)")
    elif outcome == "infeasible" or (not ev.feasible and outcome != "solved" and not guess.feasible):
        status = INFEASIBLE
        message = ("no design meets the requirements; least-violating design found violates: "
                   + ", ".join(ev.violated))
    elif outcome != "solved":
        status = SOLVER_FAILURE
        message = f"IPOPT stopped with {raw.return_status}"
    elif not ev.feasible:
        status = CHECK_FAILED
        message = "IPOPT converged but the exact check finds violated: " + ", ".join(ev.violated)
    elif ev.check is not None and not ev.check.agrees:
        status = CHECK_FAILED
        disagree = sorted({c.metric for c in ev.check.disagreements})
        message = "python-control disagrees on: " + ", ".join(disagree)
    elif max_err > AGREEMENT_RTOL:
        status = CHECK_FAILED
        message = f"sampled and exact values differ by {max_err:.2g} (relative)"
    else:
        status = OPTIMAL
        message = "IPOPT converged; every requirement holds exactly in every scenario"
    ev = dataclasses.replace(ev, kd_source="damping-rule fit" if mode == "rule" else "decision variable")
    return TuneResult(
        problem=problem.name, mode=mode, status=status, message=message, design=ev.design,
        objective=ev.objective, solver=info, initial_guess=guess.best, guess_feasible=guess.feasible,
        evaluation=ev, sampled=sampled, max_sampling_error=max_err, binding=_binding(raw, ev),
    )
