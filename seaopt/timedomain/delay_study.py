"""Delay-aware against delay-free tuning, measured in the sampled loop and the simulation (issue 6).

The report finds in simulation that "delay has a large impact and should be considered in
the controller design" (its Figs. 14-15). :func:`delay_study` makes that quantitative for the
loop :func:`seaopt.timedomain.simulate.simulate` runs: it tunes the problem

- "delay-free": ``loop_delay_s = 0`` (the problem as written);
- "hold only": ``T = n Ts + t_c + Ts / 2``, the hold and the delays alone;
- "expected delay": ``T = DM_c - DM_d`` of the delay-free design, the whole equivalent
  delay of its discrete implementation (:class:`seaopt.timedomain.sampled_loop.EffectiveDelay`);
- "calibrated": retuned until the sampled loop meets the delay margin and the effort bound,
  ``T_{k+1} = T_k + (DM_req - DM_d,k)``, ``E_{k+1} = min(E_req, E_k - (effort_d,k - E_req))``.
  The equivalent delay depends mildly on the crossover (0.203 ms for the delay-free design,
  0.213 ms at the lower crossover of the delay-aware one), and the discrete controller's
  gain near the effort peak is ~0.2 dB above the continuous one, which no delay represents:
  without the second correction the effort bound is missed by that much;

and measures each in the sampled loop (:func:`seaopt.timedomain.sampled_loop.discrete_metrics`: phase
margin, exact delay margin by eigenvalues, nominal effort) and in the nonlinear simulation
(H1 bandwidth and peak of a chirp run, reference- and disturbance-step metrics) against the
problem's requirements (:class:`DesignOutcome`). Measured on ``problems/paper.toml`` at the
default 4 kHz Tustin loop: the delay-free optimum keeps 1.047 ms of its 1.25 ms delay margin
and exceeds the effort bound by 1.0 dB (16.0 dB); tuned with the expected delay 0.203 ms,
1.240 ms and 0.2 dB over; tuned with only the hold's 0.125 ms, 1.166 ms and 0.5 dB over;
calibrated (T = 0.213 ms, effort bound 14.8 dB, two tunings), every requirement holds
(1.250 ms, 14.96 dB, PM 53 deg, simulated bandwidth 109 rad/s against 137 rad/s delay-free).

Times in s, frequencies in rad/s, torques in N m.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..goals.context import Scenario
from ..goals.requirements import Requirements
from ..json_form import json_number
from ..loop.controller import Design
from ..loop.metrics import scenario_metrics
from ..loop.sampled import first_crossings
from ..problem import TuningProblem
from ..tuning.result import TuneResult
from ..tuning.solve import Tuner
from .experiments import (
    chirp_experiment,
    frf_coherence,
    frf_estimate,
    hold_delay_from_simulation,
    smallest_load,
    step_experiment,
)
from .sampled_loop import DiscreteMetrics, EffectiveDelay, discrete_metrics, effective_delay
from .signals import StepMetrics
from .simulate import SimulationSpec

_COHERENCE = 0.9  # estimate bins used for the simulated bandwidth and peak

__all__ = ["Check", "DesignOutcome", "measure_design", "CalibrationStep", "DelayStudy", "delay_study"]


@dataclass(frozen=True, kw_only=True)
class Check:
    """One requirement measured in the discrete loop or the simulation.

    ``value`` is the worst over the problem's loads (simulated quantities: at the smallest
    load); ``holds`` is ``value >= limit`` (``sense`` "min") or ``<=`` ("max"), nan violating.
    """

    name: str
    sense: str
    limit: float
    value: float
    unit: str
    source: str

    @property
    def holds(self) -> bool:
        """The requirement holds (nan does not)."""
        return bool(self.value >= self.limit if self.sense == "min" else self.value <= self.limit)


@dataclass(frozen=True, kw_only=True, eq=False)
class DesignOutcome:
    """One design of the study: how it was tuned and what the sampled loop and the simulation give.

    Attributes
    ----------
    label : str
        Row name.
    tuned_delay_s, tuned_effort_db : float
        Loop delay and effort bound of the problem it was tuned on [s, dB].
    status : str
        :attr:`seaopt.tuning.solve.TuneResult.status` of that tuning (continuous exact check).
    design : Design
        The tunables.
    continuous_dm_s, continuous_pm_deg : float
        Delay and phase margin of the continuous, delay-free loop at the smallest load [s, deg].
    effective : EffectiveDelay
        Its discrete implementation as one delay (smallest load).
    discrete : tuple of DiscreteMetrics
        The sampled loop at each load of the problem.
    bandwidth_sim, peak_sim_db, peak_sim_omega : float
        From the H1 estimate of the (nonlinear) chirp run at the smallest load, on the bins with
        coherence >= 0.9: first
        ``omega`` where ``|H|`` falls below its lowest-frequency value / sqrt(2) [rad/s], and
        the largest ``|H|`` [dB] and where [rad/s].
    step, disturbance : StepMetrics
        Reference step and input-disturbance step of that simulation.
    checks : tuple of Check
        Every active requirement, measured as :func:`_checks` says.
    """

    label: str
    tuned_delay_s: float
    tuned_effort_db: float
    status: str
    design: Design
    continuous_dm_s: float
    continuous_pm_deg: float
    effective: EffectiveDelay
    discrete: tuple[DiscreteMetrics, ...]
    bandwidth_sim: float
    peak_sim_db: float
    peak_sim_omega: float
    step: StepMetrics
    disturbance: StepMetrics
    checks: tuple[Check, ...]

    @property
    def violated(self) -> tuple[str, ...]:
        """Names of the requirements that do not hold."""
        return tuple(c.name for c in self.checks if not c.holds)

    def check(self, name: str) -> Check:
        """The :class:`Check` of requirement ``name`` (or ``"stable"``)."""
        for c in self.checks:
            if c.name == name:
                return c
        raise KeyError(name)


def _h1_shape(omega: np.ndarray, H: np.ndarray) -> tuple[float, float, float]:
    """Bandwidth [rad/s], peak [dB] and its frequency [rad/s] of an estimate (see DesignOutcome)."""
    mag = np.abs(H)
    i = int(np.argmax(mag))
    w_b = float(first_crossings(omega, mag, mag[0] / math.sqrt(2.0)))
    return w_b, 20.0 * math.log10(mag[i]), float(omega[i])


def _checks(
    problem: TuningProblem, design: Design, disc: tuple[DiscreteMetrics, ...], bw_sim: float, peak_sim: float
) -> tuple[Check, ...]:
    """Every goal of ``problem`` on the discrete loop, through the goal's own exact metric.

    Each load's continuous metrics have the sampled loop's values put in their place (the
    delay margin by eigenvalues, bandwidth and ``H_ry`` peak from the simulated FRF), so a
    goal reads the discrete loop exactly as it reads the continuous one; what the sampled
    loop does not measure (the DC gain, the loaded effort) is nan, i.e. not shown to hold.
    """
    spec = dataclasses.replace(problem.spec(), delay=0.0)
    scenarios = []
    for ld, d in zip(problem.loads, disc, strict=True):
        m = dataclasses.replace(
            scenario_metrics(spec, design, ld), phase_margin_deg=d.phase_margin_deg,
            delay_margin_s=d.delay_margin_exact_s, gain_margin_db=d.gain_margin_db, bandwidth=bw_sim,
            peak_ry_db=peak_sim, peak_dy_db=d.peak_dy_db, peak_ny_db=d.peak_ny_db,
            effort_nominal_db=d.effort_nominal_db, effort_loaded_db=math.nan, dc_gain=math.nan)
        scenarios.append(Scenario(spec, design, ld, m))
    out = [Check(name="stable", sense="min", limit=1.0, value=float(all(m.stable for m in disc)), unit="-",
                 source="sampled loop, eigenvalues")]
    for goal in problem.requirements:
        value = goal.worst(tuple(float(goal.exact(s)) for s in scenarios))
        out.append(Check(name=goal.key, sense=goal.sense, limit=goal.level, value=value, unit=goal.unit,
                         source="sampled loop"))
    return tuple(out)


def measure_design(
    problem: TuningProblem, design: Design, spec: SimulationSpec, *, label: str = "design",
    tuned_delay_s: float = 0.0, tuned_effort_db: float = math.nan, status: str = "-",
    chirp_duration: float = 200.0, step_duration: float = 2.0, seed: int = 0,
) -> DesignOutcome:
    """Measure one design in the sampled loop and the simulation (:class:`DesignOutcome`)."""
    load = smallest_load(problem)
    cont = scenario_metrics(dataclasses.replace(problem.spec(), delay=0.0), design, load)
    disc = tuple(discrete_metrics(problem, design, spec, ld) for ld in problem.loads)
    run = chirp_experiment(problem, {label: (design, None)}, spec, duration=chirp_duration, seed=seed)[label]
    w, H = frf_estimate(run)
    good = frf_coherence(run)[1] >= _COHERENCE  # a short noisy chirp leaves unusable bins
    bw, pk, pk_w = _h1_shape(w[good], H[good])
    steps = step_experiment(problem, design, spec, seed=seed, duration=step_duration)
    return DesignOutcome(
        label=label, tuned_delay_s=tuned_delay_s, tuned_effort_db=tuned_effort_db, status=status,
        design=design,
        continuous_dm_s=cont.delay_margin_s, continuous_pm_deg=cont.phase_margin_deg,
        effective=effective_delay(problem, design, spec, load), discrete=disc, bandwidth_sim=bw,
        peak_sim_db=pk, peak_sim_omega=pk_w, step=steps.reference, disturbance=steps.disturbance,
        checks=_checks(problem, design, disc, bw, pk))


@dataclass(frozen=True, kw_only=True)
class CalibrationStep:
    """One tuning of the calibration: the problem's delay and effort bound, and the sampled loop's answer."""

    delay_s: float
    effort_db: float
    status: str
    design: Design
    dm_discrete_s: float
    effort_discrete_db: float


@dataclass(frozen=True, kw_only=True, eq=False)
class DelayStudy:
    """Delay-free against delay-aware tuning, measured in the sampled loop and the simulation.

    Data only: its text is :func:`seaopt.report.delay.delay_study_markdown`.

    Attributes
    ----------
    problem : str
        Problem name.
    spec : SimulationSpec
        The simulated loop.
    requirements : Requirements
        The problem's requirements, checked on every design.
    hold_s, hold_simulated_s : float
        ``n Ts + t_c + Ts / 2`` and its measurement on the open-loop simulation [s].
    outcomes : tuple of DesignOutcome
        "delay-free", optionally "hold only", "expected delay", optionally "calibrated".
    calibration : tuple of CalibrationStep
        The tunings of the calibration, in order (empty without it).
    """

    problem: str
    spec: SimulationSpec
    requirements: Requirements
    hold_s: float
    hold_simulated_s: float
    outcomes: tuple[DesignOutcome, ...]
    calibration: tuple[CalibrationStep, ...] = ()

    def outcome(self, label: str) -> DesignOutcome:
        """The outcome named ``label``."""
        for o in self.outcomes:
            if o.label == label:
                return o
        raise KeyError(label)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (non-finite numbers as strings)."""
        def num(x: float) -> Any:
            return json_number(x)

        def outcome(o: DesignOutcome) -> dict[str, Any]:
            return {
                "label": o.label, "tuned_delay_s": num(o.tuned_delay_s),
                "tuned_effort_db": num(o.tuned_effort_db),
                "status": o.status, "design": o.design.as_dict(), "continuous_dm_s": num(o.continuous_dm_s),
                "continuous_pm_deg": num(o.continuous_pm_deg),
                "effective_delay": {k: num(v) for k, v in dataclasses.asdict(o.effective).items()},
                "discrete": [{k: num(v) for k, v in dataclasses.asdict(m).items() if k != "crossovers"}
                             for m in o.discrete],
                "bandwidth_sim": num(o.bandwidth_sim), "peak_sim_db": num(o.peak_sim_db),
                "step": {k: num(v) for k, v in dataclasses.asdict(o.step).items()},
                "disturbance_step": {k: num(v) for k, v in dataclasses.asdict(o.disturbance).items()},
                "checks": [{"name": c.name, "limit": num(c.limit), "value": num(c.value), "holds": c.holds,
                            "unit": c.unit, "source": c.source} for c in o.checks],
                "violated": list(o.violated),
            }

        return {"problem": self.problem, "spec": {k: num(v) if isinstance(v, float) else v
                                                  for k, v in dataclasses.asdict(self.spec).items()},
                "hold_s": num(self.hold_s), "hold_simulated_s": num(self.hold_simulated_s),
                "outcomes": [outcome(o) for o in self.outcomes],
                "calibration": [{"delay_s": num(c.delay_s), "effort_db": num(c.effort_db), "status": c.status,
                                 "design": c.design.as_dict(), "dm_discrete_s": num(c.dm_discrete_s),
                                 "effort_discrete_db": num(c.effort_discrete_db)} for c in self.calibration]}


def _variant(problem: TuningProblem, delay_s: float, effort_db: float | None) -> TuningProblem:
    req = problem.requirements
    if effort_db is not None and "effort_max_db" in req.active():
        req = req.replace(effort_max_db=effort_db)
    return dataclasses.replace(problem, name=f"{problem.name}_T{1e6 * delay_s:.1f}us", loop_delay_s=delay_s,
                               requirements=req)


def _calibrate(
    problem: TuningProblem, spec: SimulationSpec, tuner: Tuner, start: tuple[float, TuneResult], *,
    max_steps: int, tol_s: float, tol_db: float, progress: Callable[[str], None],
) -> tuple[CalibrationStep, ...]:
    """Retune until the sampled loop meets the delay margin and the effort bound (module docstring).

    Each step corrects the tuned delay by the sampled loop's delay-margin shortfall and the
    effort bound by its effort excess (never above the requirement).
    """
    levels = problem.requirements.active()  # this study calibrates these two goals by name
    dm_req, e_req = levels.get("delay_margin_s"), levels.get("effort_max_db")
    T, result = start
    E = e_req if e_req is not None else math.nan
    steps: list[CalibrationStep] = []
    for _ in range(max_steps):
        disc = [discrete_metrics(problem, result.design, spec, ld, exact_dm=False) for ld in problem.loads]
        dm = min(m.delay_margin_s for m in disc)
        effort = max(m.effort_nominal_db for m in disc)
        steps.append(CalibrationStep(delay_s=T, effort_db=E, status=result.status, design=result.design,
                                     dm_discrete_s=dm, effort_discrete_db=effort))
        dm_short = 0.0 if dm_req is None else dm_req - dm
        effort_over = 0.0 if e_req is None else effort - e_req
        if dm_short <= tol_s and effort_over <= tol_db:
            break
        T = max(0.0, T + dm_short)
        if e_req is not None:
            E = min(e_req, E - effort_over)
        progress(f"  calibration: T = {1e3 * T:.4f} ms, effort bound {E:.3f} dB ...")
        result = tuner.tune(_variant(problem, T, None if math.isnan(E) else E), check=False)
    return tuple(steps)


def delay_study(
    problem: TuningProblem, spec: SimulationSpec | None = None, *, delay_s: float | None = None,
    tuner: Tuner | None = None, delay_free: TuneResult | Design | None = None, hold_only: bool = True,
    calibrate: bool = True, max_calibrations: int = 4, tol_s: float = 1e-6, tol_db: float = 0.01,
    chirp_duration: float = 200.0, step_duration: float = 2.0, seed: int = 0,
    progress: Callable[[str], None] = lambda _: None,
) -> DelayStudy:
    """Tune with and without the expected loop delay and measure each design in the sampled loop.

    Parameters
    ----------
    problem : TuningProblem
        The design problem (its own ``loop_delay_s`` is replaced by each variant's).
    spec : SimulationSpec, optional
        The simulated loop (default :class:`SimulationSpec`: 4 kHz, Tustin, no delay samples,
        Coulomb friction and the report's noise).
    delay_s : float, optional
        Expected delay [s]; default the delay-free design's ``DM_c - DM_d``
        (:class:`EffectiveDelay`).
    tuner : seaopt.tuning.solve.Tuner, optional
        Reused across the tunings (default a new one).
    delay_free : TuneResult or Design, optional
        The delay-free optimum if already tuned (a bare design is reported with status "given").
    hold_only, calibrate : bool
        Add the "hold only" design (``T = n Ts + t_c + Ts / 2``) and the "calibrated" one.
    max_calibrations : int
        Tunings of the calibration at most (the first is the "expected delay" design).
    tol_s, tol_db : float
        The calibration stops when the sampled loop's delay margin is at most ``tol_s`` [s] short
        and its effort at most ``tol_db`` [dB] over.
    chirp_duration, step_duration, seed
        Simulation lengths [s] and noise seed of every design's measurement.
    progress : callable
        Receives one line per stage.

    Returns
    -------
    DelayStudy
    """
    spec = SimulationSpec() if spec is None else spec
    tuner = Tuner() if tuner is None else tuner
    load = smallest_load(problem)
    measure = functools.partial(measure_design, problem, spec=spec, chirp_duration=chirp_duration,
                                step_duration=step_duration, seed=seed)
    e_req = problem.requirements.active().get("effort_max_db", math.nan)
    progress("delay study: the delay-free design ...")
    free = delay_free if delay_free is not None else tuner.tune(_variant(problem, 0.0, None), check=False)
    free_design, free_status = (free, "given") if isinstance(free, Design) else (free.design, free.status)
    outcomes = [measure(free_design, label="delay-free", tuned_effort_db=e_req, status=free_status)]
    hold = spec.delay_samples * spec.Ts + spec.computation_delay_s + 0.5 * spec.Ts
    tunings = [("hold only", hold)] if hold_only else []
    T = outcomes[0].effective.measured_s if delay_s is None else float(delay_s)
    tunings.append(("expected delay", T))
    results: dict[str, TuneResult] = {}
    for label, delay in tunings:
        progress(f"delay study: tuning with T = {1e3 * delay:.4f} ms ({label}) ...")
        results[label] = tuner.tune(_variant(problem, delay, None), check=False)
        outcomes.append(measure(results[label].design, label=label, tuned_delay_s=delay,
                                tuned_effort_db=e_req, status=results[label].status))
    steps: tuple[CalibrationStep, ...] = ()
    if calibrate:
        steps = _calibrate(problem, spec, tuner, (T, results["expected delay"]), max_steps=max_calibrations,
                           tol_s=tol_s, tol_db=tol_db, progress=progress)
        last = steps[-1]
        outcomes.append(measure(last.design, label="calibrated", tuned_delay_s=last.delay_s,
                                tuned_effort_db=last.effort_db, status=last.status))
    progress("delay study: the hold measured on an open-loop simulation ...")
    return DelayStudy(problem=problem.name, spec=spec, requirements=problem.requirements, hold_s=hold,
                      hold_simulated_s=hold_delay_from_simulation(problem, spec, load, seed=seed),
                      outcomes=tuple(outcomes), calibration=steps)

