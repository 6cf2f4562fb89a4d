"""Evaluate one design on a tuning problem: exact metrics per scenario and every requirement.

This is the library form of ``seaopt evaluate``; the tuner reuses it as its
exact check.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

from .check import CrossCheck, cross_check, merged
from .errors import ValidationError
from .goals.base import Goal, Sense
from .goals.context import Scenario
from .goals.requirements import Requirements
from .json_form import check_dict, json_number, scenario_dict
from .loop.controller import Design
from .loop.damping import fit_damping_rule, kd_for_damping
from .loop.data_coverage import DataCoverage, coverage
from .loop.metrics import MetricGrid, ScenarioMetrics, load_metrics, scenario_metrics
from .loop.responses import LoopSpec
from .problem import TuningProblem

if TYPE_CHECKING:  # python-control loads where it is used
    from .loop.diagram import Diagrams

__all__ = [
    "RequirementCheck",
    "PlantMetrics",
    "Evaluation",
    "plant_scenarios",
    "design_point",
    "plant_violations",
    "cross_check_plants",
    "evaluate",
    "check_requirements",
    "check_goal",
    "requirement_dict",
    "stability_check",
    "damping_fit",
    "kd_of_rule",
]

@dataclass(frozen=True)
class RequirementCheck:
    """One goal checked with the exact metrics over every scenario.

    Attributes
    ----------
    name : str
        Goal key (as in the problem file), or ``"stable"``.
    sense : {"min", "max"}
        ``value >= limit`` or ``value <= limit``.
    limit : float
        Required level.
    value : float
        Worst value over the scenarios.
    slack : float
        ``value - limit`` (min) or ``limit - value`` (max): >= 0 when it holds.
    holds : bool
        The goal holds in every scenario (nan counts as violated).
    per_scenario : tuple of float
        The value in each scenario, in the problem's load order.
    unit : str
        Unit of ``limit`` and ``value``.
    label : str
        Human label for tables.
    """

    name: str
    sense: Sense
    limit: float
    value: float
    slack: float
    holds: bool
    per_scenario: tuple[float, ...]
    unit: str
    label: str = ""
    #: the goal's normalised value (:meth:`seaopt.goals.base.Goal.normalised_value`): <= 1 means met
    normalised: float = math.nan
    #: a soft goal: an objective, reported but not required
    soft: bool = False


def check_goal(goal: Goal, scenarios: tuple[Scenario, ...]) -> RequirementCheck:
    """``goal`` checked exactly over ``scenarios``."""
    values = tuple(float(goal.exact(s)) for s in scenarios)
    worst, slack, holds = _verdict(goal, values)
    normalised = float(goal.normalised_value(worst)) if not math.isnan(worst) else math.nan
    return RequirementCheck(goal.key, goal.sense, goal.level, worst, slack, holds, values, goal.unit,
                            goal.label, normalised, goal.soft)


def _verdict(goal: Goal, values: tuple[float, ...]) -> tuple[float, float, bool]:
    """``(worst value, slack, holds)`` of ``goal`` over per-scenario ``values`` (nan never holds)."""
    worst = goal.worst(values)
    slack = goal.slack(worst)
    return worst, slack, not math.isnan(slack) and slack >= 0.0


def stability_check(scenarios: tuple[ScenarioMetrics, ...]) -> RequirementCheck:
    """Closed-loop stability of every scenario as a check (1 stable, 0 not)."""
    stable = tuple(1.0 if m.stable else 0.0 for m in scenarios)
    return RequirementCheck("stable", "min", 1.0, min(stable), min(stable) - 1.0, all(stable), stable, "-",
                            "closed-loop stability", 1.0 if all(stable) else math.inf)


def check_requirements(
    req: Requirements, scenarios: tuple[Scenario, ...]
) -> tuple[RequirementCheck, ...]:
    """Check every goal of ``req``, plus closed-loop stability, over ``scenarios``."""
    return (stability_check(tuple(s.metrics for s in scenarios)),
            *(check_goal(g, scenarios) for g in req))


@dataclass(frozen=True)
class PlantMetrics:
    """Exact metrics of a design on one plant variant, one per load of the problem.

    Attributes
    ----------
    label : str
        The variant's label (:class:`~seaopt.loop.variants.PlantVariant`).
    scenarios : tuple of ScenarioMetrics
        One per load, in the problem's order.
    """

    label: str
    scenarios: tuple[ScenarioMetrics, ...]


def plant_scenarios(problem: TuningProblem, spec: LoopSpec, design: Design,
                    grid: MetricGrid | None = None) -> tuple[Scenario, ...]:
    """``design`` on the loop ``spec`` at every load of ``problem``, with its exact metrics."""
    weight = problem.objective.weight
    metrics = load_metrics(spec, design, problem.loads, weight, grid)
    return tuple(Scenario(spec, design, ld, m) for ld, m in zip(problem.loads, metrics, strict=True))


def design_point(problem: TuningProblem, design: Design, metrics: tuple[ScenarioMetrics, ...],
                 grid: MetricGrid | None = None) -> ScenarioMetrics:
    """The metrics at ``objective.design_load``: its entry of ``metrics`` (one per load), else computed."""
    load = problem.objective.design_load
    point = next((m for m, ld in zip(metrics, problem.loads, strict=True) if ld == load), None)
    if point is None:
        point = scenario_metrics(problem.spec(), design, load, problem.objective.weight, grid)
    return point


def plant_violations(problem: TuningProblem, ev: Evaluation, plant: int) -> tuple[str, ...]:
    """The hard goals (and ``"stable"``) ``ev`` violates on one plant: 0 nominal, ``i`` the ``i``-th variant.

    Read from the requirements' ``per_scenario`` values (nominal loads first, then each variant's),
    so nothing is evaluated again.
    """
    n = len(problem.loads)
    out = []
    for r in ev.requirements:
        if r.soft:
            continue
        values = r.per_scenario[plant * n:(plant + 1) * n]
        holds = (all(v == 1.0 for v in values) if r.name == "stable"
                 else _verdict(problem.requirements.get(r.name), values)[2])
        if not holds:
            out.append(r.name)
    return tuple(out)


def cross_check_plants(
    problem: TuningProblem, design: Design, scenarios: tuple[ScenarioMetrics, ...],
    variants: tuple[PlantMetrics, ...] = (), diagrams: Diagrams | None = None,
) -> CrossCheck:
    """python-control's route on the nominal plant and on every variant, as one verdict.

    A variant's comparisons name it: ``"<label>: <metric>"``. ``diagrams``: the open block
    diagrams kept between designs (:func:`seaopt.check.cross_check`).
    """
    goals = problem.requirements.goals
    checks = [("", cross_check(problem.spec(), design, problem.loads, scenarios, goals, diagrams))]
    for spec, plant in zip(problem.variant_specs(), variants, strict=True):
        check = cross_check(spec, design, problem.loads, plant.scenarios, goals, diagrams)
        checks.append((plant.label, check))
    return merged(checks)


@dataclass(frozen=True)
class Evaluation:
    """A design evaluated on a problem with the exact metrics.

    Attributes
    ----------
    problem : str
        Problem name.
    design : Design
        The design evaluated.
    kd_source : {"given", "damping rule"}
        Where ``Kd`` came from.
    scenarios : tuple of ScenarioMetrics
        One per load of the problem, in order.
    design_point : ScenarioMetrics
        Metrics at the objective's design load.
    objective : float
        Report eq. 14 at the design load [s/rad].
    requirements : tuple of RequirementCheck
        Every active requirement and stability.
    check : CrossCheck or None
        The python-control cross-check of every scenario's metrics (``None`` if not run).
    variants : tuple of PlantMetrics
        The metrics on each plant variant of ``problem.uncertainty`` (the requirements hold over
        the nominal scenarios and these; ``per_scenario`` lists the nominal loads first, then each
        variant's).
    coverage : tuple of DataCoverage
        On a measured plant (``problem.measured``): per load, the measured band, its resolution and
        the crossings outside it; empty otherwise.
    """

    problem: str
    design: Design
    kd_source: str
    scenarios: tuple[ScenarioMetrics, ...]
    design_point: ScenarioMetrics
    objective: float
    requirements: tuple[RequirementCheck, ...]
    check: CrossCheck | None = None
    variants: tuple[PlantMetrics, ...] = ()
    #: on a measured plant: each scenario's measured band and the crossings outside it
    coverage: tuple[DataCoverage, ...] = ()

    @property
    def feasible(self) -> bool:
        """Every hard requirement (and stability) holds in every scenario."""
        return all(r.holds for r in self.requirements if not r.soft)

    @property
    def violated(self) -> tuple[str, ...]:
        """Names of the hard requirements that do not hold."""
        return tuple(r.name for r in self.requirements if not r.holds and not r.soft)

    @property
    def tuned_objective(self) -> float:
        """What ``tune`` minimises: the worst normalised soft goal, or report eq. 14 without soft goals."""
        return self.objective if not any(r.soft for r in self.requirements) else self.soft_objective

    @property
    def soft_objective(self) -> float:
        """The worst normalised value of the soft goals (``nan`` without soft goals)."""
        values = [r.normalised for r in self.requirements if r.soft]
        return max(values) if values else math.nan

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (infinities become ``"inf"``/``"-inf"``, nan becomes ``None``)."""
        return {
            "problem": self.problem,
            "design": self.design.as_dict(),
            "kd_source": self.kd_source,
            "objective": json_number(self.objective),
            "feasible": self.feasible,
            "scenarios": [scenario_dict(m) for m in self.scenarios],
            "variants": [{"label": v.label, "scenarios": [scenario_dict(m) for m in v.scenarios]}
                         for v in self.variants],
            "requirements": [requirement_dict(r) for r in self.requirements],
            "check": None if self.check is None else check_dict(self.check),
        }


def requirement_dict(r: RequirementCheck) -> dict[str, Any]:
    """JSON-ready dictionary of one requirement check."""
    return {
        "name": r.name,
        "sense": r.sense,
        "limit": json_number(r.limit),
        "value": json_number(r.value),
        "slack": json_number(r.slack),
        "holds": r.holds,
        "unit": r.unit,
        "label": r.label,
        "normalised": json_number(r.normalised),
        "soft": r.soft,
        "per_scenario": [json_number(v) for v in r.per_scenario],
    }



KdRule = Literal["fit", "exact"]


def damping_fit(problem: TuningProblem) -> Any:
    """The damping rule's polynomial fit for ``problem`` over ``[0, max(20, K_p upper bound)]``.

    The same fit :class:`seaopt.tuning.solve.Tuner` uses in mode ``"rule"``.
    """
    hi = max(20.0,
    problem.bounds.Kp[1])
    return fit_damping_rule(problem.spec().nominal, 0.0, hi, problem.damping_fit_degree,
    problem.damping_ratio)


def kd_of_rule(problem: TuningProblem, Kp: float, rule: KdRule = "fit", fit: Any = None) -> float:
    """``K_d`` [s] at ``Kp`` from the damping rule: its polynomial fit (as ``tune`` uses it) or exact."""
    if rule == "exact":
        return kd_for_damping(problem.spec().nominal, Kp, problem.damping_ratio)
    fit = fit or damping_fit(problem)
    if not fit.lo <= Kp <= fit.hi:  # a polynomial is no rule outside the range it was fitted on
        raise ValidationError(f"`design.Kp` = {Kp!r} is outside the damping-rule fit's range "
                              f"[{fit.lo:g}, {fit.hi:g}]; give K_d or use the exact rule")
    return max(float(fit(Kp)), 0.0)


def evaluate(
    problem: TuningProblem,
    design: Design | None = None,
    *,
    Kp: float | None = None,
    wc: float | None = None,
    Kd: float | None = None,
    kd_rule: KdRule = "fit",
    grid: MetricGrid | None = None,
    check: bool = True,
) -> Evaluation:
    """Exact metrics and goal checks of one design on ``problem``.

    Parameters
    ----------
    problem : TuningProblem
        The problem (plant, loads, requirements, objective weight).
    design : Design, optional
        The design (e.g. ``tune(...).design``); or give ``Kp``, ``wc`` (and ``Kd``).
    Kp : float, optional
        Proportional gain [-].
    wc : float, optional
        DOB filter cut-off [rad/s].
    Kd : float, optional
        Derivative gain [s]; by default from the damping rule at ``Kp``.
    kd_rule : {"fit", "exact"}
        Which damping rule gives a missing ``Kd``: the polynomial fit ``tune`` uses in
        mode ``"rule"`` (default, so a tuned optimum evaluates as it was tuned) or the exact rule.
    grid : MetricGrid, optional
        Bracketing grid of the exact metrics.
    check : bool
        Also recompute every goal's metric through python-control (:func:`seaopt.check.cross_check`).

    Examples
    --------
    >>> from seaopt.problem import problem_from_dict
    >>> from seaopt.loop.model import TABLE1
    >>> import dataclasses
    >>> p = problem_from_dict({"plant": dataclasses.asdict(TABLE1), "loads": {"I_l": [0.04]}})
    >>> ev = evaluate(p, Design(Kp=3.0, Kd=0.019, wc=105.4))
    >>> round(ev.scenarios[0].phase_margin_deg, 1), ev.violated, ev.check.agrees
    (84.1, ('bandwidth_min',), True)
    """
    if not isinstance(problem,
    TuningProblem):
        raise TypeError("`problem` must be a TuningProblem (see seaopt.load_problem), "
                        f"got {type(problem).__name__}")
    source = "given"
    if design is None:
        if Kp is None or wc is None:
            raise TypeError("evaluate() needs a Design or both Kp and wc")
        Design(Kp=Kp, Kd=0.0 if Kd is None else Kd, wc=wc)  # validate the user's numbers first
        if Kd is None:
            Kd = kd_of_rule(problem, Kp, kd_rule)
            source = "damping-rule fit" if kd_rule == "fit" else "damping rule"
        design = Design(Kp=Kp, Kd=Kd, wc=wc)
    elif not isinstance(design, Design):
        raise TypeError(f"`design` must be a Design, got {type(design).__name__}")
    nominal = plant_scenarios(problem, problem.spec(), design, grid)
    metrics = tuple(s.metrics for s in nominal)
    point = design_point(problem, design, metrics, grid)
    others = [plant_scenarios(problem, spec, design, grid) for spec in problem.variant_specs()]
    variants = tuple(PlantMetrics(v.label, tuple(s.metrics for s in sc))
                     for v, sc in zip(problem.uncertainty.variants, others, strict=True))
    scenarios = nominal + tuple(s for sc in others for s in sc)
    return Evaluation(
        problem=problem.name,
        design=design,
        kd_source=source,
        scenarios=metrics,
        design_point=point,
        objective=point.objective,
        requirements=check_requirements(problem.requirements, scenarios),
        check=cross_check_plants(problem, design, metrics, variants) if check else None,
        variants=variants,
        coverage=() if problem.measured is None else tuple(coverage(problem.measured, m) for m in metrics),
    )
