"""Random valid tuning problems for the reliability campaign (tests and ``benchmarks/campaign.py``).

A problem is drawn from the bundled catalogue (``problems/catalogue``, plus the paper's plant):
every plant parameter scaled by a factor in ``[1/3, 3]``, one to three loads around the catalogue's
range (free or with viscous friction), random goals at random levels, a loop delay in ``[0, 0.5]``
ms, and the mode ``"rule"`` or ``"free"``. Two families of goals: the report's (:data:`LEVELS`)
and the wider vocabulary of sensitivity, disk-margin, passivity, pole and step goals
(:data:`VOCABULARY`; pole and step goals draw no loop delay, which they refuse).
:func:`run_case` tunes (within :data:`TIME_LIMIT_S`) and evaluates it and checks the documented
contract; it never raises for a valid problem.
"""

from __future__ import annotations

import dataclasses
import math
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .errors import SeaoptError
from .evaluate import evaluate
from .loop.model import Load, SEAParams
from .problem import TuningProblem, load_problem
from .tuning.solve import tune
from .tuning.status import INFEASIBLE, OPTIMAL, STATUSES

__all__ = ["Case", "Outcome", "draw_case", "run_case", "catalogue", "LEVELS", "VOCABULARY", "FAMILIES",
           "TIME_LIMIT_S"]

#: the report's goals: key -> (low, high) of the random level
LEVELS: dict[str, tuple[float, float]] = {
    "phase_margin_deg": (20.0, 75.0), "delay_margin_s": (2e-4, 3e-3), "bandwidth_min": (5.0, 150.0),
    "effort_max_db": (6.0, 25.0), "gain_margin_db": (3.0, 20.0), "dc_gain_min": (0.5, 1.0),
    "peak_ry_max_db": (0.0, 6.0), "peak_dy_max_db": (-40.0, -10.0), "peak_ny_max_db": (0.0, 6.0),
}
#: the wider vocabulary (with two of the report's goals, so families mix): key -> (low, high)
VOCABULARY: dict[str, tuple[float, float]] = {
    "sensitivity_peak_max_db": (1.0, 10.0), "complementary_peak_max_db": (0.5, 6.0),
    "noise_effort_peak_max_db": (10.0, 70.0), "disk_margin_min": (0.2, 1.5), "passive": (0.0, 0.1),
    "damping_min": (0.1, 0.8), "decay_rate_min": (0.05, 30.0), "overshoot_max_pct": (2.0, 30.0),
    "rise_time_max_s": (1e-3, 0.1), "settling_time_max_s": (0.05, 5.0),
    "disturbance_recovery_max_s": (0.05, 5.0), "phase_margin_deg": (20.0, 75.0),
    "bandwidth_min": (5.0, 150.0),
}
#: family name -> its goals
FAMILIES = {"report": LEVELS, "vocabulary": VOCABULARY}
#: goals that refuse a loop delay (no characteristic polynomial, no step response of finite order)
NO_DELAY = ("damping_min", "decay_rate_min", "overshoot_max_pct", "rise_time_max_s", "settling_time_max_s",
            "disturbance_recovery_max_s")
#: wall-time budget of one tune of the campaign [s]: longer counts as what it is (a time-limit status)
TIME_LIMIT_S = 120.0


def catalogue(root: str | Path) -> tuple[TuningProblem, ...]:
    """The bundled problems the campaign perturbs (``problems/paper.toml`` and the catalogue)."""
    base = Path(root)
    files = [base / "paper.toml", *sorted((base / "catalogue").glob("*.toml"))]
    return tuple(load_problem(f) for f in files)


@dataclass(frozen=True)
class Case:
    """One random problem and how to tune it."""

    problem: TuningProblem
    mode: str


def draw_case(rng: np.random.Generator, bases: tuple[TuningProblem, ...],
              goals: dict[str, tuple[float, float]] = LEVELS) -> Case:
    """A random valid problem with one to four of ``goals``.

    Raises :class:`~seaopt.errors.SeaoptError` if the draw is out of range. The default family
    draws what it always drew, so a seed keeps naming one problem.
    """
    base = bases[int(rng.integers(len(bases)))]
    scale = {f: float(np.exp(rng.uniform(-math.log(3.0), math.log(3.0)))) for f in SEAParams.field_names()}
    plant = SEAParams(**{f: getattr(base.plant, f) * scale[f] for f in SEAParams.field_names()})
    d_l = 0.0 if rng.random() < 0.7 else float(rng.uniform(0.1, 5.0))
    inertias = sorted({float(np.round(np.exp(rng.uniform(math.log(0.02), math.log(10.0))), 6))
                       for _ in range(int(rng.integers(1, 4)))})
    loads = tuple(Load(I_l=i, d_l=d_l) for i in inertias)
    levels: dict[str, Any] = {k: None for k in {*LEVELS, *goals}}
    for key in rng.choice(sorted(goals), size=int(rng.integers(1, 5)), replace=False):
        lo, hi = goals[str(key)]
        levels[str(key)] = float(rng.uniform(lo, hi))
    if d_l > 0.0 and rng.random() < 0.3:
        levels["effort_map"] = "loaded"
    if goals is not LEVELS and levels.get("passive") is not None:
        levels["passive_above"] = float(np.exp(rng.uniform(math.log(100.0), math.log(3000.0))))
    requirements = base.requirements.replace(**levels)
    delay = 0.0 if rng.random() < 0.7 else float(rng.uniform(0.0, 5e-4))
    if any(levels.get(k) is not None for k in NO_DELAY):
        delay = 0.0
    problem = dataclasses.replace(
        base, name=f"{base.name}_random", plant=plant, loads=loads, requirements=requirements,
        loop_delay_s=delay, objective=dataclasses.replace(base.objective, design_load=loads[0]))
    return Case(problem=problem, mode="free" if rng.random() < 0.2 else "rule")


@dataclass(frozen=True)
class Outcome:
    """What one case gave: the status, and every broken promise (empty when the contract held)."""

    status: str
    message: str
    broken: tuple[str, ...]


def run_case(case: Case) -> Outcome:
    """Tune and evaluate ``case``; record any break of the contract (a traceback is one)."""
    try:
        result = tune(case.problem, mode=case.mode, time_limit_s=TIME_LIMIT_S)  # type: ignore[arg-type]
        ev = evaluate(case.problem, result.design)
    except SeaoptError as err:
        return Outcome("rejected", str(err), ())
    except Exception:  # noqa: BLE001 - the campaign's job is to record what escapes
        return Outcome("traceback", traceback.format_exc(limit=3), ("traceback",))
    broken = []
    if result.status not in STATUSES:
        broken.append(f"status {result.status!r} not in the vocabulary")
    if result.status == OPTIMAL:
        if not result.evaluation.feasible:
            broken.append("optimal but exactly infeasible")
        if result.evaluation.check is None or not result.evaluation.check.agrees:
            broken.append("optimal but python-control disagrees")
        if not all(m.stable for m in result.evaluation.scenarios):
            broken.append("optimal but unstable")
        if not ev.feasible:
            broken.append("optimal, but evaluate(problem, design) finds it infeasible")
    if result.status == INFEASIBLE and not result.message:
        broken.append("infeasible without a reason")
    if result.status == INFEASIBLE and result.evaluation.feasible:
        broken.append("infeasible while the design returned is feasible")
    if not result.message:
        broken.append("no message")
    return Outcome(result.status, result.message, tuple(broken))
