"""Where the exact check tells a built NLP to sample next (the exchange step of semi-infinite programming).

A sampled constraint can hold at every sample and fail between them. The exact
metrics say where. Moving a few of the NLP's movable samples
(:class:`~seaopt.goals.sampling.Samples`) there and re-solving from the last solution
removes that gap without rebuilding the NLP; :meth:`seaopt.tuning.solve.Tuner.tune`
repeats this until the exact check has nothing left to move. Each goal moves its own
samples (:meth:`seaopt.goals.base.Goal.exchange`); the objective's first-crossing band
is moved here.

A bandwidth dip matters most where the first crossing of ``|H_ry|`` jumps with
the design: for the report's plant at ``w_c`` of about 12 rad/s, ``|H_ry|`` has a
shallow dip near ``w_c`` whose bottom passes through half power, and the first
crossing falls from hundreds of rad/s to about 11 rad/s. An objective that
rewards bandwidth drives the design to the edge where the dip touches half
power, and with 12 band samples the dip sits between two of them.
"""

from __future__ import annotations

import numpy as np

from ..evaluate import Evaluation, plant_violations
from ..goals.bandwidth import dip_bottom
from ..goals.context import ExchangeContext
from ..goals.sampling import Samples, moved
from ..loop.metrics import ScenarioMetrics
from ..loop.responses import LoopSpec
from ..problem import TuningProblem
from .nlp import RawSolve, TuningNLP

__all__ = ["refined", "restarted", "CROSSING_RTOL"]

#: the NLP's first crossing counts as the exact one within this relative tolerance
CROSSING_RTOL = 1e-6


def refined(
    nlp: TuningNLP, problem: TuningProblem, raw: RawSolve, ev: Evaluation, samples: Samples | None = None
) -> Samples | None:
    """``samples`` moved onto what the exact check found between them, or ``None`` if nothing.

    Parameters
    ----------
    nlp : TuningNLP
        The NLP ``raw`` came from.
    problem : TuningProblem
        The problem as stated (not backed off).
    raw : RawSolve
        The solve (its ``omega_b`` is the NLP's first crossing at the design load).
    ev : Evaluation
        Exact metrics of ``raw``'s design on ``problem``.
    samples : Samples, optional
        The samples ``raw`` was solved with (default: the NLP's defaults).

    Returns
    -------
    Samples or None
        New samples, or ``None`` when the exact check found nothing the samples could catch
        (then only a finer grid, i.e. a new structure, can help).
    """
    current = nlp.full_samples(samples)
    spec, design = problem.spec(), ev.design
    x = ExchangeContext(spec=spec, design=design, loads=problem.loads,
                        design_load=problem.objective.design_load, scenarios=ev.scenarios,
                        violated=ev.violated, samples=current, state=nlp.builder.state)
    if ev.design_point.bandwidth < raw.omega_b * (1.0 - CROSSING_RTOL):
        # |H_ry| at the design load dips through half power below the NLP's first crossing
        dip = dip_bottom(spec, design, x.design_load, raw.omega_b)
        if dip is not None:
            x.move("objective:band", moved(current["objective:band"], dip / raw.omega_b, 0.99))
    for goal in problem.requirements:
        goal.exchange(x)
    samples = x.samples
    for i, (spec, plant) in enumerate(zip(problem.variant_specs(), ev.variants, strict=True), start=1):
        samples = _plant_exchange(nlp, problem, ev, samples, i, spec, plant.scenarios)
    same = all(np.array_equal(samples[name], current[name]) for name in current.values)
    return None if same else samples


def restarted(nlp: TuningNLP, x: np.ndarray, before: Samples | None, after: Samples) -> np.ndarray:
    """``x`` with every variable that follows a sample the exchange moved restarted at its log.

    A variable registered with ``follows`` (:meth:`seaopt.goals.context.RowBuilder.variable`) is
    put at the log of the entries of its sample that differ between ``before`` (``None``: the
    defaults) and ``after``; its other entries, and every other variable, stay where ``x`` has them.
    """
    old = nlp.full_samples(before)
    x = np.array(x, dtype=float)
    for blk in nlp.builder.variables:
        if blk.follows is None:
            continue
        new = np.asarray(after[blk.follows], dtype=float).ravel(order="F")
        changed = new != np.asarray(old[blk.follows], dtype=float).ravel(order="F")
        x[blk.index] = np.where(changed, np.log(np.where(changed, new, 1.0)), x[blk.index])
    return x


def _plant_exchange(nlp: TuningNLP, problem: TuningProblem, ev: Evaluation, samples: Samples, plant: int,
                    spec: LoopSpec, scenarios: tuple[ScenarioMetrics, ...]) -> Samples:
    """The goals' exchange on one plant variant: its own samples (``plant<i>/...``), its own metrics."""
    prefix = f"plant{plant}/"
    own = Samples({name[len(prefix):]: v for name, v in samples.values.items() if name.startswith(prefix)})
    violated = plant_violations(problem, ev, plant)
    x = ExchangeContext(spec=spec, design=ev.design, loads=problem.loads,
                        design_load=problem.objective.design_load, scenarios=scenarios, violated=violated,
                        samples=own, state=nlp.plant_states[plant - 1], plant=plant)
    for goal in problem.requirements:
        if goal.per_scenario:
            goal.exchange(x)
    return Samples({**samples.values, **{prefix + name: v for name, v in x.samples.values.items()}})
