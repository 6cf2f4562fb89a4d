"""Command-line interface: ``seaopt tune``, ``evaluate``, ``report``, ``simulate`` and ``mu``."""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from .errors import SeaoptError
from .evaluate import evaluate, json_ready
from .problem import load_problem
from .references import PREVIOUS_DESIGN, REPORT_DESIGN
from .report.text import evaluation_text, tune_text
from .tuning.solve import Tuner

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="seaopt", description="Tune and evaluate DOB torque controllers of series-elastic actuators."
    )
    sub = parser.add_subparsers(dest="command", required=True)
    ev = sub.add_parser("evaluate", help="exact metrics and requirement checks of one design")
    ev.add_argument("problem", help="problem file (TOML), e.g. problems/paper.toml")
    ev.add_argument("--kp", type=float, required=True, help="proportional gain K_p [-]")
    ev.add_argument("--kd", type=float, default=None,
                    help="derivative gain K_d [s] (default: the damping rule, as --kd-rule says)")
    ev.add_argument("--kd-rule", choices=("fit", "exact"), default="fit",
                    help="K_d from the damping rule's polynomial fit (the one tune uses; default) or exact")
    ev.add_argument("--wc", type=float, required=True, help="DOB filter cut-off w_c [rad/s]")
    ev.add_argument("--json", action="store_true", help="print one JSON object instead of tables")
    ev.add_argument("--no-check", action="store_true", help="skip the python-control cross-check")
    tu = sub.add_parser("tune", help="optimise the design (CasADi + IPOPT) and check it exactly")
    tu.add_argument("problem", help="problem file (TOML), e.g. problems/paper.toml")
    tu.add_argument("--mode", choices=("rule", "free"), default="rule",
                    help="Kd from the damping-rule fit (default) or a free variable with damping >= zeta")
    tu.add_argument("--json", action="store_true", help="print one JSON object instead of tables")
    tu.add_argument("--plot", metavar="DIR", default=None,
                    help="save the objective landscape (report Fig. 7) as DIR/landscape.png")
    rp = sub.add_parser("report", help="regenerate the source report's comparisons, tables and figures")
    rp.add_argument("problem", help="problem file (TOML), e.g. problems/paper.toml")
    rp.add_argument("--out", required=True, metavar="DIR",
                    help="output directory (report.md, results.json, PNGs)")
    si = sub.add_parser("simulate", help="time-domain chirp and step simulations (report section VI)")
    si.add_argument("problem", help="problem file (TOML), e.g. problems/paper.toml")
    si.add_argument("--kp", type=float, default=None, help="K_p [-] (default: tune the optimum)")
    si.add_argument("--kd", type=float, default=None, help="K_d [s] (default: damping rule)")
    si.add_argument("--wc", type=float, default=None, help="w_c [rad/s] (with --kp)")
    si.add_argument("--duration", type=float, default=200.0, help="chirp length [s] (default 200)")
    si.add_argument("--delay-samples", type=int, default=0, help="loop delay in samples (default 0)")
    si.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    si.add_argument("--out", required=True, metavar="DIR",
                    help="output directory (chirp_window.png, frf.png, simulate.json)")
    mu = sub.add_parser("mu", help="mu-analysis over the load range, the mu NLP and optionally D-K synthesis")
    mu.add_argument("problem", help="problem file (TOML), e.g. problems/paper.toml")
    mu.add_argument("--synthesize", action="store_true",
                    help="also run the D-K mu-synthesis of the report's section 3.2 and check its controller")
    mu.add_argument("--out", required=True, metavar="DIR", help="output directory (mu.md, mu.json, PNGs)")
    return parser


def _progress() -> Callable[[str], None]:
    start = time.perf_counter()

    def progress(message: str) -> None:
        print(f"[{time.perf_counter() - start:5.1f} s] {message}", file=sys.stderr, flush=True)

    return progress


def _mu(args: argparse.Namespace) -> int:
    problem = load_problem(args.problem)
    check_writable(args.out)
    from .report.mu import write_mu

    progress = _progress()
    path = write_mu(problem, args.out, synthesize=args.synthesize, progress=progress)
    progress(f"wrote {path}")
    return 0


def _report(args: argparse.Namespace) -> int:
    problem = load_problem(args.problem)
    check_writable(args.out)
    from .report.build import write_report

    progress = _progress()
    path = write_report(problem, args.out, progress)
    progress(f"wrote {path}")
    return 0


def _tune(args: argparse.Namespace) -> int:
    problem = load_problem(args.problem)
    if args.plot is not None:
        check_writable(args.plot)
    tuner = Tuner(mode=args.mode)
    result = tuner.tune(problem)
    rows = [
        (label, evaluate(problem, Kp=d.Kp, Kd=d.Kd, wc=d.wc, check=False))
        for label, d in (("report", REPORT_DESIGN), ("previous H-inf", PREVIOUS_DESIGN))
    ] + [("seaopt", result.evaluation)]
    if args.json:
        data = result.to_dict()
        data["comparison"] = {label: {"design": ev.design.as_dict(), "objective": ev.objective,
                                      "feasible": ev.feasible, "violated": list(ev.violated)}
                              for label, ev in rows}
        print(json.dumps(data, indent=2, allow_nan=False))
    else:
        print(tune_text(result, rows))
    if args.plot is not None:
        from . import plots

        fig = plots.objective_landscape(problem, tuner.kd_of(problem), result=result)
        path = plots.save(fig, Path(args.plot) / "landscape.png")
        print(f"saved {path}", file=sys.stderr)
    return 0 if result.success else 1


def check_writable(directory: str) -> None:
    """Create ``directory`` if needed and fail early, in one line, if it cannot be written."""
    path = Path(directory)
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".seaopt-write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as err:
        raise SeaoptError(f"cannot write to {path}: {err.strerror or err}") from err


def _evaluate(args: argparse.Namespace) -> int:
    problem = load_problem(args.problem)
    ev = evaluate(problem, Kp=args.kp, Kd=args.kd, wc=args.wc, kd_rule=args.kd_rule, check=not args.no_check)
    if args.json:
        print(json.dumps(ev.to_dict(), indent=2, allow_nan=False))
    else:
        print(evaluation_text(ev))
    return 0


def _simulate(args: argparse.Namespace) -> int:
    import dataclasses
    import math

    from .errors import ValidationError
    from .loop.controller import NO_DOB
    from .plots import save
    from .plots import time as time_plots
    from .timedomain import experiments as ex
    from .timedomain.simulate import SimulationSpec

    problem = load_problem(args.problem)
    if (args.kp is None) != (args.wc is None) or (args.kd is not None and args.kp is None):
        raise ValidationError("give --kp and --wc together (and --kd only with them), or none to tune")
    if not (math.isfinite(args.duration) and args.duration > 0.0):
        raise ValidationError(f"--duration must be > 0 s, got {args.duration!r}")
    check_writable(args.out)
    start = time.perf_counter()
    if args.kp is None:
        tuned = Tuner().tune(problem)
        design, source = tuned.design, "tuned"
    else:
        design, source = evaluate(problem, Kp=args.kp, Kd=args.kd, wc=args.wc, check=False).design, "given"
    t_design = time.perf_counter() - start
    spec = SimulationSpec(delay_samples=args.delay_samples)
    variants = ex.comparison_designs(design, spec)
    runs = ex.chirp_experiment(problem, variants, spec, duration=args.duration, seed=args.seed)
    t_chirp = time.perf_counter() - start - t_design
    load = ex.smallest_load(problem)
    band = (ex.CHIRP_BAND_HZ[0], min(ex.CHIRP_BAND_HZ[1], 0.45 / spec.Ts))
    out: dict[str, object] = {"problem": problem.name, "design_source": source, "load_I_l": load.I_l,
                              "duration_s": args.duration, "delay_samples": args.delay_samples,
                              "controllers": {}}
    rows = []
    base = problem.spec()
    for name, v in variants.items():
        sp = v.spec or spec
        loop = base if v.filt is None else dataclasses.replace(base, filt=v.filt)
        delay_s = sp.delay_samples * sp.Ts + sp.computation_delay_s
        nperseg = min(runs[name].r.size, max(256, round(4.096 / sp.Ts)))
        w, h = ex.frf_estimate(runs[name], nperseg, band_hz=band)
        _, coh = ex.frf_coherence(runs[name], nperseg, band_hz=band)
        mask = coh > 0.9
        frf = ex.frf_error(w, h, loop, v.design, load, delay_s=delay_s, mask=mask) if mask.any() else None
        st = ex.step_experiment(problem, v.design, sp, seed=args.seed, filt=v.filt)
        entry = {"design": v.design.as_dict(), "dob": v.filt is not NO_DOB, "delay_s": delay_s,
                 "step_reference": dataclasses.asdict(st.reference),
                 "step_disturbance": dataclasses.asdict(st.disturbance), "frf_error": frf}
        out["controllers"][name] = entry  # type: ignore[index]
        rows.append((name, st, frf))
        if name == "seaopt":
            fig_frf = time_plots.frf_overlay(w, h, loop, v.design, load, delay_s)
    t_rest = time.perf_counter() - start - t_design - t_chirp
    out["timing_s"] = {"design": t_design, "chirp": t_chirp, "steps_frf": t_rest}
    t0 = min(10.0, 0.05 * args.duration)
    paths = [save(time_plots.time_window(runs, t0, t0 + min(0.5, 0.05 * args.duration)),
                  Path(args.out) / "chirp_window.png"),
             save(fig_frf, Path(args.out) / "frf.png")]
    js = Path(args.out) / "simulate.json"
    try:
        js.write_text(json.dumps(json_ready(out), indent=2, allow_nan=False) + "\n")
    except OSError as err:
        raise SeaoptError(f"cannot write {js}: {err.strerror or err}") from err
    print(f"design ({source}): Kp = {design.Kp:.4g}, Kd = {design.Kd:.4g} s, wc = {design.wc:.4g} rad/s; "
          f"I_l = {load.I_l:g} kg m^2, chirp {args.duration:g} s")
    print(f"{'controller':<10} {'OS [%]':>7} {'Ts2% [s]':>9} {'e_ss [Nm]':>10} {'dist pk [%]':>11} "
          f"{'FRF dB':>7} {'FRF deg':>8}")
    for name, st, frf in rows:
        e_db = f"{frf['max_mag_error_db']:.2f}" if frf else "-"
        e_deg = f"{frf['max_phase_error_deg']:.1f}" if frf else "-"
        print(f"{name:<10} {st.reference.overshoot_pct:7.2f} {st.reference.settling_time_s:9.4f} "
              f"{st.reference.steady_state_error:10.4f} {st.disturbance.overshoot_pct:11.2f} "
              f"{e_db:>7} {e_deg:>8}")
    for p in [*paths, js]:
        print(f"saved {p}", file=sys.stderr)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit status (2 for bad input, with a one-line message)."""
    args = _parser().parse_args(argv)
    try:
        command = {"tune": _tune, "evaluate": _evaluate, "report": _report,
                   "simulate": _simulate, "mu": _mu}[args.command]
        return command(args)
    except SeaoptError as err:
        print(f"seaopt: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
