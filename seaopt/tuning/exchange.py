"""Where the exact check tells a built NLP to sample next (the exchange step of semi-infinite programming).

A sampled constraint can hold at every sample and fail between them. The exact
metrics say where: the peak of the nominal effort between grid points, or a dip
of ``|H_ry|`` below half power between the samples of a bandwidth band. Moving a
few of the NLP's parametric samples (:class:`~seaopt.tuning.samples.Samples`) there and
re-solving from the last solution removes that gap without rebuilding the NLP;
:meth:`seaopt.tuning.solve.Tuner.tune` repeats this until the exact check has nothing
left to move.

A bandwidth dip matters most where the first crossing of ``|H_ry|`` jumps with
the design: for the report's plant at ``w_c`` of about 12 rad/s, ``|H_ry|`` has a
shallow dip near ``w_c`` whose bottom passes through half power, and the first
crossing falls from hundreds of rad/s to about 11 rad/s. An objective that
rewards bandwidth drives the design to the edge where the dip touches half
power, and with 12 band samples the dip sits between two of them.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import minimize_scalar

from ..evaluate import Evaluation
from ..loop.controller import Design
from ..loop.metrics import MetricGrid, crossings, peak
from ..loop.model import Load
from ..loop.responses import LoopSpec, dc_value, response_function
from ..problem import TuningProblem
from .nlp import RawSolve, TuningNLP
from .samples import N_REFINE, Samples

__all__ = ["refined", "effort_peak", "dip_bottom"]

#: relative spacing of the samples placed around an exact dip or peak
SPREAD = 0.005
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
        New samples (those of ``samples`` where nothing was found), or ``None`` when the
        exact check found nothing the samples could catch (then only a finer grid, i.e.
        a new structure, can help).
    """
    current = nlp.full_samples(samples)
    assert current.effort is not None and current.first is not None and current.minimum is not None
    spec = problem.spec()
    design = ev.design
    effort, first, minimum = current.effort, current.first, current.minimum.copy()
    if ("effort_max_db" in ev.violated and problem.requirements.effort_map == "nominal"
            and nlp.effort_rule is None):
        # the nominal effort peaks between grid points: sample around the exact peak
        effort = effort_peak(spec, design) * np.geomspace(0.97, 1.03, N_REFINE)
    design_load = problem.objective.design_load
    if ev.design_point.bandwidth < raw.omega_b * (1.0 - CROSSING_RTOL):
        # |H_ry| at the design load dips through half power below the NLP's first crossing
        dip = dip_bottom(spec, design, design_load, raw.omega_b)
        if dip is not None:
            first = _moved(first, dip / raw.omega_b, 0.99)
    level = problem.requirements.active().get("bandwidth_min")
    if level is not None:
        for i, (load, m) in enumerate(zip(problem.loads, ev.scenarios, strict=True)):
            if load != design_load and m.bandwidth < level:  # the design load's rows are freed
                dip = dip_bottom(spec, design, load, level)
                if dip is not None:
                    minimum[i] = _moved(minimum[i], dip / level, 1.0)
    new = Samples(effort=effort, first=first, minimum=minimum)
    same = (np.array_equal(a, b) for a, b in ((effort, current.effort), (first, current.first),
                                               (minimum, current.minimum)))
    return None if all(same) else new


def _moved(ratios: np.ndarray, at: float, upper: float) -> np.ndarray:
    """``ratios`` with the three nearest to ``at`` (in log) replaced by ``at`` and its neighbours."""
    new = np.clip(at * np.array([1.0 - SPREAD, 1.0, 1.0 + SPREAD]), ratios.min(), upper)
    keep = np.argsort(np.abs(np.log(ratios / at)))[new.size:]
    return np.sort(np.concatenate([ratios[keep], new]))


def dip_bottom(spec: LoopSpec, design: Design, load: Load, below: float) -> float | None:
    """Bottom [rad/s] of the first dip of ``|H_ry|`` through half power, if it recovers below ``below``.

    The dip runs from the first crossing (down through ``|H_ry(0)| / sqrt(2)``) to the
    next (back up); both are root-found (:func:`seaopt.loop.metrics.crossings`) and the
    bottom is a bounded search between them. ``None`` when ``|H_ry|`` does not come
    back above half power below ``below``: then no sample can be missing there.
    """
    half = 0.5 * abs(dc_value(spec, "H_ry", design, load)) ** 2
    h_ry = response_function(spec, "H_ry", design, load)

    def excess(w: np.ndarray) -> np.ndarray:
        return np.abs(h_ry(w)) ** 2 - half

    found = crossings(excess, MetricGrid(omega_min=min(1e-3, 1e-3 * below), omega_max=below).omega())
    if len(found) < 2:
        return None
    res = minimize_scalar(lambda x: float(excess(np.array([math.exp(x)]))[0]),
                          bounds=(math.log(found[0]), math.log(found[1])), method="bounded",
                          options={"xatol": 1e-12})
    return math.exp(float(res.x))


def effort_peak(spec: LoopSpec, design: Design) -> float:
    """Frequency [rad/s] of the exact peak of the nominal effort map ``H_ru^n``."""
    omega = MetricGrid().omega()
    dc = dc_value(spec, "H_ru", design, None)
    _, where = peak(response_function(spec, "H_ru", design, None), omega, dc)
    return where if where > 0.0 else float(omega[-1])
