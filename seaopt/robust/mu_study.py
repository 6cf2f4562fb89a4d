"""mu-analysis of several designs against the exact scenario view, and the mu-NLP designs (issue 7).

For each design three views of the load range are compared:

- *mu* (complex): RS mu ``= |M11|`` (one complex scalar: exact) and the RP mu upper and
  lower bounds of :func:`seaopt.robust.mu.mu_bounds`, for the model of the setup (default
  ``"lft"``) and, for comparison, the multiplicative cover;
- *disk worst case*: the exact worst weighted tracking deviation over the complex
  uncertainty set (:func:`seaopt.robust.interconnection.worst_case_gain`), i.e. what the cover admits;
- *scenario* (exact): the worst weighted deviation ``|W_e (H_ry(I_l) - W_f)|`` over sampled
  loads, and closed-loop stability from the poles, over the range and over a wide sweep;
- *real parameter* (exact, continuous in ``I_l``): with one real scalar the stability
  boundary is where ``M11(j omega)`` is real (:func:`real_parametric_range`).

Conservatism numbers: ``mu_RP peak / scenario worst`` and ``disk worst / scenario worst``;
for stability, the inertia range complex mu guarantees (``|Delta| < 1 / mu_RS``, per model)
against the exact real-parameter range and the range the poles say is stable.

Any LTI controller (e.g. a D-K design) is analysed the same way by :mod:`seaopt.robust.mu_lti`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.figure import Figure

from ..evaluate import Evaluation, evaluate, json_number
from ..loop.controller import NO_DOB, Design
from ..loop.metrics import stability
from ..loop.model import Actuator, Load
from ..loop.responses import LoopSpec, frequency_response
from ..problem import TuningProblem
from ..references import PREVIOUS_DESIGN
from .interconnection import RobustSetup, nominal_factors, own_reference, robust_setup, worst_case_gain
from .mu import mu_bounds
from .mu_nlp import MuNLP, MuSolve, analysis_grid
from .uncertainty import LoadRange, relative_error

__all__ = ["DesignMu", "MuStudy", "analyse_design", "mu_study", "mu_designs", "comparison_rows",
           "comparison_markdown", "MuDesign", "mu_figures", "real_parametric_range", "N_SCENARIO_LOADS",
           "SWEEP"]

#: loads of the scenario view inside the range, and of the wide stability sweep
N_SCENARIO_LOADS = 41
SWEEP = np.geomspace(1e-4, 1e4, 161)


@dataclass(frozen=True)
class DesignMu:
    """mu and scenario views of one design (frequencies in rad/s, all ratios [-]).

    Attributes
    ----------
    name : str
        Label.
    design : Design
        Gains (``filter`` says whether the DOB is on).
    dob : bool
        The DOB is active (False for PD only).
    omega : numpy.ndarray
        Analysis grid.
    rs, rp_upper, rp_lower : numpy.ndarray
        RS mu and RP mu bounds per frequency (setup's model).
    rs_mult, rp_mult : numpy.ndarray
        The same with the multiplicative cover.
    disk_worst : numpy.ndarray
        Worst weighted deviation over the complex set (setup's model), inf if not RS.
    scenario_perf : numpy.ndarray
        ``(n_loads, n_omega)`` weighted deviation of sampled loads.
    loads : numpy.ndarray
        Their inertias [kg m^2].
    stable_loads : tuple of bool
        Pole-based stability of every sampled load.
    sweep_stable : numpy.ndarray
        Stability over :data:`SWEEP` inertias.
    guaranteed_lft, guaranteed_mult : tuple of (float, float)
        Inertia interval [kg m^2] the RS mu guarantees with each model (nan: none).
    small_gain : tuple of (float, float)
        Inertias passing the per-load small-gain test ``|delta T_n| < 1`` [kg m^2].
    real_range : tuple of (float, float)
        Exact stable inertia interval from the real-parameter test (:func:`real_parametric_range`).
    """

    name: str
    design: Design
    dob: bool
    omega: np.ndarray = field(repr=False)
    rs: np.ndarray = field(repr=False)
    rp_upper: np.ndarray = field(repr=False)
    rp_lower: np.ndarray = field(repr=False)
    rs_mult: np.ndarray = field(repr=False)
    rp_mult: np.ndarray = field(repr=False)
    disk_worst: np.ndarray = field(repr=False)
    scenario_perf: np.ndarray = field(repr=False)
    loads: np.ndarray = field(repr=False)
    stable_loads: tuple[bool, ...]
    sweep_stable: np.ndarray = field(repr=False)
    guaranteed_lft: tuple[float, float]
    guaranteed_mult: tuple[float, float]
    small_gain: tuple[float, float]
    real_range: tuple[float, float]

    @property
    def rs_peak(self) -> float:
        """Peak RS mu (setup's model)."""
        return float(np.max(self.rs))

    @property
    def rp_peak(self) -> float:
        """Peak RP mu upper bound (setup's model)."""
        return float(np.max(self.rp_upper))

    @property
    def rp_lower_peak(self) -> float:
        """Peak RP mu lower bound."""
        return float(np.max(self.rp_lower))

    @property
    def scenario_peak(self) -> float:
        """Worst weighted deviation over the sampled loads."""
        return float(np.max(self.scenario_perf))

    @property
    def disk_peak(self) -> float:
        """Worst weighted deviation over the complex uncertainty set."""
        return float(np.max(self.disk_worst))

    @property
    def stable_range(self) -> tuple[float, float]:
        """Largest interval of :data:`SWEEP` containing the range's loads where the poles say stable."""
        ok = self.sweep_stable
        inside = np.flatnonzero((SWEEP >= self.loads[0]) & (SWEEP <= self.loads[-1]))
        if not ok[inside].all() or not all(self.stable_loads):
            return (math.nan, math.nan)
        lo, hi = inside[0], inside[-1]
        while lo > 0 and ok[lo - 1]:
            lo -= 1
        while hi < SWEEP.size - 1 and ok[hi + 1]:
            hi += 1
        return (float(SWEEP[lo]), float(SWEEP[hi]) if hi < SWEEP.size - 1 else math.inf)

    def summary(self) -> dict[str, Any]:
        """Headline numbers, JSON-ready."""
        sc = self.scenario_peak
        return {
            "name": self.name, "design": self.design.as_dict(), "dob": self.dob,
            "mu_rs_peak": json_number(self.rs_peak), "mu_rp_upper_peak": json_number(self.rp_peak),
            "mu_rp_lower_peak": json_number(self.rp_lower_peak),
            "mu_rs_peak_multiplicative": json_number(float(np.max(self.rs_mult))),
            "mu_rp_peak_multiplicative": json_number(float(np.max(self.rp_mult))),
            "disk_worst_peak": json_number(self.disk_peak), "scenario_worst_peak": json_number(sc),
            "all_sampled_loads_stable": all(self.stable_loads),
            "conservatism_mu_over_scenario": json_number(self.rp_peak / sc if sc > 0 else math.inf),
            "conservatism_disk_over_scenario": json_number(self.disk_peak / sc if sc > 0 else math.inf),
            "guaranteed_inertia_lft": [json_number(v) for v in self.guaranteed_lft],
            "guaranteed_inertia_multiplicative": [json_number(v) for v in self.guaranteed_mult],
            "small_gain_inertia": [json_number(v) for v in self.small_gain],
            "real_parametric_inertia": [json_number(v) for v in self.real_range],
            "stable_inertia_range": [json_number(v) for v in self.stable_range],
        }


def _guaranteed_lft(setup: RobustSetup, mu_rs: float) -> tuple[float, float]:
    """Inertias with ``|delta_r| < 1 / mu_RS``: ``1 / I_l in kappa0 -+ kappa1 / mu`` [kg m^2]."""
    k0, k1 = setup.lft.kappa0, setup.lft.kappa1
    r = k1 / mu_rs if mu_rs > 0 else math.inf
    return (1.0 / (k0 + r), 1.0 / (k0 - r) if k0 > r else math.inf)


def _interval(ok: np.ndarray, centre: float) -> tuple[float, float]:
    """The run of true entries of ``ok`` over :data:`SWEEP` that contains ``centre`` [kg m^2].

    ``(nan, nan)`` if ``centre`` fails; ``inf`` as upper end when the run reaches the sweep's end.
    """
    k = int(np.argmin(np.abs(np.log(SWEEP / centre))))
    if not ok[k]:
        return (math.nan, math.nan)
    lo, hi = k, k
    while lo > 0 and ok[lo - 1]:
        lo -= 1
    while hi < SWEEP.size - 1 and ok[hi + 1]:
        hi += 1
    return (float(SWEEP[lo]), float(SWEEP[hi]) if hi < SWEEP.size - 1 else math.inf)


def _guaranteed_mult(spec: LoopSpec, setup: RobustSetup, omega: np.ndarray,
                     rs_mult: np.ndarray) -> tuple[tuple[float, float], tuple[float, float]]:
    """Inertias the multiplicative view guarantees: by the scaled cover, and per load (small gain).

    Cover: ``|delta(I_l)| < |W| / mu_RS`` at every frequency (empty when ``mu_RS >= 1``, since
    ``|delta(0)| = |W(0)| = 1``). Per load: ``|delta(I_l) T_n| < 1`` everywhere, the tightest
    unstructured test, which needs no cover at all. Both are judged on the analysis grid
    (>= 1e-3 rad/s): towards DC both degenerate to ``|delta T_n| -> 1``, the origin mode of
    a free load that formulation.md section 3 treats as marginal, not unstable.
    """
    delta = np.abs(relative_error(spec.nominal, SWEEP, omega, setup.range.d_l))
    W = np.abs(setup.weight.response(omega))
    mu = float(np.max(rs_mult))
    cover = np.all(delta * mu < W[None] * (1.0 - 1e-12), axis=1)
    small_gain = np.all(delta * (rs_mult / W)[None] < 1.0, axis=1)
    centre = math.sqrt(setup.range.lo * setup.range.hi)
    return _interval(cover, centre), _interval(small_gain, centre)


def real_parametric_range(problem: TuningProblem, setup: RobustSetup, design: Design, *,
                          dob: bool = True, omega: np.ndarray | None = None) -> tuple[float, float]:
    """Exact stable inertia interval [kg m^2] around the LFT's centre, from real-parameter mu.

    With one *real* scalar ``delta_r`` a pole crosses the imaginary axis only where
    ``1 - N11(j omega) delta_r = 0`` with ``N11 = M11`` real, so the closed loop stays stable
    for ``delta_r`` in ``(1 / min_{Re<0} N11, 1 / max_{Re>0} N11)`` over the real-axis crossings
    of ``N11(j omega)`` (``omega > 0``; located by sign changes of ``Im N11`` on the grid and
    refined with Brent's method). Mapped through ``1 / I_l = kappa0 + kappa1 delta_r``.
    ``(nan, nan)`` when the LFT's centre load itself is unstable (poles).
    """
    from scipy.optimize import brentq

    spec = problem.spec() if dob else dataclasses.replace(problem.spec(), filt=NO_DOB)
    lft = setup.lft
    centre = Load(I_l=float(lft.inertia_of(np.array([0.0]))[0]), d_l=setup.range.d_l)
    if not stability(spec, design, centre).stable:
        return (math.nan, math.nan)
    w = np.geomspace(1e-3, 1e6, 4000) if omega is None else np.asarray(omega, dtype=float)

    def n11(x: np.ndarray) -> np.ndarray:
        return setup.matrix(spec, design, np.atleast_1d(x), "lft")[:, 0, 0]

    values = n11(w)
    sign = np.sign(values.imag)
    roots = [brentq(lambda x: float(n11(np.array([x]))[0].imag), w[k], w[k + 1], xtol=1e-14 * w[k])
             for k in np.flatnonzero(sign[:-1] * sign[1:] < 0)]
    re = np.array([float(n11(np.array([r]))[0].real) for r in roots])
    d_hi = 1.0 / np.max(re[re > 0.0]) if np.any(re > 0.0) else math.inf
    d_lo = 1.0 / np.min(re[re < 0.0]) if np.any(re < 0.0) else -math.inf
    k_hi = lft.kappa0 + lft.kappa1 * d_hi  # largest 1/I_l: the lightest stable load
    k_lo = lft.kappa0 + lft.kappa1 * d_lo
    return (1.0 / k_hi if math.isfinite(k_hi) else 0.0, 1.0 / k_lo if k_lo > 0.0 else math.inf)


def analyse_design(problem: TuningProblem, setup: RobustSetup, name: str, design: Design, *,
                   dob: bool = True, omega: np.ndarray | None = None) -> DesignMu:
    """Every view of one PD + DOB design (``dob=False``: the same gains with the DOB off)."""
    spec = problem.spec() if dob else dataclasses.replace(problem.spec(), filt=NO_DOB)
    w = analysis_grid(600) if omega is None else omega
    M = setup.matrix(spec, design, w)
    Mm = setup.matrix(spec, design, w, "multiplicative")
    b, bm = mu_bounds(M, [(1, 1), (1, 1)]), mu_bounds(Mm, [(1, 1), (1, 1)])
    loads = setup.range.inertias(N_SCENARIO_LOADS)
    ref = own_reference(nominal_factors(spec, design, w)) if setup.reference is None else \
        frequency_response(dataclasses.replace(problem.spec(), delay=0.0), "H_ry", setup.reference, w, None)
    We = setup.perf.response(w)
    d_l = setup.range.d_l
    perf = np.array([np.abs(We * (frequency_response(spec, "H_ry", design, w, Load(I_l=float(i), d_l=d_l))
                                  - ref)) for i in loads])
    stable = tuple(stability(spec, design, Load(I_l=float(i), d_l=d_l)).stable for i in loads)
    sweep = np.array([stability(spec, design, Load(I_l=float(i), d_l=d_l)).stable for i in SWEEP])
    rs = np.abs(M[:, 0, 0])
    gm = _guaranteed_mult(spec, setup, w, np.abs(Mm[:, 0, 0]))
    return DesignMu(
        name=name, design=design, dob=dob, omega=w, rs=rs, rp_upper=b.upper, rp_lower=b.lower,
        rs_mult=np.abs(Mm[:, 0, 0]), rp_mult=bm.upper,
        disk_worst=worst_case_gain(M[:, 0, 0], M[:, 0, 1], M[:, 1, 0], M[:, 1, 1]),
        scenario_perf=perf, loads=loads, stable_loads=stable, sweep_stable=sweep,
        guaranteed_lft=_guaranteed_lft(setup, float(np.max(rs))),
        guaranteed_mult=gm[0], small_gain=gm[1],
        real_range=real_parametric_range(problem, setup, design, dob=dob),
    )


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
               level: float | None = None) -> tuple[MuDesign, ...]:
    """Solve the mu NLP and verify each design on ``problem``'s loads (exact evaluator).

    - ``"mu peak, report requirements"``: minimise the mu_RP peak subject to the report's
      requirements of ``problem`` (from ``start``, default the gridded start);
    - ``"mu peak, no requirements"``: minimise the mu_RP peak over the bounds only;
    - with ``level``: also ``"eq. 14 s.t. mu <= level"``, the report objective with the mu
      bound as a constraint on top of the requirements.
    """
    def verified(use: str, sol: MuSolve) -> MuDesign:
        d = sol.design
        return MuDesign(use, sol, evaluate(problem, Kp=d.Kp, Kd=d.Kd, wc=d.wc, check=False))

    out = []
    nlp = MuNLP(problem, setup, "peak")
    d0, ld0 = nlp.start([start]) if start is not None else nlp.grid_start()
    out.append(verified("mu peak, report requirements", nlp.solve(d0, ld0)))
    free = MuNLP(problem, setup, "peak", requirements=False)
    d1, ld1 = free.grid_start()
    out.append(verified("mu peak, no requirements", free.solve(d1, ld1)))
    if level is not None:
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

    def markdown(self) -> str:
        """The comparison table and the weight's coverage as Markdown."""
        w = self.setup.weight
        head = (f"Uncertainty: I_l in [{self.setup.range.lo:g}, {self.setup.range.hi:g}] kg m^2; model "
                f"`{self.setup.model}`; multiplicative weight coverage min |W|/envelope = {w.coverage:.4f} "
                f"(DC end), {w.coverage_ridge:.3f} on the resonance ridge (safety {w.safety:g}).\n\n")
        verdicts = "".join(f"- mu NLP `{d.use}`: mu_RP {d.solve.mu_peak:.4f} "
                           f"(sampled {d.solve.gamma:.4f}), IPOPT {d.solve.return_status}, "
                           f"robust (mu_RP < 1 and every load stable): "
                           f"{d.robust}, report requirements met: {d.evaluation.feasible}\n"
                           for d in self.nlp)
        return head + comparison_markdown(self.rows()) + ("\n" + verdicts if verdicts else "")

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


def comparison_markdown(rows: list[list[Any]]) -> str:
    """A Markdown table of :func:`comparison_rows`."""
    def cell(v: Any) -> str:
        if isinstance(v, (bool, np.bool_)):
            return "yes" if v else "no"
        if isinstance(v, float):
            return f"{v:.4g}"
        return str(v)

    lines = ["| " + " | ".join(cell(v) for v in rows[0]) + " |", "|" + "---|" * len(rows[0])]
    lines += ["| " + " | ".join(cell(v) for v in r) + " |" for r in rows[1:]]
    return "\n".join(lines) + "\n"


def mu_study(problem: TuningProblem, designs: dict[str, Design] | None = None, *,
             robust_problem: TuningProblem | None = None, setup: RobustSetup | None = None,
             with_nlp: bool = True, level: float | None = None, pd_only: tuple[str, ...] = (),
             tuned: tuple[Design, Design] | None = None) -> MuStudy:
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
    """
    from ..loop.model import log_spaced_loads
    from ..tuning.solve import tune

    st = setup or robust_setup(problem.spec().nominal, LoadRange(d_l=problem.loads[0].d_l))
    rob = robust_problem or dataclasses.replace(
        problem, name=problem.name + "_mu", loads=log_spaced_loads(st.range.lo, st.range.hi, 7, st.range.d_l))
    named: list[tuple[str, Design, bool]] = []
    if designs is None:
        optimum, robust = tuned or (tune(problem).design, tune(rob).design)
        named = [("previous", PREVIOUS_DESIGN, True), ("seaopt", optimum, True),
                 ("robust", robust, True), ("PD only", PREVIOUS_DESIGN, False)]
    else:
        named = [(k, v, k not in pd_only) for k, v in designs.items()]
    robust_design = next((d for n, d, _ in named if n == "robust"), None)
    nlp = mu_designs(rob, st, start=robust_design, level=level) if with_nlp else ()
    named += [(d.use, d.solve.design, True) for d in nlp]
    views = tuple(analyse_design(problem, st, n, d, dob=dob) for n, d, dob in named)
    rob_pd = dataclasses.replace(rob, filt=NO_DOB)
    evals = tuple(evaluate(rob if dob else rob_pd, Kp=d.Kp, Kd=d.Kd, wc=d.wc, check=False)
                  for _, d, dob in named)
    return MuStudy(problem=problem.name, setup=st, actuator=problem.spec().nominal, designs=views,
                   evaluations=evals, nlp=nlp)


def mu_figures(study: MuStudy) -> dict[str, Figure]:
    """The study's figures (:func:`seaopt.plots.mu.mu_figures`; needs matplotlib)."""
    from ..plots.mu import mu_figures as figures

    return figures(study)
