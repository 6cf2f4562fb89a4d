"""The result of a tuning run: the design, seaopt's verdict, and what the solver did.

:func:`result_of` turns a solve, its exact evaluation and the cross-check into a
:class:`TuneResult` whose status is one of :data:`~seaopt.tuning.status.STATUSES`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from ..evaluate import Evaluation, requirement_dict
from ..json_form import check_dict, json_ready, scenario_dict
from ..loop.controller import Design
from .guess import GridGuess, GridPoint
from .nlp import RawSolve
from .status import CHECK_FAILED, FEASIBLE, INFEASIBLE, OPTIMAL, SOLVER_FAILURE, Status

__all__ = ["SolverInfo", "TuneResult", "Binding", "result_of", "AGREEMENT_RTOL", "ACTIVE_RTOL",
           "ACTIVE_MULTIPLIER"]

#: relative tolerance of "sampled values agree with the exact ones"
AGREEMENT_RTOL = 1e-3
#: a goal binds when its exact relative slack is below this (its level is met with equality) ...
ACTIVE_RTOL = 1e-5
#: ... or when the NLP's multiplier of its rows exceeds this: a smooth form that implies the goal
#: (the gain margin's ellipse) is active while the exact metric keeps a little slack; an inactive
#: row's multiplier is 0 from the SQP's active set, of the order of IPOPT's barrier parameter at
#: convergence (~1e-11) from IPOPT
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
        Exact objective: report eq. 14 at the design load [s/rad], or with soft goals the worst of
        their normalised values (:attr:`seaopt.evaluate.Evaluation.tuned_objective`).
    solver : SolverInfo
        The NLP solver's name, raw status, iterations, build and solve times.
    initial_guess : GridPoint
        The start point from the gridded search (or the caller's warm start).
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
    proven : bool
        ``status == "infeasible"`` rests on an exact bound (a certificate), not on a search.
    starts_tried : int
        Starts the NLP was solved from (the first, then restarts from the next best grid points).
    guess_searched : bool
        The gridded guess was evaluated; ``False`` when a warm start alone led to a verified design
        (``initial_guess`` is then that start and ``guess_feasible`` says nothing).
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
    proven: bool = False
    starts_tried: int = 1
    guess_searched: bool = True

    def __repr__(self) -> str:
        d = self.design
        bind = ", ".join(b.key for b in self.binding) or "none"
        unit = " (worst soft goal)" if self.evaluation.soft_objective == self.objective else " s/rad"
        return (f"TuneResult({self.problem!r}, {self.status}: Kp={d.Kp:.6g}, Kd={d.Kd:.6g} s, "
                f"wc={d.wc:.6g} rad/s, objective={self.objective:.6g}{unit}, binding: {bind}; "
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
            "objective_is": ("the worst normalised soft goal" if any(r.soft for r in ev.requirements)
                             else "report eq. 14 [s/rad]"),
            "solver": dataclasses.asdict(self.solver),
            # a warm start has no sampled objective or violation (nan): null in JSON
            "initial_guess": {**json_ready(dataclasses.asdict(self.initial_guess)),
                              "any_feasible": self.guess_feasible, "grid_searched": self.guess_searched},
            "check": {
                **(check_dict(ev.check) if ev.check else {"agrees": None}),
                "sampled_vs_exact": {k: {"sampled": a, "exact": b} for k, (a, b) in self.sampled.items()},
                "max_sampling_error": self.max_sampling_error,
            },
            "violated": list(self.violated),
            "proven": self.proven,
            "starts_tried": self.starts_tried,
            "binding": [dataclasses.asdict(b) for b in self.binding],
            "scenarios": [scenario_dict(m) for m in ev.scenarios],
            "requirements": [requirement_dict(r) for r in ev.requirements],
            **({"measured": [dataclasses.asdict(c) for c in ev.coverage]} if ev.coverage else {}),
        }


def _owner(row: str) -> str:
    """The goal key a row block belongs to: ``"plant1/phase_margin_deg[0]"`` -> ``"phase_margin_deg"``."""
    return row.split("/")[-1].split("[")[0].split(":")[0]


def _binding(raw: RawSolve, ev: Evaluation) -> tuple[Binding, ...]:
    out = []
    for r in ev.requirements:
        if r.name == "stable" or math.isnan(r.slack):
            continue
        rel = r.slack / max(abs(r.limit), 1e-12)
        lam = max((v for k, v in raw.multipliers.items() if _owner(k) == r.name),
                  default=0.0)
        if 0.0 <= rel and (rel <= ACTIVE_RTOL or lam > ACTIVE_MULTIPLIER):
            out.append(Binding(r.name, rel, lam))
    return tuple(out)


def result_of(
    problem: Any, mode: str, raw: RawSolve, ev: Evaluation, info: SolverInfo, guess: GridGuess, *,
    from_solve: bool = True, starts_tried: int = 1, locally_infeasible: bool = False,
    time_limit_s: float | None = None,
) -> TuneResult:
    """Seaopt's verdict (status and message) on a design, with its evaluation and the solver's record.

    ``from_solve``: ``ev`` is the design of ``raw``; otherwise it is the best exactly feasible
    design evaluated during the run (a start point or another solve), returned because the
    solves did not end at a verified optimum. ``locally_infeasible``: some solve of the run
    ended in IPOPT's local infeasibility (evidence, with no design evaluated feasible, for
    "infeasible"). ``time_limit_s``: the run stopped at this time budget [s] (``None``: it did not).
    """
    dp = ev.design_point
    sampled = {"bandwidth": (raw.omega_b, dp.bandwidth), "w0db": (raw.omega_0, dp.w0db)}
    errors = [abs(a - b) / abs(b) if math.isfinite(b) and b != 0 else math.inf for a, b in sampled.values()]
    max_err = max(errors) if from_solve else math.nan
    agrees = ev.check is None or ev.check.agrees
    # evidence of infeasibility without a certificate: IPOPT's local infeasibility somewhere, or no
    # grid point meeting the sampled goals, and no design evaluated in the run meeting them exactly
    searched = locally_infeasible or (guess.searched and not guess.feasible)
    outcome = "infeasible" if searched and not ev.feasible and info.outcome != "solved" else info.outcome
    status, message = _verdict(raw, ev, outcome, max_err, from_solve, agrees, starts_tried)
    if time_limit_s is not None and status != OPTIMAL and raw.certificate is None:
        status, message = _out_of_time(ev, agrees, time_limit_s)
    ev = dataclasses.replace(ev, kd_source="damping-rule fit" if mode == "rule" else "decision variable")
    return TuneResult(
        problem=problem.name, mode=mode, status=status, message=message, design=ev.design,
        objective=ev.tuned_objective, solver=info, initial_guess=guess.best, guess_feasible=guess.feasible,
        evaluation=ev, sampled=sampled, max_sampling_error=max_err,
        binding=_binding(raw, ev) if from_solve else (), proven=raw.certificate is not None,
        starts_tried=starts_tried, guess_searched=guess.searched,
    )


def _out_of_time(ev: Evaluation, agrees: bool, limit: float) -> tuple[Status, str]:
    """The verdict of a run its time budget stopped: what it found, never "infeasible"."""
    why = (f"the time limit of {limit:g} s was reached (raise it with tune(time_limit_s=...) or "
           "`seaopt tune --time-limit`)")
    if ev.feasible and agrees:
        return FEASIBLE, why + "; the design returned meets every requirement exactly (not proven optimal)"
    return SOLVER_FAILURE, (why + " before any design met every requirement; violated: "
                            + ", ".join(ev.violated))


def _verdict(raw: RawSolve, ev: Evaluation, outcome: str, max_err: float, from_solve: bool, agrees: bool,
             starts: int) -> tuple[Status, str]:
    if raw.certificate is not None:
        return INFEASIBLE, "proven infeasible: " + raw.certificate
    if not from_solve or (outcome != "solved" and ev.feasible):
        if ev.feasible and agrees:  # never "infeasible" while a feasible design is in hand
            how = ("from a start point" if not from_solve
                   else f"where {raw.solver} stopped ({raw.return_status})")
            return FEASIBLE, (f"no solve ended at a verified optimum ({starts} start(s)); the design "
                              f"returned, {how}, meets every requirement exactly (not proven optimal)")
        disagree = sorted({c.metric for c in ev.check.disagreements}) if ev.check else []
        return CHECK_FAILED, "python-control disagrees on: " + ", ".join(disagree)
    if not ev.feasible and outcome != "solved":
        if outcome == "infeasible":
            return INFEASIBLE, (f"no feasible design found (not proven): from {starts} start(s) IPOPT "
                                "found the problem locally infeasible or no grid point met the goals, and "
                                "no design evaluated meets them; least-violating design found violates: "
                                + ", ".join(ev.violated))
        return SOLVER_FAILURE, (f"{raw.solver} stopped with {raw.return_status} from {starts} start(s); "
                                "no design evaluated meets: " + ", ".join(ev.violated))
    if not ev.feasible:
        return CHECK_FAILED, (f"{raw.solver} converged but the exact check finds violated: "
                              + ", ".join(ev.violated))
    if not agrees:
        assert ev.check is not None
        disagree = sorted({c.metric for c in ev.check.disagreements})
        return CHECK_FAILED, "python-control disagrees on: " + ", ".join(disagree)
    if max_err > AGREEMENT_RTOL:
        # the design is verified; only the NLP's picture of the objective's crossings was wrong (a
        # dip of |H_ry| or |H_qly| through its level between band samples), so optimality is not shown
        return FEASIBLE, (f"the design meets every requirement exactly and python-control agrees, but the "
                          f"NLP's first crossings differ from the exact ones by {max_err:.2g} (relative; a "
                          "dip between its band samples): not proven optimal")
    return OPTIMAL, f"{raw.solver} converged; every requirement holds exactly in every scenario"
