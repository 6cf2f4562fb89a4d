"""Robust tuning over a parameter box: tune on scenarios, search the box, add the worst, re-tune.

systune's robust loop, on seaopt's exact metrics (:func:`robust_tune`):

1. Scenarios: the nominal plant and the problem's fixed variants, plus every corner of the box
   when there are at most :data:`MAX_CORNERS` (a box of more parameters starts without them).
2. Tune on the scenarios (:meth:`seaopt.tuning.solve.Tuner.tune`; every goal on every plant and
   load, in the NLP and in the exact check).
3. Search the box for the worst point of every hard goal at the tuned design
   (:func:`seaopt.robust.worst_case.worst_case`, exact metrics on every load).
4. No point violates a hard goal: done. Otherwise add the worst point of each violated goal as a
   variant and go to 2, starting IPOPT from the last design (the grid is searched only if that
   solve ends unverified; the variants are constants of the NLP's maps, so each round builds a
   new one).

It ends ``robust`` (the search found no violating point and the last tune was ``optimal``),
``not_robust`` (rounds used up with a violating point left), or with the tune's own status when a
tune on the scenarios is not ``optimal`` (``infeasible`` on a subset of the box is evidence for the
whole box). A Monte-Carlo validation over the box (seeded) follows every ending with a design.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..loop.variants import ParameterBox, PlantVariant
from ..problem import TuningProblem
from ..problem.uncertainty import MAX_VARIANTS
from ..tuning.result import TuneResult
from ..tuning.solve import Tuner
from .worst_case import MonteCarlo, WorstCase, monte_carlo, worst_case

__all__ = ["RobustRound", "RobustResult", "robust_tune", "MAX_CORNERS", "ROBUST_STATUSES"]

#: box corners the first round tunes on at most (2^3: up to three uncertain parameters)
MAX_CORNERS = 8
#: how :func:`robust_tune` ends (besides a tune's own non-optimal status)
ROBUST_STATUSES = ("robust", "not_robust")


@dataclass(frozen=True)
class RobustRound:
    """One round: a tune on the scenarios so far and the box searched at its design.

    Attributes
    ----------
    plants : int
        Plants tuned on (the nominal one and the variants).
    result : TuneResult
        The tune.
    worst : WorstCase or None
        The search at its design (``None``: the tune found no design to search at).
    added : tuple of PlantVariant
        The worst points added for the next round.
    seconds : float
        Wall time of the round [s] (build, tune, search).
    """

    plants: int
    result: TuneResult
    worst: WorstCase | None
    added: tuple[PlantVariant, ...]
    seconds: float


@dataclass(frozen=True)
class RobustResult:
    """What :func:`robust_tune` found.

    Attributes
    ----------
    status : str
        ``"robust"``, ``"not_robust"`` or the last tune's status when it was not ``"optimal"``.
    message : str
        Why.
    result : TuneResult
        The last tune (its problem holds every variant added).
    problem : TuningProblem
        That problem.
    rounds : tuple of RobustRound
        Every round, in order.
    monte_carlo : MonteCarlo or None
        The validation over the box at the last design.
    """

    status: str
    message: str
    result: TuneResult
    problem: TuningProblem
    rounds: tuple[RobustRound, ...]
    monte_carlo: MonteCarlo | None

    @property
    def worst(self) -> WorstCase | None:
        """The last round's search of the box."""
        return self.rounds[-1].worst

    @property
    def seconds(self) -> float:
        """Wall time of every round [s] (the Monte-Carlo validation not included)."""
        return sum(r.seconds for r in self.rounds)


def corner_variants(box: ParameterBox) -> tuple[PlantVariant, ...]:
    """Every corner of ``box`` as a variant (none when there are more than :data:`MAX_CORNERS`)."""
    corners = box.corners()
    if corners.shape[0] > MAX_CORNERS:
        return ()
    return tuple(box.variant(c, "corner " + _point_text(box, c)) for c in corners)


def robust_tune(problem: TuningProblem, *, tuner: Tuner | None = None,
                progress: Callable[[str], None] | None = None) -> RobustResult:
    """Tune ``problem`` so that its hard goals hold over its whole ``uncertainty.box``.

    Parameters
    ----------
    problem : TuningProblem
        A problem with ``uncertainty.box`` set.
    tuner : Tuner, optional
        The tuner of every round (default: ``Tuner()``).
    progress : callable, optional
        Told what each round does (one line each).

    Returns
    -------
    RobustResult
        Status, the last tune, every round and the Monte-Carlo validation.
    """
    unc = problem.uncertainty
    box = unc.box
    if box is None:
        raise ValueError("robust_tune needs `uncertainty` with a box (relative, absolute or I_g ranges)")
    tuner = tuner or Tuner()
    say = progress or (lambda _: None)
    work = dataclasses.replace(problem, uncertainty=unc.with_variants(corner_variants(box)))
    rounds: list[RobustRound] = []
    status, message = "not_robust", ""
    warm = None
    for k in range(1, unc.rounds + 1):
        t0 = time.perf_counter()
        plants = 1 + len(work.uncertainty.variants)
        say(f"robust round {k}: tune on {plants} plants x {len(work.loads)} loads ...")
        result = tuner.tune(work, warm=warm)  # from the last round's design (the grid if that fails)
        if result.status != "optimal":
            rounds.append(RobustRound(plants, result, None, (), time.perf_counter() - t0))
            status = result.status
            message = (f"round {k}: the tune on {plants} plants of the box ended {result.status}: "
                       f"{result.message}")
            break
        d = result.design
        say(f"robust round {k}: search the box at K_p = {d.Kp:.4g}, w_c = {d.wc:.4g} rad/s ...")
        found = worst_case(problem, result.design, box)
        added = _new_worst(found, work.uncertainty.variants)
        rounds.append(RobustRound(plants, result, found, added, time.perf_counter() - t0))
        if not found.violated:
            status = "robust"
            message = f"every hard goal holds at the worst point found in the box, after {k} round(s)"
            break
        if not added or plants + len(added) > 1 + MAX_VARIANTS:
            message = "the worst points found are already scenarios, or no room is left for more"
            break
        work = dataclasses.replace(work, uncertainty=work.uncertainty.with_variants(added))
        warm = result.design
    else:
        message = f"a hard goal is still violated somewhere in the box after {unc.rounds} rounds"
    last = rounds[-1].result
    mc = None
    if last.status in ("optimal", "feasible"):  # a design that meets the goals on its scenarios
        say(f"Monte-Carlo validation: {unc.samples} samples of the box (seed {unc.seed}) ...")
        mc = monte_carlo(problem, last.design, box, unc.samples, unc.seed)
    return RobustResult(status, message, last, work, tuple(rounds), mc)


def _new_worst(found: WorstCase, have: tuple[PlantVariant, ...]) -> tuple[PlantVariant, ...]:
    """The worst variant of each violated goal, once each, that is not a scenario already."""
    out: list[PlantVariant] = []
    known = {(v.plant, v.I_g) for v in have}
    for g in found.violated:
        key = (g.variant.plant, g.variant.I_g)
        if key not in known:
            known.add(key)
            out.append(dataclasses.replace(g.variant, label=f"worst {g.goal}: {g.variant.label}"))
    return tuple(out)


def _point_text(box: ParameterBox, point: np.ndarray) -> str:
    return ", ".join(f"{n} = {v:.4g}" for n, v in zip(box.names, point, strict=True))
