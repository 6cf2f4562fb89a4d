"""Evaluate one design on a tuning problem: exact metrics per scenario and every requirement.

This is the library form of ``seaopt evaluate``; the tuner reuses it as its
exact check.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

from .check import CrossCheck, cross_check
from .loop.controller import Design
from .loop.damping import kd_for_damping
from .loop.metrics import MetricGrid, ScenarioMetrics, scenario_metrics
from .problem import TuningProblem
from .requirements import Requirements

__all__ = [
    "RequirementCheck",
    "Evaluation",
    "evaluate",
    "check_requirements",
    "REQUIREMENT_INFO",
    "scenario_dict",
    "json_ready",
    "requirement_dict",
    "check_dict",
    "json_number",
]

Sense = Literal["min", "max"]

#: name -> (metric field of ScenarioMetrics, sense, unit, label)
REQUIREMENT_INFO: dict[str, tuple[str, Sense, str, str]] = {
    "phase_margin_deg": ("phase_margin_deg", "min", "deg", "phase margin"),
    "delay_margin_s": ("delay_margin_s", "min", "s", "delay margin"),
    "bandwidth_min": ("bandwidth", "min", "rad/s", "bandwidth of H_ry"),
    "effort_max_db": ("effort_nominal_db", "max", "dB", "effort ||H_ru||_inf"),
    "gain_margin_db": ("gain_margin_db", "min", "dB", "gain margin |GM|"),
    "peak_ry_max_db": ("peak_ry_db", "max", "dB", "peak of |H_ry|"),
    "peak_dy_max_db": ("peak_dy_db", "max", "dB", "peak of |H_dy|"),
    "peak_ny_max_db": ("peak_ny_db", "max", "dB", "peak of |H_ny|"),
}


@dataclass(frozen=True)
class RequirementCheck:
    """One requirement checked with the exact metrics over every scenario.

    Attributes
    ----------
    name : str
        Requirement key (as in the problem file), or ``"stable"``.
    sense : {"min", "max"}
        ``value >= limit`` or ``value <= limit``.
    limit : float
        Required level.
    value : float
        Worst value over the scenarios.
    slack : float
        ``value - limit`` (min) or ``limit - value`` (max): >= 0 when it holds.
    holds : bool
        The requirement holds in every scenario (nan counts as violated).
    per_scenario : tuple of float
        The value in each scenario, in the problem's load order.
    unit : str
        Unit of ``limit`` and ``value``.
    """

    name: str
    sense: Sense
    limit: float
    value: float
    slack: float
    holds: bool
    per_scenario: tuple[float, ...]
    unit: str


def _metric(m: ScenarioMetrics, name: str, req: Requirements) -> float:
    field_name = REQUIREMENT_INFO[name][0]
    if name == "effort_max_db" and req.effort_map == "loaded":
        field_name = "effort_loaded_db"
    value = float(getattr(m, field_name))
    return abs(value) if name == "gain_margin_db" else value


def check_requirements(
    req: Requirements, scenarios: tuple[ScenarioMetrics, ...]
) -> tuple[RequirementCheck, ...]:
    """Check every active requirement, plus closed-loop stability, over ``scenarios``."""
    stable = tuple(1.0 if m.stable else 0.0 for m in scenarios)
    out = [RequirementCheck("stable", "min", 1.0, min(stable), min(stable) - 1.0, all(stable), stable, "-")]
    for name, limit in req.active().items():
        _, sense, unit, _ = REQUIREMENT_INFO[name]
        values = tuple(_metric(m, name, req) for m in scenarios)
        if any(math.isnan(v) for v in values):
            worst = math.nan
        else:
            worst = min(values) if sense == "min" else max(values)
        slack = worst - limit if sense == "min" else limit - worst
        holds = not math.isnan(slack) and slack >= 0.0
        out.append(RequirementCheck(name, sense, limit, worst, slack, holds, values, unit))
    return tuple(out)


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
    """

    problem: str
    design: Design
    kd_source: str
    scenarios: tuple[ScenarioMetrics, ...]
    design_point: ScenarioMetrics
    objective: float
    requirements: tuple[RequirementCheck, ...]
    check: CrossCheck | None = None

    @property
    def feasible(self) -> bool:
        """Every requirement (and stability) holds in every scenario."""
        return all(r.holds for r in self.requirements)

    @property
    def violated(self) -> tuple[str, ...]:
        """Names of the requirements that do not hold."""
        return tuple(r.name for r in self.requirements if not r.holds)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (infinities become ``"inf"``/``"-inf"``, nan becomes ``None``)."""
        return {
            "problem": self.problem,
            "design": self.design.as_dict(),
            "kd_source": self.kd_source,
            "objective": json_number(self.objective),
            "feasible": self.feasible,
            "scenarios": [scenario_dict(m) for m in self.scenarios],
            "requirements": [requirement_dict(r) for r in self.requirements],
            "check": None if self.check is None else check_dict(self.check),
        }


def check_dict(c: CrossCheck) -> dict[str, Any]:
    """JSON-ready summary of a cross-check: verdict, worst ratio and the disagreements."""
    return {
        "agrees": c.agrees,
        "max_discrepancy": json_number(c.max_discrepancy),
        "comparisons": len(c.comparisons),
        "disagreements": [
            {"metric": d.metric, "I_l": d.I_l, "seaopt": json_number(d.seaopt),
             "control": json_number(d.control), "tolerance": d.tolerance}
            for d in c.disagreements
        ],
    }


def scenario_dict(m: ScenarioMetrics) -> dict[str, Any]:
    """JSON-ready dictionary of one scenario's metrics."""
    return {
        "I_l": m.I_l,
        "d_l": m.d_l,
        "stable": m.stable,
        "origin_mode": m.stability.origin_mode,
        "spectral_abscissa": json_number(m.stability.spectral_abscissa),
        "dc_gain": json_number(m.dc_gain),
        "bandwidth": json_number(m.bandwidth),
        "w0db": json_number(m.w0db),
        "phase_margin_deg": json_number(m.phase_margin_deg),
        "delay_margin_s": json_number(m.delay_margin_s),
        "gain_margin_db": json_number(m.gain_margin_db),
        "effort_nominal_db": json_number(m.effort_nominal_db),
        "effort_loaded_db": json_number(m.effort_loaded_db),
        "peak_ry_db": json_number(m.peak_ry_db),
        "peak_dy_db": json_number(m.peak_dy_db),
        "peak_ny_db": json_number(m.peak_ny_db),
        "objective": json_number(m.objective),
        "gain_crossovers": [
            {"omega": c.omega, "phase_margin_deg": c.pm_deg, "delay_margin_s": c.dm_s} for c in m.crossovers
        ],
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
        "per_scenario": [json_number(v) for v in r.per_scenario],
    }


def json_number(x: float) -> float | str | None:
    """JSON has no inf/nan: infinities become the strings "inf"/"-inf", nan becomes null."""
    if math.isnan(x):
        return None
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return float(x)


def json_ready(obj: Any) -> Any:
    """``obj`` (nested dicts, lists, tuples) with every float through :func:`json_number`."""
    if isinstance(obj, dict):
        return {k: json_ready(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_ready(v) for v in obj]
    return json_number(obj) if isinstance(obj, float) else obj


def evaluate(
    problem: TuningProblem,
    *,
    Kp: float,
    wc: float,
    Kd: float | None = None,
    grid: MetricGrid | None = None,
    check: bool = True,
) -> Evaluation:
    """Exact metrics and requirement checks of one design on ``problem``.

    Parameters
    ----------
    problem : TuningProblem
        The problem (plant, loads, requirements, objective weight).
    Kp : float
        Proportional gain [-].
    wc : float
        DOB filter cut-off [rad/s].
    Kd : float, optional
        Derivative gain [s]; by default from the damping rule at ``Kp``.
    grid : MetricGrid, optional
        Bracketing grid of the exact metrics.
    check : bool
        Also recompute every metric through python-control (:func:`seaopt.check.cross_check`).

    Examples
    --------
    >>> from seaopt.problem import problem_from_dict
    >>> from seaopt.loop.model import TABLE1
    >>> import dataclasses
    >>> p = problem_from_dict({"plant": dataclasses.asdict(TABLE1), "loads": {"I_l": [0.04]}})
    >>> ev = evaluate(p, Kp=3.0, Kd=0.019, wc=105.4)
    >>> round(ev.scenarios[0].phase_margin_deg, 1), ev.violated, ev.check.agrees
    (84.1, ('bandwidth_min',), True)
    """
    spec = problem.spec()
    source = "given"
    Design(Kp=Kp, Kd=0.0 if Kd is None else Kd, wc=wc)  # validate the user's numbers first
    if Kd is None:
        Kd = kd_for_damping(spec.nominal, Kp, problem.damping_ratio)
        source = "damping rule"
    design = Design(Kp=Kp, Kd=Kd, wc=wc)
    weight = problem.objective.weight
    scenarios = tuple(scenario_metrics(spec, design, ld, weight, grid) for ld in problem.loads)
    design_load = problem.objective.design_load
    point = next((m for m, ld in zip(scenarios, problem.loads, strict=True) if ld == design_load), None)
    if point is None:
        point = scenario_metrics(spec, design, design_load, weight, grid)
    return Evaluation(
        problem=problem.name,
        design=design,
        kd_source=source,
        scenarios=scenarios,
        design_point=point,
        objective=point.objective,
        requirements=check_requirements(problem.requirements, scenarios),
        check=cross_check(spec, design, problem.loads, scenarios) if check else None,
    )
