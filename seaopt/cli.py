"""Command-line interface: ``seaopt tune``, ``evaluate``, ``report``, ``simulate`` and ``mu``.

Exit status (:data:`EXIT_STATUS`): 0 done and every check passed; 1 a requirement is violated, the
python-control cross-check disagrees or a simulated loop diverged; 2 bad input (one line on
stderr). Work that takes more than about 2 s says what it is doing on stderr, one stage per line
with the elapsed time (:class:`Progress`), unless ``--quiet`` or ``--json``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import sys
import textwrap
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any, NoReturn

from .errors import SeaoptError, ValidationError
from .evaluate import evaluate, json_ready
from .problem import load_problem
from .references import PREVIOUS_DESIGN, REPORT_DESIGN
from .report.text import evaluation_text, tune_text
from .tuning.solve import Tuner

if TYPE_CHECKING:  # the simulator is imported by the commands that simulate
    from .timedomain.sim_budget import SimulationCost

__all__ = ["main", "Progress", "EXIT_STATUS", "check_writable"]

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2
EXIT_STATUS = """\
exit status:
  0  done: every requirement holds, the cross-check agrees, every simulated loop stayed bounded
  1  a requirement is violated or no feasible optimum was found (tune, evaluate), the
     python-control cross-check disagrees (tune, evaluate), or a simulated loop diverged (simulate)
  2  bad input: an option out of range, a malformed problem file, an unwritable output
     directory, or a simulation over the budget of {budget}; one line on stderr"""

SEED_MAX = 2**32 - 1  # numpy's SeedSequence takes any integer; a 32-bit seed is what people write down
DURATION_MIN = 0.01  # [s] 40 samples at 4 kHz: the shortest chirp an FRF estimate (16 samples) can use
DELAY_SAMPLES_MAX = 10**6  # the SimulationSpec's own bound; the budget refuses far less (see --help)
#: the options that set a Design's fields: its own range check names the field, the CLI the option
_DESIGN_OPTIONS = {"`design.Kp`": "--kp", "`design.Kd`": "--kd", "`design.wc`": "--wc"}
#: [s] of seaopt simulate besides the chirps: tuning the design, 8 short step runs, 2 figures (2-4 s)
SIMULATE_FIXED_S = 5.0
#: stage lines are shown once a command has run this long [s]; a silent stage is repeated this often [s]
PROGRESS_AFTER_S = 2.0
PROGRESS_HEARTBEAT_S = 10.0


class _UsageError(SeaoptError):
    """A command line argparse cannot parse: reported in one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    """``argparse`` that raises instead of printing the usage and exiting (one-line errors)."""

    def error(self, message: str) -> NoReturn:
        raise _UsageError(f"{message} (see `{self.prog} --help`)")


def _number(option: str, lo: float = -math.inf, hi: float = math.inf, *, lo_open: bool = False,
            unit: str = "") -> Callable[[str], float]:
    """Parse a finite float in ``[lo, hi]`` (``(lo, hi]`` with ``lo_open``; default: any finite)."""
    if math.isfinite(hi):
        span = f" in {'(' if lo_open else '['}{lo:g}, {hi:g}]"
    elif math.isfinite(lo):
        span = f" {'>' if lo_open else '>='} {lo:g}"
    else:
        span = ""
    span += f" {unit}" if unit and span else ""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not (math.isfinite(value) and (lo < value if lo_open else lo <= value) and value <= hi):
            raise argparse.ArgumentTypeError(f"must be a finite number{span}, got {text!r}")
        return value

    parse.__name__ = option  # argparse names the type in some messages
    return parse


def _integer(option: str, lo: int, hi: int | None = None, *, limit: str = "") -> Callable[[str], int]:
    """Parse an integer in ``[lo, hi]`` (``hi`` ``None``: ``>= lo``), ``limit`` naming a further bound."""
    span = (f">= {lo}" if hi is None else f"in [{lo}, {hi}]") + limit

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = lo - 1
        if not (lo <= value and (hi is None or value <= hi)):
            raise argparse.ArgumentTypeError(f"must be an integer {span}, got {text!r}")
        return value

    parse.__name__ = option
    return parse


def _common(sub: argparse.ArgumentParser, *, json_flag: bool) -> None:
    sub.add_argument("problem", help="problem file (TOML), e.g. problems/paper.toml")
    if json_flag:
        sub.add_argument("--json", action="store_true",
                         help="print one JSON object instead of tables (and no stage lines)")
    sub.add_argument("--quiet", action="store_true", help="no stage lines on stderr")


def _parser() -> argparse.ArgumentParser:
    from .timedomain.sim_budget import DEFAULT_BUDGET

    status = EXIT_STATUS.format(budget=DEFAULT_BUDGET.describe())
    kw: dict[str, Any] = {"epilog": status, "formatter_class": argparse.RawDescriptionHelpFormatter}
    about = ("Tune and evaluate DOB torque controllers of series-elastic actuators. Work longer than about "
             "2 s prints stage lines with elapsed times on stderr (not with --quiet or --json).")
    parser = _Parser(prog="seaopt", description=textwrap.fill(about, 96), **kw)  # raw formatter: wrap here
    sub = parser.add_subparsers(dest="command", required=True)
    ev = sub.add_parser("evaluate", help="exact metrics and requirement checks of one design", **kw)
    _common(ev, json_flag=True)
    ev.add_argument("--kp", type=_number("--kp"), required=True, help="proportional gain K_p [-], >= 0")
    ev.add_argument("--kd", type=_number("--kd"), default=None,
                    help="derivative gain K_d [s], >= 0 (default: the damping rule, as --kd-rule says)")
    ev.add_argument("--kd-rule", choices=("fit", "exact"), default="fit",
                    help="K_d from the damping rule's polynomial fit (the one tune uses; default) or exact")
    ev.add_argument("--wc", type=_number("--wc"), required=True, help="DOB filter cut-off w_c [rad/s], > 0")
    ev.add_argument("--no-check", action="store_true", help="skip the python-control cross-check")
    tu = sub.add_parser("tune", help="optimise the design (CasADi + IPOPT) and check it exactly", **kw)
    _common(tu, json_flag=True)
    tu.add_argument("--mode", choices=("rule", "free"), default="rule",
                    help="Kd from the damping-rule fit (default) or a free variable with damping >= zeta")
    tu.add_argument("--plot", metavar="DIR", default=None,
                    help="save the objective landscape (report Fig. 7) as DIR/landscape.png")
    rp = sub.add_parser("report", help="regenerate the source report's comparisons, tables and figures", **kw)
    _common(rp, json_flag=False)
    rp.add_argument("--out", required=True, metavar="DIR",
                    help="output directory (report.md, results.json, PNGs)")
    si = sub.add_parser("simulate", help="time-domain chirp and step simulations (report section VI)",
                        epilog=_simulate_epilog() + "\n\n" + status,
                        formatter_class=argparse.RawDescriptionHelpFormatter)
    _common(si, json_flag=False)
    si.add_argument("--kp", type=_number("--kp"), default=None,
                    help="K_p [-], >= 0 (default: tune the optimum)")
    si.add_argument("--kd", type=_number("--kd"), default=None, help="K_d [s], >= 0 (default: damping rule)")
    si.add_argument("--wc", type=_number("--wc"), default=None,
                    help="w_c [rad/s] (with --kp), below pi / Ts = 12566 rad/s")
    si.add_argument("--duration", type=_number("--duration", DURATION_MIN, unit="s (at most the budget's)"),
                    default=200.0,
                    help=f"chirp length [s], >= {DURATION_MIN:g} and within the budget (default 200)")
    si.add_argument("--delay-samples", type=_integer("--delay-samples", 0, DELAY_SAMPLES_MAX,
                                                     limit=" (the budget allows fewer)"), default=0,
                    help="loop delay in samples, an integer >= 0 within the budget (default 0)")
    si.add_argument("--seed", type=_integer("--seed", 0, SEED_MAX), default=0,
                    help=f"noise seed, an integer in [0, {SEED_MAX}] (default 0)")
    si.add_argument("--out", required=True, metavar="DIR",
                    help="output directory (chirp_window.png, frf.png, simulate.json)")
    mu = sub.add_parser("mu", help="mu-analysis over the load range, the mu NLP and optionally D-K synthesis",
                        **kw)
    _common(mu, json_flag=False)
    mu.add_argument("--synthesize", action="store_true",
                    help="also run the D-K mu-synthesis of the report's section 3.2 and check its controller")
    mu.add_argument("--out", required=True, metavar="DIR", help="output directory (mu.md, mu.json, PNGs)")
    return parser


class Progress:
    """Stage lines ``[  1.2 s] message`` on stderr for work that takes a while.

    Lines of a command that has run for less than ``after_s`` are held back and shown, with
    their own times, once it has run that long: a quick command prints nothing. A stage that
    stays silent for ``heartbeat_s`` is repeated ("still: ...") every ``heartbeat_s``, since
    some work (a D-K iteration, an IPOPT solve) cannot report from inside. ``quiet`` prints
    nothing. Use it as a context manager: leaving stops the watcher thread.

    Parameters
    ----------
    quiet : bool
        Print nothing.
    after_s : float, optional
        Hold lines back until the command has run this long [s] (default :data:`PROGRESS_AFTER_S`).
    heartbeat_s : float, optional
        Repeat a stage after this many silent seconds [s] (default :data:`PROGRESS_HEARTBEAT_S`).
    """

    def __init__(self, quiet: bool = False, *, after_s: float | None = None,
                 heartbeat_s: float | None = None) -> None:
        self._start = time.perf_counter()
        self._quiet = quiet
        self._after = PROGRESS_AFTER_S if after_s is None else after_s
        self._beat = PROGRESS_HEARTBEAT_S if heartbeat_s is None else heartbeat_s
        self._held: list[tuple[float, str]] = []
        self._shown = False
        self._stage = ""  # the current stage, repeated by the heartbeat ("" after a final line)
        self._last = 0.0  # time of the last line printed [s]
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def __enter__(self) -> Progress:
        if not self._quiet:
            self._thread = threading.Thread(target=self._watch, name="seaopt-progress", daemon=True)
            self._thread.start()
        return self

    def __exit__(self, kind: type[BaseException] | None, err: BaseException | None,
                 tb: TracebackType | None) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()

    def elapsed(self) -> float:
        """Seconds since the command started."""
        return time.perf_counter() - self._start

    def __call__(self, message: str) -> None:
        """A stage line, shown now if the command has been running for ``after_s``, else held back."""
        if self._quiet:
            return
        now = self.elapsed()
        with self._lock:
            self._stage = message
            if self._shown or now >= self._after:
                self._flush()
                self._print(now, message)
            else:
                self._held.append((now, message))

    def done(self, message: str) -> None:
        """A final line ("wrote ..."), shown whether or not the command was quick."""
        if self._quiet:
            return
        now = self.elapsed()
        with self._lock:
            self._stage = ""
            if self._shown or now >= self._after:  # the held lines first, in order
                self._flush()
            self._print(now, message)

    def _print(self, at: float, message: str) -> None:
        print(f"[{at:5.1f} s] {message}", file=sys.stderr, flush=True)
        self._last = max(self._last, at)

    def _flush(self) -> None:
        self._shown = True
        for at, message in self._held:
            self._print(at, message)
        self._held.clear()

    def _watch(self) -> None:
        if self._stop.wait(max(0.0, self._after - self.elapsed())):
            return
        with self._lock:
            self._flush()
        while not self._stop.wait(0.5):
            now = self.elapsed()
            with self._lock:
                if self._stage and now - self._last >= self._beat:
                    self._print(now, f"still: {self._stage}")


def _mu(args: argparse.Namespace, progress: Progress) -> int:
    problem = load_problem(args.problem)
    check_writable(args.out)
    from .report.mu import write_mu

    path = write_mu(problem, args.out, synthesize=args.synthesize, progress=progress)
    progress.done(f"wrote {path}")
    return EXIT_OK


def _report(args: argparse.Namespace, progress: Progress) -> int:
    problem = load_problem(args.problem)
    check_writable(args.out)
    from .report.build import write_report

    path = write_report(problem, args.out, progress)
    progress.done(f"wrote {path}")
    return EXIT_OK


def _tune(args: argparse.Namespace, progress: Progress) -> int:
    problem = load_problem(args.problem)
    if args.plot is not None:
        check_writable(args.plot)
    tuner = Tuner(mode=args.mode)
    # Tuner.tune runs its stages in one call: name them here, report how it ended after
    progress(f"tune {problem.name} ({args.mode} mode): grid guess, IPOPT solve, exact check, "
             "python-control cross-check ...")
    result = tuner.tune(problem)
    info = result.solver
    progress(f"  {result.status}: {info.iterations} IPOPT iterations in {info.solves} solve(s), "
             f"build {info.build_s:.2f} s, solve {info.solve_s:.2f} s")
    progress("exact metrics of the report's and the previous design ...")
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

        progress("objective landscape figure ...")
        fig = plots.objective_landscape(problem, tuner.kd_of(problem), result=result)
        path = plots.save(fig, Path(args.plot) / "landscape.png")
        progress.done(f"saved {path}")
    return EXIT_OK if result.success else EXIT_FAILED


@contextlib.contextmanager
def _design_options() -> Iterator[None]:
    """Name the option in a design's range error (``--wc: `design.wc` must be in ...``)."""
    try:
        yield
    except ValidationError as err:
        option = next((o for field, o in _DESIGN_OPTIONS.items() if str(err).startswith(field)), None)
        if option is None:
            raise
        raise ValidationError(f"{option}: {err}") from err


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


def _evaluate(args: argparse.Namespace, progress: Progress) -> int:
    problem = load_problem(args.problem)
    what = "exact metrics" + ("" if args.no_check else " and the python-control cross-check")
    progress(f"evaluate {problem.name}: {what} at {len(problem.loads)} load(s) ...")
    with _design_options():
        ev = evaluate(problem, Kp=args.kp, Kd=args.kd, wc=args.wc, kd_rule=args.kd_rule,
                      check=not args.no_check)
    if args.json:
        print(json.dumps(ev.to_dict(), indent=2, allow_nan=False))
    else:
        print(evaluation_text(ev))
    # both verdicts are in the output already; the status lets scripts act on them
    return EXIT_OK if ev.feasible and (ev.check is None or ev.check.agrees) else EXIT_FAILED


# ----------------------------------------------------------------------------------- simulate

def _simulate_cost(duration: float, delay: int) -> SimulationCost:
    """Estimated memory and time of ``seaopt simulate`` (:mod:`seaopt.timedomain.sim_budget`)."""
    from .timedomain.chirp_runs import chirp_cost, comparison_designs
    from .timedomain.sim_budget import SimulationCost, analysis_cost, run_cost
    from .timedomain.simulation_spec import SimulationSpec

    spec = SimulationSpec(delay_samples=int(delay))
    variants = comparison_designs(PREVIOUS_DESIGN, spec)  # the cost depends on their structure only
    n = round(duration / spec.Ts)
    steps = round(2.0 / spec.Ts)  # step_experiment's default duration, two runs per controller
    cost = chirp_cost(variants, spec, duration) + analysis_cost(n, len(variants))
    for v in variants.values():
        cost += run_cost(2 * steps, (v.spec or spec).delay_samples)
    return cost + SimulationCost(0.0, SIMULATE_FIXED_S)


def _largest(fits: Callable[[float], bool], lo: float, hi: float, integer: bool) -> float:
    """Largest ``x`` in ``[lo, hi]`` with ``fits(x)`` (true up to a point), by bisection; NaN if none."""
    if not fits(lo):
        return math.nan
    if fits(hi):
        return hi
    while hi - lo > (1.0 if integer else 1e-3 * lo):
        mid = (lo + hi) // 2 if integer else 0.5 * (lo + hi)
        lo, hi = (mid, hi) if fits(mid) else (lo, mid)
    return lo


def _limits(duration: float, delay: int) -> tuple[float, float]:
    """Longest ``--duration`` at this delay, and most ``--delay-samples`` at this duration, within budget."""
    from .timedomain.sim_budget import DEFAULT_BUDGET

    longest = _largest(lambda d: _simulate_cost(d, delay).fits(DEFAULT_BUDGET), DURATION_MIN, duration, False)
    deepest = _largest(lambda n: _simulate_cost(duration, int(n)).fits(DEFAULT_BUDGET), 0, delay, True)
    return longest, deepest


def _check_budget(duration: float, delay: int) -> None:
    """Refuse, before anything is computed, a ``seaopt simulate`` over the budget; say what would fit."""
    from .timedomain.sim_budget import DEFAULT_BUDGET

    cost = _simulate_cost(duration, delay)
    if cost.fits(DEFAULT_BUDGET):
        return
    longest, deepest = _limits(duration, delay)
    fits = []
    if math.isfinite(deepest):
        fits.append(f"--delay-samples at most {deepest:.0f} at --duration {duration:g} s")
    if math.isfinite(longest):
        fits.append(f"--duration at most {longest:.4g} s at --delay-samples {delay}")
    if not fits:  # both are too large on their own
        no_delay, shortest = _limits(duration, 0)[0], _limits(DURATION_MIN, delay)[1]
        fits.append(f"--duration at most {no_delay:.4g} s and --delay-samples at most {shortest:.0f}")
    raise ValidationError(f"--duration {duration:g} s with --delay-samples {delay} needs an estimated "
                          f"{cost.describe()}, over the budget of {DEFAULT_BUDGET.describe()}; it fits with "
                          + ", or ".join(fits))


def _simulate_epilog() -> str:
    """The simulate budget and what it allows (from the cost model, so the numbers stay true)."""
    from .timedomain.sim_budget import DEFAULT_BUDGET
    from .timedomain.simulate import DIVERGENCE_FACTOR

    longest, deepest = _limits(1e6, 0)[0], _limits(200.0, DELAY_SAMPLES_MAX)[1]
    budget = (f"budget: a simulation whose estimated memory or time exceeds {DEFAULT_BUDGET.describe()} is "
              f"refused up front (exit 2) with the estimate: at most about {longest:.0f} s of chirp without "
              f"a delay, {deepest:.0f} delay samples with the default 200 s (the delay line is compiled into "
              "the update, ~0.4 MiB and ~10 ms per delay sample).")
    diverged = (f"divergence: a closed loop whose torque exceeds {DIVERGENCE_FACTOR:g} x the input scale, or "
                "overflows, is reported in one line on stderr (controller, run, time); its metrics are "
                "printed as 'diverged' (null in simulate.json) and the exit status is 1.")
    return "\n\n".join(textwrap.fill(p, 96) for p in (budget, diverged))  # the raw formatter keeps lines


def _simulate(args: argparse.Namespace, progress: Progress) -> int:
    import dataclasses

    from .loop.controller import NO_DOB
    from .plots import save
    from .plots import time as time_plots
    from .timedomain import experiments as ex
    from .timedomain.discretize import check_sample_time
    from .timedomain.simulate import DIVERGENCE_FACTOR, SimulationResult, SimulationSpec

    problem = load_problem(args.problem)
    if (args.kp is None) != (args.wc is None) or (args.kd is not None and args.kp is None):
        raise ValidationError("give --kp and --wc together (and --kd only with them), or none to tune")
    spec = SimulationSpec(delay_samples=args.delay_samples)
    start = time.perf_counter()
    given = None
    if args.kp is not None:  # every option is checked before anything is written or run
        with _design_options():
            given = evaluate(problem, Kp=args.kp, Kd=args.kd, wc=args.wc, check=False).design
        try:
            check_sample_time(spec.Ts, given.wc)
        except ValidationError as err:
            raise ValidationError(f"--wc must be below pi / Ts = {math.pi / spec.Ts:.5g} rad/s at the "
                                  f"simulation's Ts = {spec.Ts:g} s, got {given.wc:g}") from err
    _check_budget(args.duration, args.delay_samples)
    check_writable(args.out)
    if given is None:
        progress(f"tune {problem.name}: grid guess, IPOPT solve, exact check, cross-check ...")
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


_COMMANDS: dict[str, Callable[[argparse.Namespace, Progress], int]] = {
    "tune": _tune, "evaluate": _evaluate, "report": _report, "simulate": _simulate, "mu": _mu}


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit status (:data:`EXIT_STATUS`; bad input: 2 and a one-line message)."""
    try:
        args = _parser().parse_args(argv)
        with Progress(quiet=args.quiet or getattr(args, "json", False)) as progress:
            return _COMMANDS[args.command](args, progress)
    except SeaoptError as err:
        print(f"seaopt: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
