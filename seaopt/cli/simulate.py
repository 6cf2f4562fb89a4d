"""``seaopt simulate``: its memory and time budget, refused up front, and the command itself."""

from __future__ import annotations

import argparse
import json
import math
import sys
import textwrap
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import SeaoptError, ValidationError
from ..evaluate import evaluate
from ..json_form import json_ready
from ..problem import load_problem
from ..references import PREVIOUS_DESIGN
from ..tuning.solve import Tuner
from .commands import EXIT_FAILED, EXIT_OK, check_writable, design_options
from .progress import Progress

if TYPE_CHECKING:  # the simulator is imported when a simulation is costed or run
    from ..timedomain.sim_budget import SimulationCost

__all__ = [
    "DURATION_MIN",
    "DELAY_SAMPLES_MAX",
    "SIMULATE_FIXED_S",
    "simulate_cost",
    "largest_within",
    "simulate_limits",
    "check_simulate_budget",
    "simulate_epilog",
    "run_simulate",
]

DURATION_MIN = 0.01  # [s] 40 samples at 4 kHz: the shortest chirp an FRF estimate (16 samples) can use
DELAY_SAMPLES_MAX = 10**6  # the SimulationSpec's own bound; the budget refuses far less (see --help)
#: [s] of seaopt simulate besides the chirps: tuning the design, 8 short step runs, 2 figures (2-4 s)
SIMULATE_FIXED_S = 5.0


def simulate_cost(duration: float, delay: int) -> SimulationCost:
    """Estimated memory and time of ``seaopt simulate`` (:mod:`seaopt.timedomain.sim_budget`)."""
    from ..timedomain.chirp_runs import chirp_cost, comparison_designs
    from ..timedomain.sim_budget import SimulationCost, analysis_cost, run_cost
    from ..timedomain.simulation_spec import SimulationSpec

    spec = SimulationSpec(delay_samples=int(delay))
    variants = comparison_designs(PREVIOUS_DESIGN, spec)  # the cost depends on their structure only
    n = round(duration / spec.Ts)
    steps = round(2.0 / spec.Ts)  # step_experiment's default duration, two runs per controller
    cost = chirp_cost(variants, spec, duration) + analysis_cost(n, len(variants))
    for v in variants.values():
        cost += run_cost(2 * steps, (v.spec or spec).delay_samples)
    return cost + SimulationCost(0.0, SIMULATE_FIXED_S)


def largest_within(fits: Callable[[float], bool], lo: float, hi: float, integer: bool) -> float:
    """Largest ``x`` in ``[lo, hi]`` with ``fits(x)`` (true up to a point), by bisection; NaN if none."""
    if not fits(lo):
        return math.nan
    if fits(hi):
        return hi
    while hi - lo > (1.0 if integer else 1e-3 * lo):
        mid = (lo + hi) // 2 if integer else 0.5 * (lo + hi)
        lo, hi = (mid, hi) if fits(mid) else (lo, mid)
    return lo


def simulate_limits(duration: float, delay: int) -> tuple[float, float]:
    """Longest ``--duration`` at this delay, and most ``--delay-samples`` at this duration, within budget."""
    from ..timedomain.sim_budget import DEFAULT_BUDGET

    longest = largest_within(lambda d: simulate_cost(d, delay).fits(DEFAULT_BUDGET), DURATION_MIN, duration,
                             False)
    deepest = largest_within(lambda n: simulate_cost(duration, int(n)).fits(DEFAULT_BUDGET), 0, delay, True)
    return longest, deepest


def check_simulate_budget(duration: float, delay: int) -> None:
    """Refuse, before anything is computed, a ``seaopt simulate`` over the budget; say what would fit."""
    from ..timedomain.sim_budget import DEFAULT_BUDGET

    cost = simulate_cost(duration, delay)
    if cost.fits(DEFAULT_BUDGET):
        return
    longest, deepest = simulate_limits(duration, delay)
    fits = []
    if math.isfinite(deepest):
        fits.append(f"--delay-samples at most {deepest:.0f} at --duration {duration:g} s")
    if math.isfinite(longest):
        fits.append(f"--duration at most {longest:.4g} s at --delay-samples {delay}")
    if not fits:  # both are too large on their own
        no_delay, shortest = simulate_limits(duration, 0)[0], simulate_limits(DURATION_MIN, delay)[1]
        fits.append(f"--duration at most {no_delay:.4g} s and --delay-samples at most {shortest:.0f}")
    raise ValidationError(f"--duration {duration:g} s with --delay-samples {delay} needs an estimated "
                          f"{cost.describe()}, over the budget of {DEFAULT_BUDGET.describe()}; it fits with "
                          + ", or ".join(fits))


def simulate_epilog() -> str:
    """The simulate budget and what it allows (from the cost model, so the numbers stay true)."""
    from ..timedomain.sim_budget import DEFAULT_BUDGET
    from ..timedomain.simulate import DIVERGENCE_FACTOR

    longest, deepest = simulate_limits(1e6, 0)[0], simulate_limits(200.0, DELAY_SAMPLES_MAX)[1]
    budget = (f"budget: a simulation whose estimated memory or time exceeds {DEFAULT_BUDGET.describe()} is "
              f"refused up front (exit 2) with the estimate: at most about {longest:.0f} s of chirp without "
              f"a delay, {deepest:.0f} delay samples with the default 200 s (the delay line is compiled into "
              "the update, ~0.4 MiB and ~10 ms per delay sample).")
    diverged = (f"divergence: a closed loop whose torque exceeds {DIVERGENCE_FACTOR:g} x the input scale, or "
                "overflows, is reported in one line on stderr (controller, run, time); its metrics are "
                "printed as 'diverged' (null in simulate.json) and the exit status is 1.")
    return "\n\n".join(textwrap.fill(p, 96) for p in (budget, diverged))  # the raw formatter keeps lines


def run_simulate(args: argparse.Namespace, progress: Progress) -> int:
    """``seaopt simulate``: chirp and step runs of four controllers; exit 1 if a loop diverged."""
    import dataclasses

    from ..loop.controller import NO_DOB
    from ..plots import save
    from ..plots import time as time_plots
    from ..timedomain import experiments as ex
    from ..timedomain.discretize import check_sample_time
    from ..timedomain.simulate import DIVERGENCE_FACTOR, SimulationResult, SimulationSpec

    problem = load_problem(args.problem)
    if (args.kp is None) != (args.wc is None) or (args.kd is not None and args.kp is None):
        raise ValidationError("give --kp and --wc together (and --kd only with them), or none to tune")
    spec = SimulationSpec(delay_samples=args.delay_samples)
    start = time.perf_counter()
    given = None
    if args.kp is not None:  # every option is checked before anything is written or run
        with design_options():
            given = evaluate(problem, Kp=args.kp, Kd=args.kd, wc=args.wc, check=False).design
        try:
            check_sample_time(spec.Ts, given.wc)
        except ValidationError as err:
            raise ValidationError(f"--wc must be below pi / Ts = {math.pi / spec.Ts:.5g} rad/s at the "
                                  f"simulation's Ts = {spec.Ts:g} s, got {given.wc:g}") from err
    check_simulate_budget(args.duration, args.delay_samples)
    check_writable(args.out)
    if given is None:
        progress(f"tune {problem.name}: grid guess, NLP solve, exact check, cross-check ...")
        design, source = Tuner().tune(problem).design, "tuned"
    else:
        design, source = given, "given"
    t_design = time.perf_counter() - start
    variants = ex.comparison_designs(design, spec)
    runs = ex.chirp_experiment(problem, variants, spec, duration=args.duration, seed=args.seed,
                               progress=progress, budget=None)  # the whole command is checked above
    t_chirp = time.perf_counter() - start - t_design
    load = ex.smallest_load(problem)
    band = (ex.CHIRP_BAND_HZ[0], min(ex.CHIRP_BAND_HZ[1], 0.45 / spec.Ts))
    out: dict[str, Any] = {"problem": problem.name, "design_source": source, "load_I_l": load.I_l,
                           "duration_s": args.duration, "delay_samples": args.delay_samples,
                           "seed": args.seed, "controllers": {}}
    rows: list[tuple[str, Any, Any, list[tuple[str, SimulationResult]]]] = []
    fig_frf = None
    base = problem.spec()
    for i, (name, v) in enumerate(variants.items()):
        sp = v.spec or spec
        progress(f"steps and FRF {i + 1}/{len(variants)}: {name} ...")
        loop = base if v.filt is None else dataclasses.replace(base, filt=v.filt)
        delay_s = sp.delay_samples * sp.Ts + sp.computation_delay_s
        st = ex.step_experiment(problem, v.design, sp, seed=args.seed, filt=v.filt)
        named = [("chirp", runs[name]), ("reference step", st.reference_run),
                 ("disturbance step", st.disturbance_run)]
        diverged = [(label, res) for label, res in named if res.diverged]
        frf = None
        if not runs[name].diverged:  # a diverged run's spectra are of NaN
            nperseg = min(runs[name].r.size, max(256, round(4.096 / sp.Ts)))
            w, h = ex.frf_estimate(runs[name], nperseg, band_hz=band)
            _, coh = ex.frf_coherence(runs[name], nperseg, band_hz=band)
            mask = coh > 0.9
            frf = ex.frf_error(w, h, loop, v.design, load, delay_s=delay_s, mask=mask) if mask.any() else None
            if name == "seaopt":
                fig_frf = time_plots.frf_overlay(w, h, loop, v.design, load, delay_s)
        out["controllers"][name] = {
            "design": v.design.as_dict(), "dob": v.filt is not NO_DOB, "delay_s": delay_s,
            "step_reference": dataclasses.asdict(st.reference),
            "step_disturbance": dataclasses.asdict(st.disturbance), "frf_error": frf,
            "diverged": [{"run": label, "t_s": res.diverged_at_s, "message": res.message}
                         for label, res in diverged]}
        rows.append((name, st, frf, diverged))
    t_rest = time.perf_counter() - start - t_design - t_chirp
    out["diverged"] = any(row[3] for row in rows)
    out["timing_s"] = {"design": t_design, "chirp": t_chirp, "steps_frf": t_rest}
    progress("figures and simulate.json ...")
    paths = []
    bounded = {k: r for k, r in runs.items() if not r.diverged}  # a diverged run would set the scale
    if bounded:
        t0 = min(10.0, 0.05 * args.duration)
        paths.append(save(time_plots.time_window(bounded, t0, t0 + min(0.5, 0.05 * args.duration)),
                          Path(args.out) / "chirp_window.png"))
    if fig_frf is not None:
        paths.append(save(fig_frf, Path(args.out) / "frf.png"))
    js = Path(args.out) / "simulate.json"
    try:
        js.write_text(json.dumps(json_ready(out), indent=2, allow_nan=False) + "\n")
    except OSError as err:
        raise SeaoptError(f"cannot write {js}: {err.strerror or err}") from err
    print(f"design ({source}): Kp = {design.Kp:.4g}, Kd = {design.Kd:.4g} s, wc = {design.wc:.4g} rad/s; "
          f"I_l = {load.I_l:g} kg m^2, chirp {args.duration:g} s, delay {args.delay_samples} samples")
    print(f"{'controller':<10} {'OS [%]':>7} {'Ts2% [s]':>9} {'e_ss [Nm]':>10} {'dist pk [%]':>11} "
          f"{'FRF dB':>7} {'FRF deg':>8}")
    for name, st, frf, diverged in rows:
        if diverged:  # no metric of an unbounded loop means anything
            label, res = diverged[0]  # the chirp if it diverged, else a step
            print(f"{name:<10} diverged (its {label} run at t = {res.diverged_at_s:.4g} s)")
            continue
        e_db = f"{frf['max_mag_error_db']:.2f}" if frf else "-"
        e_deg = f"{frf['max_phase_error_deg']:.1f}" if frf else "-"
        print(f"{name:<10} {st.reference.overshoot_pct:7.2f} {st.reference.settling_time_s:9.4f} "
              f"{st.reference.steady_state_error:10.4f} {st.disturbance.overshoot_pct:11.2f} "
              f"{e_db:>7} {e_deg:>8}")
    for p in [*paths, js]:
        progress.done(f"saved {p}")
    if out["diverged"]:  # one line: a diverged run per controller (every one of them: simulate.json)
        where = ", ".join(f"{name} (its {diverged[0][0]} run at t = {diverged[0][1].diverged_at_s:.4g} s)"
                          for name, _, _, diverged in rows if diverged)
        print(f"seaopt: the closed loop diverged for {where}: |y| beyond {DIVERGENCE_FACTOR:g} x the input "
              "scale or not finite", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK
