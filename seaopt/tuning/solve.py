"""``tune()``: gridded guess -> NLP solve -> exact check -> exchange, with an honest result.

The NLP solver is CasADi's SQP with qpOASES, and IPOPT wherever it does not converge
(:mod:`seaopt.tuning.backends`). The solver's own verdict and seaopt's are kept apart: its
``return_status`` (IPOPT's vocabulary, which the SQP shares) is kept verbatim and normalised
through :data:`~seaopt.tuning.status.IPOPT_STATUS`; the design is then evaluated with the
exact metrics and cross-checked with python-control. The result is ``"optimal"`` only when
the solver converged, every goal holds exactly in every scenario (including closed-loop
stability) and python-control agrees.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..evaluate import Evaluation, cross_check_plants, evaluate
from ..goals.context import StartContext
from ..goals.requirements import Requirements
from ..goals.sampling import Samples
from ..loop.controller import Design
from ..loop.damping import DampingFit, kd_for_damping
from ..problem import Grid, TuningProblem
from ..problem.budgets import TIME_LIMIT, TIME_LIMIT_DEFAULT
from .backends import Plugin, check_plugin
from .exchange import refined, restarted
from .guess import GridPoint, grid_guess, warm_guess
from .nlp import Mode, NLPStructure, RawSolve, TuningNLP
from .result import SolverInfo, TuneResult, result_of
from .start import start_context
from .status import IPOPT_STATUS

if TYPE_CHECKING:  # python-control loads where it is used
    from ..loop.diagram import Diagrams

__all__ = ["Tuner", "tune", "backed_off", "CheckedSolve", "RESTARTS", "TIME_LIMIT_S"]

#: further grid points IPOPT restarts from when the first start ends without a verified optimum
RESTARTS = 4
#: default wall-time budget of one ``tune`` [s] (:data:`seaopt.problem.budgets.TIME_LIMIT`)
TIME_LIMIT_S = TIME_LIMIT_DEFAULT


def backed_off(problem: TuningProblem) -> TuningProblem:
    """``problem`` with every goal's level tightened towards feasibility (:meth:`Goal.nlp_level`).

    The NLP is solved at these levels so that a solution on a constraint boundary
    still meets the stated level in the exact check.
    """
    goals = []
    for g in problem.requirements:
        tight = copy.copy(g)
        object.__setattr__(tight, "level", g.nlp_level())  # may step just outside the stated range
        goals.append(tight)
    return dataclasses.replace(problem, requirements=Requirements.of(tuple(goals)))


@dataclass(frozen=True)
class CheckedSolve:
    """Solves of one built NLP until the exact check had nothing left to move (:meth:`Tuner.solve_checked`).

    Attributes
    ----------
    raw : RawSolve
        The last solve (the best of its starts).
    evaluation : Evaluation
        Exact metrics of its design (no python-control cross-check).
    solves : tuple of RawSolve
        Every solve made, in order.
    samples : Samples or None
        Where the movable samples ended (``None``: never moved).
    exchanges : int
        Re-solves with moved samples.
    """

    raw: RawSolve
    evaluation: Evaluation
    solves: tuple[RawSolve, ...]
    samples: Samples | None
    exchanges: int


class Tuner:
    """Builds each NLP once per structure and re-solves it with new parameters.

    Parameters
    ----------
    mode : {"rule", "free"}
        ``Kd`` from the damping rule's polynomial fit (the report's method) or free.
    damping : {"at_least", "equal"}
        In mode ``"free"``: least damping ``>= zeta`` or ``= zeta``.
    ipopt_options : dict, optional
        Extra IPOPT options.
    time_limit_s : float
        Wall-time budget of each :meth:`tune` [s] (also IPOPT's ``max_wall_time`` per solve).
    plugin : {"sqpmethod", "ipopt"}
        The NLP solver: CasADi's SQP with qpOASES and IPOPT wherever it does not converge
        (default), or IPOPT alone (:mod:`seaopt.tuning.backends`).

    Attributes
    ----------
    builds : int
        NLPs built so far (a re-solve with new loads, levels, weights or bounds adds none).
    """

    def __init__(
        self, mode: Mode = "rule", damping: str = "at_least", ipopt_options: dict[str, Any] | None = None,
        time_limit_s: float = TIME_LIMIT_S, plugin: Plugin = "sqpmethod",
    ) -> None:
        check_plugin(plugin)  # before any build
        if mode not in ("rule", "free"):
            raise ValueError(f"mode must be 'rule' or 'free', got {mode!r}")
        if damping not in ("at_least", "equal"):
            raise ValueError(f"damping must be 'at_least' or 'equal', got {damping!r}")
        if not (isinstance(time_limit_s, int | float) and TIME_LIMIT.lo <= time_limit_s <= TIME_LIMIT.hi):
            raise ValueError(f"time_limit_s must be in [{TIME_LIMIT.lo:g}, {TIME_LIMIT.hi:g}] s, "
                             f"got {time_limit_s!r}")
        self.mode: Mode = mode
        self.damping = damping
        self.time_limit_s = float(time_limit_s)
        self.plugin: Plugin = plugin
        self.ipopt_options = {"max_wall_time": self.time_limit_s, **dict(ipopt_options or {})}
        self.builds = 0
        self._nlps: dict[Any, TuningNLP] = {}
        self._fits: dict[Any, DampingFit] = {}
        self._diagrams: Diagrams | None = None  # the cross-check's open block diagrams, wired on first use

    def fit(self, problem: TuningProblem) -> DampingFit:
        """The damping-rule fit for ``problem``'s plant over ``[0, max(20, Kp_max)]`` (cached)."""
        from ..evaluate import damping_fit

        key = (problem.plant, max(20.0, problem.bounds.Kp[1]), problem.damping_fit_degree,
               problem.damping_ratio)
        if key not in self._fits:
            self._fits[key] = damping_fit(problem)
        return self._fits[key]

    def nlp(self, problem: TuningProblem) -> tuple[TuningNLP, bool]:
        """The NLP for ``problem``'s structure, and whether it had to be built now."""
        fit = self.fit(problem) if self.mode == "rule" else None
        structure = NLPStructure.of(problem, self.mode, self.damping)
        key = (problem.plant, problem.filt, structure, None if fit is None else fit.coef)
        built = key not in self._nlps
        if built:
            self._nlps[key] = TuningNLP(problem, self.mode, fit, self.damping, self.ipopt_options,
                                        plugin=self.plugin)
            self.builds += 1
        return self._nlps[key], built

    def diagrams(self) -> Diagrams:
        """The open block diagrams of the cross-check, kept across this tuner's designs."""
        if self._diagrams is None:
            from ..loop.diagram import Diagrams

            self._diagrams = Diagrams()
        return self._diagrams

    def kd_of(self, problem: TuningProblem) -> Any:
        """``K_d`` as a function of ``K_p`` arrays: the fit (mode "rule") or the exact rule."""
        if self.mode == "rule":
            return self.fit(problem)
        nominal, zeta = problem.spec().nominal, problem.damping_ratio
        return np.vectorize(lambda kp: kd_for_damping(nominal, float(kp), zeta))

    def start(self, nlp: TuningNLP, problem: TuningProblem, p: GridPoint) -> np.ndarray:
        """Decision vector of ``nlp`` at grid point ``p``, crossovers from the exact metrics."""
        return nlp.start(self.context(problem, p))

    def context(self, problem: TuningProblem, p: GridPoint) -> StartContext:
        """The exact metrics of grid point ``p`` that the start rules read (:func:`start_context`)."""
        return start_context(problem, Design(Kp=p.Kp, Kd=p.Kd, wc=p.wc))

    def solve_checked(
        self, nlp: TuningNLP, problem: TuningProblem, starts: list[np.ndarray], *, max_exchanges: int = 4,
        samples: Samples | None = None, deadline: float = math.inf,
    ) -> CheckedSolve:
        """Solve ``problem`` on the built ``nlp`` from each of ``starts``, then exchange samples.

        The best solve is checked with the exact metrics; where they find a peak or dip
        between the NLP's samples (:func:`seaopt.tuning.exchange.refined`), samples move there
        (a parameter change, no rebuild) and the NLP re-solves from the last solution, up to
        ``max_exchanges`` times, while :func:`time.perf_counter` is before ``deadline``. No
        python-control cross-check (see :meth:`tune`).
        """
        backed = backed_off(problem)
        solves: list[RawSolve] = []
        for exchanges in range(max_exchanges + 1):  # noqa: B007 - reported after the loop
            step = [nlp.solve(x0, backed, samples, stated=problem) for x0 in starts]
            solves += step
            evals = [evaluate(problem, Design(Kp=r.Kp, Kd=max(r.Kd, 0.0), wc=r.wc), check=False)
                     for r in step]
            best = _pick(evals)
            raw, ev = step[best], evals[best]
            solved = IPOPT_STATUS.get(raw.return_status) == "solved"
            moved = refined(nlp, problem, raw, ev, samples) if solved else None
            if moved is None or time.perf_counter() >= deadline:
                break
            samples, starts = moved, [restarted(nlp, raw.x, samples, moved)]
        return CheckedSolve(raw=raw, evaluation=ev, solves=tuple(solves), samples=samples,
                            exchanges=exchanges)

    def tune(
        self,
        problem: TuningProblem,
        *,
        guess_shape: tuple[int, int] = (10, 10),
        starts: int = 1,
        max_refinements: int = 4,
        check: bool = True,
        restarts: int = RESTARTS,
        warm: Design | None = None,
    ) -> TuneResult:
        """Solve ``problem``: guess, IPOPT, exact check, exchange or refine. See :func:`tune`.

        ``warm``: a design IPOPT starts from instead of the gridded guess (e.g. the last round's of a
        robust loop). The grid is then searched only if that solve does not end at a design the
        exact check accepts; its points are the restarts.
        """
        if not isinstance(problem, TuningProblem):
            raise TypeError(f"`problem` must be a TuningProblem (see seaopt.load_problem), "
                            f"got {type(problem).__name__}")
        run = _Run(deadline=time.perf_counter() + self.time_limit_s)
        k = starts + restarts
        if warm is None:
            guess = grid_guess(problem, self.kd_of(problem), guess_shape, k=k)
            first, points = list(guess.starts[:starts]), list(guess.starts[starts:])
        else:  # the grid is searched only if the warm start does not lead to a verified design
            guess = warm_guess(warm.Kp, warm.Kd, warm.wc)
            first, points = list(guess.starts), []
        raw, ev = self._attempt(problem, first, max_refinements, run)
        tried, from_solve = len(first), True
        if not _verified(raw, ev) and raw.certificate is None:
            if not guess.searched:
                guess = grid_guess(problem, self.kd_of(problem), guess_shape, k=k)
                points = list(guess.starts)
            # never report failure while an exactly feasible design is known: the start points too
            at = {p: evaluate(problem, Design(Kp=p.Kp, Kd=p.Kd, wc=p.wc), check=False) for p in guess.starts}
            run.evaluations += list(at.values())
            # restart from exactly feasible grid points first; without one, fewer restarts are worth it
            points.sort(key=lambda p: not at[p].feasible)
            budget = restarts if any(at[p].feasible for p in points) else min(restarts, 2)
            for point in points[:budget]:
                if run.out_of_time():
                    break
                raw2, ev2 = self._attempt(problem, [point], max_refinements, run)
                tried += 1
                if _verified(raw2, ev2) or _pick([ev, ev2]) == 1:
                    raw, ev = raw2, ev2
                if _verified(raw, ev):
                    break
            feasible = [e for e in run.evaluations if e.feasible]
            if not _verified(raw, ev) and feasible and not ev.feasible:
                ev, from_solve = min(feasible, key=lambda e: e.tuned_objective), False
        if check:  # the exact metrics are already computed: only the python-control route is new
            ev = dataclasses.replace(ev, check=cross_check_plants(problem, ev.design, ev.scenarios,
                                                                  ev.variants, self.diagrams()))
        info = SolverInfo(
            name=f"{raw.solver} ({self.mode})",
            return_status=raw.return_status,
            outcome=IPOPT_STATUS.get(raw.return_status, "failure"),
            iterations=raw.iterations,
            build_s=run.build_s,
            solve_s=sum(r.solve_s for r in run.raws),
            solves=len(run.raws),
            refinements=run.refinements,
            rebuilt=run.rebuilt,
        )
        return result_of(problem, self.mode, raw, ev, info, guess, from_solve=from_solve, starts_tried=tried,
                         locally_infeasible=run.locally_infeasible,
                         time_limit_s=self.time_limit_s if run.out_of_time() else None)

    def _attempt(self, problem: TuningProblem, points: list[GridPoint], max_refinements: int,
                 run: _Run) -> tuple[RawSolve, Evaluation]:
        """Solves from ``points`` with exchanges, then grid doublings while still infeasible."""
        work, refinements = problem, 0
        while True:
            nlp, built = self.nlp(work)
            run.rebuilt |= built
            before = 0.0 if built else nlp.build_s  # IPOPT, built on its first use, counts too
            contexts = [self.context(work, p) for p in points]
            # the samples with a start rule (e.g. the IAE's active zeros) are the first point's
            solved = self.solve_checked(nlp, work, [nlp.start(c) for c in contexts],
                                        max_exchanges=max_refinements - refinements,
                                        samples=nlp.start_samples(contexts[0]), deadline=run.deadline)
            run.raws += solved.solves
            run.build_s += nlp.build_s - before
            run.evaluations.append(solved.evaluation)
            run.locally_infeasible |= any(IPOPT_STATUS.get(r.return_status) == "infeasible"
                                          for r in solved.solves)
            refinements += solved.exchanges
            raw, ev = solved.raw, solved.evaluation
            if (IPOPT_STATUS.get(raw.return_status) != "solved" or ev.feasible
                    or refinements >= max_refinements or run.out_of_time()):
                break
            # nothing left to move, still infeasible: refine the whole grid (a new structure, one
            # more build)
            g = work.grid
            work = dataclasses.replace(work, grid=Grid(omega_min=g.omega_min, omega_max=g.omega_max,
                                                       points=2 * g.points))
            refinements += 1
        run.refinements += refinements
        return raw, ev


@dataclass
class _Run:
    """What one :meth:`Tuner.tune` call has done so far (mutable bookkeeping, local to the call)."""

    raws: list[RawSolve] = field(default_factory=list)
    evaluations: list[Evaluation] = field(default_factory=list)
    build_s: float = 0.0
    refinements: int = 0
    rebuilt: bool = False
    locally_infeasible: bool = False  # some solve ended in IPOPT's local infeasibility
    deadline: float = math.inf  # time.perf_counter() at which no further solve starts

    def out_of_time(self) -> bool:
        """Whether the time budget is spent."""
        return time.perf_counter() >= self.deadline


def _verified(raw: RawSolve, ev: Evaluation) -> bool:
    """A converged solve whose design the exact check accepts (the cross-check comes later)."""
    return IPOPT_STATUS.get(raw.return_status) == "solved" and ev.feasible


def _pick(evals: list[Evaluation]) -> int:
    """Best exact-feasible solve, else the least-violating one."""
    def key(i: int) -> tuple[float, float]:
        ev = evals[i]
        viol = sum(max(0.0, -r.slack) / max(abs(r.limit), 1e-12) if not math.isnan(r.slack) else 1.0
                   for r in ev.requirements if not r.soft)
        score = ev.tuned_objective
        return (0.0 if ev.feasible else 1.0 + viol, score if math.isfinite(score) else math.inf)
    return min(range(len(evals)), key=key)


def tune(
    problem: TuningProblem,
    *,
    mode: Mode = "rule",
    damping: str = "at_least",
    guess_shape: tuple[int, int] = (10, 10),
    starts: int = 1,
    max_refinements: int = 4,
    check: bool = True,
    restarts: int = RESTARTS,
    ipopt_options: dict[str, Any] | None = None,
    time_limit_s: float = TIME_LIMIT_S,
    plugin: Plugin = "sqpmethod",
) -> TuneResult:
    """Tune the PD + DOB controller of ``problem`` (``docs/formulation.md`` section 5).

    Parameters
    ----------
    problem : TuningProblem
        Plant, loads, goals, bounds, objective and grid.
    mode : {"rule", "free"}
        ``Kd`` from the damping-rule fit (``x = [K_p, w_c]``), or free
        (``x = [K_p, K_d, w_c]`` with least damping ``>= zeta`` as a constraint).
    damping : {"at_least", "equal"}
        In mode ``"free"``: least damping ``>= zeta`` or ``= zeta``.
    guess_shape : (int, int)
        Grid of the initial guess in ``(K_p, w_c)``.
    starts : int
        Number of grid points IPOPT starts from (the best result is kept).
    max_refinements : int
        Exchanges of samples plus grid doublings the exact check may ask for.
    check : bool
        Cross-check the result with python-control (``"optimal"`` needs it).
    restarts : int
        Further grid points to restart from when the first solve ends without a verified optimum.
    ipopt_options : dict, optional
        Extra IPOPT options.
    time_limit_s : float
        Wall-time budget [s] (default :data:`TIME_LIMIT_S`): no solve starts after it and IPOPT
        stops at it; the result then says so (``"feasible"`` with the best exactly feasible
        design found, else ``"solver_failure"``).
    plugin : {"sqpmethod", "ipopt"}
        The NLP solver (see :class:`Tuner`).

    Returns
    -------
    TuneResult
        Never ``"optimal"`` for a design the exact check or the cross-check rejects.
    """
    return Tuner(mode=mode, damping=damping, ipopt_options=ipopt_options, time_limit_s=time_limit_s,
                 plugin=plugin).tune(
        problem, guess_shape=guess_shape, starts=starts, max_refinements=max_refinements, check=check,
        restarts=restarts)
