"""mu-analysis of several designs and the mu-NLP designs, as one study with its comparison (issue 7).

:func:`mu_study` analyses the standard designs (or given ones) with
:func:`seaopt.robust.mu_analysis.analyse_design` - mu, disk worst case, scenario and real-parameter
views of the load range - and, optionally, solves the mu NLP (:func:`mu_designs`), verifying every design
with the exact scenario evaluator. :class:`MuStudy` holds the results: the comparison table as rows
(:func:`comparison_rows`) and a JSON-ready summary.

Conservatism numbers: ``mu_RP peak / scenario worst`` and ``disk worst / scenario worst``; for stability,
the inertia ranges of :class:`~seaopt.robust.mu_analysis.DesignMu`. The study returns data only; its
text is :func:`seaopt.report.mu_tables.mu_study_markdown` and its figures are
:func:`seaopt.plots.mu.mu_figures`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..evaluate import Evaluation, evaluate
from ..json_form import json_number
from ..loop.controller import NO_DOB, Design
from ..loop.model import Actuator
from ..problem import TuningProblem
from ..references import PREVIOUS_DESIGN
from .interconnection import RobustSetup, robust_setup
from .mu_analysis import DesignMu, analyse_design
from .mu_nlp import MuNLP, MuSolve
from .uncertainty import LoadRange

__all__ = ["MuStudy", "mu_study", "mu_designs", "comparison_rows", "MuDesign"]


@dataclass(frozen=True)
class MuDesign:
    """A design from the mu NLP, verified: exact dense mu and the scenario evaluator.

    ``robust`` is claimed only when the exact mu_RP peak is < 1 *and*
    :func:`seaopt.evaluate.evaluate` finds every load of the robust set stable.
    """

    use: str
    solve: MuSolve
    evaluation: Evaluation

    @property
    def robust(self) -> bool:
        """mu_RP < 1 on the dense grid and every scenario stable (exact)."""
        stable = next(r for r in self.evaluation.requirements if r.name == "stable").holds
        return self.solve.mu_peak < 1.0 and stable


def mu_designs(problem: TuningProblem, setup: RobustSetup, *, start: Design | None = None,
               level: float | None = None, progress: Callable[[str], None] | None = None,
               ) -> tuple[MuDesign, ...]:
    """Solve the mu NLP and verify each design on ``problem``'s loads (exact evaluator).

    - ``"mu peak, report requirements"``: minimise the mu_RP peak subject to the report's
      requirements of ``problem`` (from ``start``, default the gridded start);
    - ``"mu peak, no requirements"``: minimise the mu_RP peak over the bounds only;
    - with ``level``: also ``"eq. 14 s.t. mu <= level"``, the report objective with the mu
      bound as a constraint on top of the requirements.

    ``progress`` (optional) receives one line before each NLP (build, IPOPT solve, exact check).
    """
    say = progress or (lambda _: None)
    n = 2 if level is None else 3

    def verified(use: str, sol: MuSolve) -> MuDesign:
        d = sol.design
        return MuDesign(use, sol, evaluate(problem, Kp=d.Kp, Kd=d.Kd, wc=d.wc, check=False))

    out = []
    say(f"mu NLP 1/{n}: mu peak, report requirements ...")
    nlp = MuNLP(problem, setup, "peak")
    d0, ld0 = nlp.start([start]) if start is not None else nlp.grid_start()
    out.append(verified("mu peak, report requirements", nlp.solve(d0, ld0)))
    say(f"mu NLP 2/{n}: mu peak, no requirements ...")
    free = MuNLP(problem, setup, "peak", requirements=False)
    d1, ld1 = free.grid_start()
    out.append(verified("mu peak, no requirements", free.solve(d1, ld1)))
    if level is not None:
        say(f"mu NLP 3/{n}: eq. 14 s.t. mu <= {level:g} ...")
        con = MuNLP(problem, setup, "constrained")
        out.append(verified(f"eq. 14 s.t. mu <= {level:g}", con.solve(d0, ld0, level=level)))
    return tuple(out)


#: rows of the comparison table: (label, function of (DesignMu, Evaluation))
def _req(ev: Evaluation, name: str) -> float:
    return next((r.value for r in ev.requirements if r.name == name), math.nan)


_ROWS: tuple[tuple[str, Any], ...] = (
    ("Kp [-]", lambda m, e: m.design.Kp),
    ("Kd [s]", lambda m, e: m.design.Kd),
    ("wc [rad/s]", lambda m, e: m.design.wc),
    ("objective eq. 14 [s/rad]", lambda m, e: e.objective),
    ("bandwidth at design load [rad/s]", lambda m, e: e.design_point.bandwidth),
    ("w_0dB(H_qly) [rad/s]", lambda m, e: e.design_point.w0db),
    ("worst PM [deg]", lambda m, e: _req(e, "phase_margin_deg")),
    ("worst DM [ms]", lambda m, e: 1e3 * _req(e, "delay_margin_s")),
    ("worst bandwidth [rad/s]", lambda m, e: _req(e, "bandwidth_min")),
    ("nominal effort [dB]", lambda m, e: _req(e, "effort_max_db")),
    ("all loads stable", lambda m, e: all(r.holds for r in e.requirements if r.name == "stable")),
    ("report requirements met", lambda m, e: e.feasible),
    ("mu_RS peak (lft)", lambda m, e: m.rs_peak),
    ("mu_RS peak (multiplicative)", lambda m, e: float(np.max(m.rs_mult))),
    ("mu_RP upper peak", lambda m, e: m.rp_peak),
    ("mu_RP lower peak", lambda m, e: m.rp_lower_peak),
    ("disk worst deviation", lambda m, e: m.disk_peak),
    ("scenario worst deviation", lambda m, e: m.scenario_peak),
    ("mu_RP / scenario", lambda m, e: m.rp_peak / m.scenario_peak),
    ("I_l guaranteed by mu_RS (lft) [kg m^2]", lambda m, e: _fmt_range(m.guaranteed_lft)),
    ("I_l guaranteed by mu_RS (mult.) [kg m^2]", lambda m, e: _fmt_range(m.guaranteed_mult)),
    ("I_l passing small gain per load [kg m^2]", lambda m, e: _fmt_range(m.small_gain)),
    ("I_l stable, real-parameter mu (exact) [kg m^2]", lambda m, e: _fmt_range(m.real_range)),
    ("I_l stable (poles, 1e-4..1e4 sweep) [kg m^2]", lambda m, e: _fmt_range(m.stable_range)),
)


def _fmt_range(r: tuple[float, float]) -> str:
    return "none" if math.isnan(r[0]) else f"[{r[0]:.3g}, {r[1]:.3g}]"


@dataclass(frozen=True)
class MuStudy:
    """Result of :func:`mu_study`: per-design views, the mu-NLP designs and the setup."""

    problem: str
    setup: RobustSetup = field(repr=False)
    actuator: Actuator = field(repr=False)
    designs: tuple[DesignMu, ...]
    evaluations: tuple[Evaluation, ...] = field(repr=False)
    nlp: tuple[MuDesign, ...] = field(repr=False)

    def rows(self) -> list[list[Any]]:
        """Comparison table: a header row of design names, then one row per metric."""
        return comparison_rows(self.designs, self.evaluations)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary."""
        w = self.setup.weight
        return {
            "problem": self.problem,
            "uncertainty": {"lo": self.setup.range.lo, "hi": self.setup.range.hi, "model": self.setup.model,
                            "weight_num": list(w.num), "weight_den": list(w.den), "coverage": w.coverage,
                            "coverage_ridge": w.coverage_ridge, "safety": w.safety},
            "designs": [d.summary() for d in self.designs],
            "mu_nlp": [{"use": d.use, "design": d.solve.design.as_dict(), "gamma": d.solve.gamma,
                        "mu_peak": d.solve.mu_peak, "mu_lower": d.solve.mu_lower,
                        "return_status": d.solve.return_status, "robust": d.robust,
                        "feasible": d.evaluation.feasible} for d in self.nlp],
            "table": [[json_number(v) if isinstance(v, float) else v for v in row] for row in self.rows()],
        }


def comparison_rows(designs: tuple[DesignMu, ...], evaluations: tuple[Evaluation, ...]) -> list[list[Any]]:
    """Header ``["metric", names...]`` then one row per metric (floats, bools)."""
    rows: list[list[Any]] = [["metric", *[d.name for d in designs]]]
    for label, fn in _ROWS:
        rows.append([label, *[fn(m, e) for m, e in zip(designs, evaluations, strict=True)]])
    return rows


def mu_study(problem: TuningProblem, designs: dict[str, Design] | None = None, *,
             robust_problem: TuningProblem | None = None, setup: RobustSetup | None = None,
             with_nlp: bool = True, level: float | None = None, pd_only: tuple[str, ...] = (),
             tuned: tuple[Design, Design] | None = None,
             progress: Callable[[str], None] | None = None) -> MuStudy:
    """mu-analysis of the standard designs (or ``designs``) and, optionally, the mu NLP.

    Parameters
    ----------
    problem : TuningProblem
        Plant and filter; its loads are ignored for the uncertainty (the setup's range is used).
    designs : dict of str to Design, optional
        Default: ``previous`` (report ref. [8]), ``seaopt`` (tune of ``problem``), ``robust``
        (tune of ``robust_problem``), ``PD only`` (the previous gains, DOB off).
    robust_problem : TuningProblem, optional
        The scenario problem the designs are evaluated on (default: ``problem`` with the
        setup's range sampled at 7 log-spaced loads, i.e. paper_robust.toml's set).
    setup : RobustSetup, optional
        Default :func:`seaopt.robust.interconnection.robust_setup` over 0.04 ... 10 kg m^2.
    with_nlp : bool
        Also solve and verify the mu NLP designs (:func:`mu_designs`).
    level : float, optional
        mu_RP level of the constrained mu NLP (not solved when ``None``).
    pd_only : tuple of str
        Names in ``designs`` analysed with the DOB switched off (PD + feedforward only).
    tuned : (Design, Design), optional
        With the default designs: the ``seaopt`` and ``robust`` designs when they are already
        tuned (e.g. by ``seaopt report``), instead of tuning them here.
    progress : callable, optional
        Receives one line of text before each tuning, mu-NLP solve (:func:`mu_designs`), design
        analysis and the exact evaluations (``"mu-analysis 2/6: seaopt ..."``); ``None``: silent.
    """
    from ..loop.model import log_spaced_loads
    from ..tuning.solve import tune

    say = progress or (lambda _: None)
    st = setup or robust_setup(problem.spec().nominal, LoadRange(d_l=problem.loads[0].d_l))
    rob = robust_problem or dataclasses.replace(
        problem, name=problem.name + "_mu", loads=log_spaced_loads(st.range.lo, st.range.hi, 7, st.range.d_l))
    named: list[tuple[str, Design, bool]] = []
    if designs is None:
        if tuned is None:
            say(f"tuning {problem.name} at its design load ...")
            optimum = tune(problem).design
            say(f"tuning {rob.name} over {len(rob.loads)} loads ...")
            robust = tune(rob).design
        else:
            optimum, robust = tuned
        named = [("previous", PREVIOUS_DESIGN, True), ("seaopt", optimum, True),
                 ("robust", robust, True), ("PD only", PREVIOUS_DESIGN, False)]
    else:
        named = [(k, v, k not in pd_only) for k, v in designs.items()]
    robust_design = next((d for n, d, _ in named if n == "robust"), None)
    nlp = mu_designs(rob, st, start=robust_design, level=level, progress=progress) if with_nlp else ()
    named += [(d.use, d.solve.design, True) for d in nlp]
    views = []
    for i, (n, d, dob) in enumerate(named):
        say(f"mu-analysis {i + 1}/{len(named)}: {n} ...")
        views.append(analyse_design(problem, st, n, d, dob=dob))
    say(f"exact scenario evaluation of {len(named)} designs at {len(rob.loads)} loads ...")
    rob_pd = dataclasses.replace(rob, filt=NO_DOB)
    evals = tuple(evaluate(rob if dob else rob_pd, Kp=d.Kp, Kd=d.Kd, wc=d.wc, check=False)
                  for _, d, dob in named)
    return MuStudy(problem=problem.name, setup=st, actuator=problem.spec().nominal, designs=tuple(views),
                   evaluations=evals, nlp=nlp)
