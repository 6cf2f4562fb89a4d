"""``tune()``: gridded guess -> IPOPT -> exact check -> refine, with an honest result.

The solver's own verdict and seaopt's are kept apart (style.md): IPOPT's
``return_status`` is kept verbatim and normalised through :data:`IPOPT_STATUS`;
the design is then evaluated with the exact metrics and cross-checked with
python-control. The result is ``"optimal"`` only when IPOPT converged, every
requirement holds exactly in every scenario (including closed-loop stability)
and python-control agrees.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from ..check import cross_check
from ..evaluate import Evaluation, check_dict, evaluate, requirement_dict, scenario_dict
from ..loop.controller import Design
from ..loop.damping import DampingFit, fit_damping_rule, kd_for_damping
from ..loop.metrics import scenario_metrics
from ..loop.poly import polyadd, polymul
from ..problem import Grid, TuningProblem
from ..requirements import Requirements
from .exchange import refined
from .guess import GridGuess, GridPoint, grid_guess
from .nlp import EFFORT_INFEASIBLE, Mode, NLPStructure, RawSolve, TuningNLP
from .samples import Samples

__all__ = ["Status", "IPOPT_STATUS", "SolverInfo", "TuneResult", "CheckedSolve", "Tuner", "tune",
           "backed_off"]

Status = Literal["optimal", "infeasible", "solver_failure", "check_failed"]

#: IPOPT return_status -> normalised solver outcome (cvxpy's IPOPT.STATUS_MAP in spirit)
IPOPT_STATUS: dict[str, str] = {
    "Solve_Succeeded": "solved",
    "Solved_To_Acceptable_Level": "inaccurate",  # never plain success
    "Infeasible_Problem_Detected": "infeasible",
    EFFORT_INFEASIBLE: "infeasible",  # seaopt's exact effort bound, before IPOPT runs
    "Search_Direction_Becomes_Too_Small": "failure",
    "Diverging_Iterates": "failure",
    "User_Requested_Stop": "failure",
    "Feasible_Point_Found": "inaccurate",
    "Maximum_Iterations_Exceeded": "failure",
    "Restoration_Failed": "failure",
    "Error_In_Step_Computation": "failure",
    "Maximum_CpuTime_Exceeded": "failure",
    "Not_Enough_Degrees_Of_Freedom": "failure",
    "Invalid_Problem_Definition": "failure",
    "Invalid_Option": "failure",
    "Invalid_Number_Detected": "failure",
}

#: requirement levels are tightened by this fraction in the NLP so that the exact check,
#: which is strict, is not failed by IPOPT's own constraint tolerance
BACKOFF = 1e-6

#: relative tolerance of "sampled values agree with the exact ones"
AGREEMENT_RTOL = 1e-3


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
class TuneResult:
    """Result of :func:`tune`.

    Attributes
    ----------
    problem : str
        Problem name.
    mode : {"rule", "free"}
        ``Kd`` from the damping-rule fit, or free with damping as a constraint.
    status : {"optimal", "infeasible", "solver_failure", "check_failed"}
        seaopt's verdict (see the module docstring).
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
        Whether any grid point met every sampled requirement.
    evaluation : Evaluation
        Exact metrics of every scenario, every requirement, and the python-control check.
    sampled : dict of str to (float, float)
        Quantities the NLP carries as variables, as ``(sampled, exact)``.
    max_sampling_error : float
        Largest relative difference between sampled and exact values.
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

    @property
    def success(self) -> bool:
        """``status == "optimal"``: solver converged and the exact check passed."""
        return self.status == "optimal"

    @property
    def violated(self) -> tuple[str, ...]:
        """Requirements the returned design violates (exact)."""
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
            "scenarios": [scenario_dict(m) for m in ev.scenarios],
            "requirements": [requirement_dict(r) for r in ev.requirements],
        }


def backed_off(problem: TuningProblem) -> TuningProblem:
    """``problem`` with every requirement level tightened by :data:`BACKOFF` (relative).

    The NLP is solved at these levels so that a solution on a constraint boundary
    still meets the original level in the exact check.
    """
    return dataclasses.replace(problem, requirements=_backed_off(problem.requirements))


def _backed_off(req: Requirements) -> Requirements:
    """Levels tightened by :data:`BACKOFF` (relative) in the direction of feasibility."""
    changes: dict[str, Any] = {}
    for name, level in req.active().items():
        maximum = name.endswith("_max_db")
        step = BACKOFF * max(abs(level), 1e-9)
        changes[name] = level - step if maximum else level + step
    return dataclasses.replace(req, **changes)


def _cubic_factors(spec: Any, Kp: float, Kd: float) -> tuple[float, float, float]:
    """``(omega_n, zeta, p)`` of the nominal PD cubic: the least-damped pair and the real pole."""
    nom = spec.nominal
    chi = np.asarray(polyadd(list(nom.den), polymul(list(nom.torque_num), [Kd, Kp])), dtype=float)
    roots = np.roots(chi)
    order = np.argsort(np.abs(roots.imag) < 1e-9 * np.abs(roots))  # complex pair first
    pair, real = roots[order[:2]], roots[order[2]]
    wn = math.sqrt(abs(pair[0] * pair[1]))
    return wn, float(-(pair[0] + pair[1]).real / (2.0 * wn)), float(-real.real)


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
        Where the parametric samples ended (``None``: never moved).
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

    Attributes
    ----------
    builds : int
        NLPs built so far (a re-solve with new loads, levels, weights or bounds adds none).
    """

    def __init__(
        self, mode: Mode = "rule", damping: str = "at_least", ipopt_options: dict[str, Any] | None = None
    ) -> None:
        if mode not in ("rule", "free"):
            raise ValueError(f"mode must be 'rule' or 'free', got {mode!r}")
        self.mode: Mode = mode
        self.damping = damping
        self.ipopt_options = dict(ipopt_options or {})
        self.builds = 0
        self._nlps: dict[Any, TuningNLP] = {}
        self._fits: dict[Any, DampingFit] = {}

    def fit(self, problem: TuningProblem) -> DampingFit:
        """The damping-rule fit for ``problem``'s plant over ``[0, max(20, Kp_max)]`` (cached)."""
        hi = max(20.0, problem.bounds.Kp[1])
        key = (problem.plant, hi, problem.damping_fit_degree, problem.damping_ratio)
        if key not in self._fits:
            self._fits[key] = fit_damping_rule(
                problem.spec().nominal, 0.0, hi, problem.damping_fit_degree, problem.damping_ratio
            )
        return self._fits[key]

    def nlp(self, problem: TuningProblem) -> tuple[TuningNLP, bool]:
        """The NLP for ``problem``'s structure, and whether it had to be built now."""
        fit = self.fit(problem) if self.mode == "rule" else None
        structure = NLPStructure.of(problem, self.mode, self.damping)
        key = (problem.plant, problem.filt, structure, None if fit is None else fit.coef)
        built = key not in self._nlps
        if built:
            self._nlps[key] = TuningNLP(problem, self.mode, fit, self.damping, self.ipopt_options)
            self.builds += 1
        return self._nlps[key], built

    def kd_of(self, problem: TuningProblem) -> Any:
        """``K_d`` as a function of ``K_p`` arrays: the fit (mode "rule") or the exact rule."""
        if self.mode == "rule":
            return self.fit(problem)
        nominal, zeta = problem.spec().nominal, problem.damping_ratio
        return np.vectorize(lambda kp: kd_for_damping(nominal, float(kp), zeta))

    def start(self, nlp: TuningNLP, problem: TuningProblem, p: GridPoint) -> np.ndarray:
        """Decision vector of ``nlp`` at grid point ``p``, crossovers from the exact metrics."""
        spec = problem.spec()
        d = Design(Kp=p.Kp, Kd=p.Kd, wc=p.wc)
        w = problem.objective.weight
        omega_g = []
        for load in problem.loads:
            m = scenario_metrics(spec, d, load, w)
            omega_g.append(m.crossovers[-1].omega if m.crossovers else 1.0)
        dm = scenario_metrics(spec, d, problem.objective.design_load, w)
        wb = dm.bandwidth if math.isfinite(dm.bandwidth) else 10.0
        w0 = dm.w0db if math.isfinite(dm.w0db) else 10.0
        cubic = _cubic_factors(spec, p.Kp, p.Kd) if self.mode == "free" else None
        return nlp.start(p.Kp, p.Kd, p.wc, omega_g, wb, w0, cubic)

    def solve_checked(
        self, nlp: TuningNLP, problem: TuningProblem, starts: list[np.ndarray], *, max_exchanges: int = 4,
        samples: Samples | None = None,
    ) -> CheckedSolve:
        """Solve ``problem`` on the built ``nlp`` from each of ``starts``, then exchange samples.

        The best solve is checked with the exact metrics; where they find a peak or dip
        between the NLP's samples (:func:`seaopt.tuning.exchange.refined`), samples move there (a
        parameter change, no rebuild) and the NLP re-solves from the last solution, up to
        ``max_exchanges`` times. No python-control cross-check (see :meth:`tune`).
        """
        backed = backed_off(problem)
        solves: list[RawSolve] = []
        for exchanges in range(max_exchanges + 1):  # noqa: B007 - reported after the loop
            step = [nlp.solve(x0, backed, samples) for x0 in starts]
            solves += step
            evals = [evaluate(problem, Kp=r.Kp, Kd=max(r.Kd, 0.0), wc=r.wc, check=False) for r in step]
            best = _pick(step, evals)
            raw, ev = step[best], evals[best]
            solved = IPOPT_STATUS.get(raw.return_status) == "solved"
            moved = refined(nlp, problem, raw, ev, samples) if solved else None
            if moved is None:
                break
            samples, starts = moved, [raw.x]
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
    ) -> TuneResult:
        """Solve ``problem``: guess, IPOPT, exact check, refine. See :func:`tune`."""
        t_build = 0.0
        rebuilt = False
        guess = grid_guess(problem, self.kd_of(problem), guess_shape, k=starts)
        work = problem
        raws: list[RawSolve] = []
        refinements = 0
        while True:
            nlp, built = self.nlp(work)
            rebuilt |= built
            t_build += nlp.build_s if built else 0.0
            solved = self.solve_checked(nlp, work, [self.start(nlp, work, p) for p in guess.starts],
                                        max_exchanges=max_refinements - refinements)
            raws += solved.solves
            refinements += solved.exchanges
            raw, ev = solved.raw, solved.evaluation
            if (IPOPT_STATUS.get(raw.return_status) != "solved" or ev.feasible
                    or refinements >= max_refinements):
                break
            # nothing left to move, still infeasible: refine the whole grid (a new structure, one
            # more build)
            g = work.grid
            work = dataclasses.replace(work, grid=Grid(omega_min=g.omega_min, omega_max=g.omega_max,
                                                       points=2 * g.points))
            refinements += 1
        if check:  # the exact metrics are already computed: only the python-control route is new
            ev = dataclasses.replace(ev, check=cross_check(problem.spec(), ev.design, problem.loads,
                                                           ev.scenarios))
        info = SolverInfo(
            name=f"ipopt ({self.mode})",
            return_status=raw.return_status,
            outcome=IPOPT_STATUS.get(raw.return_status, "failure"),
            iterations=raw.iterations,
            build_s=t_build,
            solve_s=sum(r.solve_s for r in raws),
            solves=len(raws),
            refinements=refinements,
            rebuilt=rebuilt,
        )
        return _result(problem, self.mode, raw, ev, info, guess)


def _pick(raws: list[RawSolve], evals: list[Evaluation]) -> int:
    """Best exact-feasible solve, else the least-violating one."""
    def key(i: int) -> tuple[float, float]:
        ev = evals[i]
        viol = sum(max(0.0, -r.slack) / max(abs(r.limit), 1e-12) if not math.isnan(r.slack) else 1.0
                   for r in ev.requirements)
        return (0.0 if ev.feasible else 1.0 + viol, ev.objective if math.isfinite(ev.objective) else math.inf)
    return min(range(len(raws)), key=key)


def _result(
    problem: TuningProblem, mode: str, raw: RawSolve, ev: Evaluation, info: SolverInfo, guess: GridGuess
) -> TuneResult:
    dp = ev.design_point
    sampled = {"bandwidth": (raw.omega_b, dp.bandwidth), "w0db": (raw.omega_0, dp.w0db)}
    errors = [abs(a - b) / abs(b) if math.isfinite(b) and b != 0 else math.inf for a, b in sampled.values()]
    max_err = max(errors)
    outcome = info.outcome
    if outcome == "infeasible" or (not ev.feasible and outcome != "solved" and not guess.feasible):
        status: Status = "infeasible"
        message = ("no design meets the requirements; least-violating design found violates: "
                   + ", ".join(ev.violated))
    elif outcome != "solved":
        status = "solver_failure"
        message = f"IPOPT stopped with {raw.return_status}"
    elif not ev.feasible:
        status = "check_failed"
        message = "IPOPT converged but the exact check finds violated: " + ", ".join(ev.violated)
    elif ev.check is not None and not ev.check.agrees:
        status = "check_failed"
        message = "python-control disagrees on: " + ", ".join(
            sorted({c.metric for c in ev.check.disagreements}))
    elif max_err > AGREEMENT_RTOL:
        status = "check_failed"
        message = f"sampled and exact values differ by {max_err:.2g} (relative)"
    else:
        status = "optimal"
        message = "IPOPT converged; every requirement holds exactly in every scenario"
    ev = dataclasses.replace(ev, kd_source="damping-rule fit" if mode == "rule" else "decision variable")
    return TuneResult(
        problem=problem.name, mode=mode, status=status, message=message, design=ev.design,
        objective=ev.objective, solver=info, initial_guess=guess.best, guess_feasible=guess.feasible,
        evaluation=ev, sampled=sampled, max_sampling_error=max_err,
    )


def tune(problem: TuningProblem, *, mode: Mode = "rule", **kwargs: Any) -> TuneResult:
    """Tune the PD + DOB controller of ``problem`` (formulation.md section 5).

    Parameters
    ----------
    problem : TuningProblem
        Plant, loads, requirements, bounds, objective and grid.
    mode : {"rule", "free"}
        ``Kd`` from the damping-rule fit (``x = [K_p, w_c]``), or free
        (``x = [K_p, K_d, w_c]`` with least damping ``>= zeta`` as a constraint).
    **kwargs
        ``guess_shape`` (10, 10), ``starts`` (1), ``max_refinements`` (4), ``check`` (True):
        see :meth:`Tuner.tune`.

    Returns
    -------
    TuneResult
        Never ``"optimal"`` for a design the exact check rejects.
    """
    return Tuner(mode=mode).tune(problem, **kwargs)
