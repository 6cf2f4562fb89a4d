"""Random valid tuning problems for the reliability campaign (tests and ``benchmarks/campaign.py``).

A problem is drawn from the bundled catalogue (``problems/catalogue``, plus the paper's plant):
every plant parameter scaled by a factor in ``[1/3, 3]``, one to three loads around the catalogue's
range (free or with viscous friction), random goals at random levels, a loop delay in ``[0, 0.5]``
ms, and the mode ``"rule"`` or ``"free"``. :func:`run_case` tunes and evaluates it and checks the
documented contract; it never raises for a valid problem.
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

__all__ = ["Case", "Outcome", "draw_case", "run_case", "catalogue"]

#: goal key -> (low, high) of the random level
LEVELS: dict[str, tuple[float, float]] = {
    "phase_margin_deg": (20.0, 75.0), "delay_margin_s": (2e-4, 3e-3), "bandwidth_min": (5.0, 150.0),
    "effort_max_db": (6.0, 25.0), "gain_margin_db": (3.0, 20.0), "dc_gain_min": (0.5, 1.0),
    "peak_ry_max_db": (0.0, 6.0), "peak_dy_max_db": (-40.0, -10.0), "peak_ny_max_db": (0.0, 6.0),
}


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


def draw_case(rng: np.random.Generator, bases: tuple[TuningProblem, ...]) -> Case:
    """A random valid problem (:class:`~seaopt.errors.SeaoptError` if the draw is out of range)."""
    base = bases[int(rng.integers(len(bases)))]
    scale = {f: float(np.exp(rng.uniform(-math.log(3.0), math.log(3.0)))) for f in SEAParams.field_names()}
    plant = SEAParams(**{f: getattr(base.plant, f) * scale[f] for f in SEAParams.field_names()})
    d_l = 0.0 if rng.random() < 0.7 else float(rng.uniform(0.1, 5.0))
    inertias = sorted({float(np.round(np.exp(rng.uniform(math.log(0.02), math.log(10.0))), 6))
                       for _ in range(int(rng.integers(1, 4)))})
    loads = tuple(Load(I_l=i, d_l=d_l) for i in inertias)
    levels: dict[str, Any] = {k: None for k in LEVELS}
    for key in rng.choice(sorted(LEVELS), size=int(rng.integers(1, 5)), replace=False):
        lo, hi = LEVELS[str(key)]
        levels[str(key)] = float(rng.uniform(lo, hi))
    if d_l > 0.0 and rng.random() < 0.3:
        levels["effort_map"] = "loaded"
    requirements = base.requirements.replace(**levels)
    delay = 0.0 if rng.random() < 0.7 else float(rng.uniform(0.0, 5e-4))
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
        result = tune(case.problem, mode=case.mode)  # type: ignore[arg-type]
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
