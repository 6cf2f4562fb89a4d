"""The commands ``seaopt evaluate``, ``tune``, ``report`` and ``mu`` (simulate: :mod:`seaopt.cli.simulate`).

Each command takes the parsed arguments and a :class:`~seaopt.cli.progress.Progress` and returns
the exit status (:data:`EXIT_OK`, :data:`EXIT_FAILED`); bad input raises a
:class:`~seaopt.errors.SeaoptError`, which :func:`seaopt.cli.main` prints in one line (exit
:data:`EXIT_BAD_INPUT`).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
from collections.abc import Iterator
from pathlib import Path

from ..errors import SeaoptError, ValidationError
from ..evaluate import evaluate
from ..goals.view import GoalView
from ..loop.controller import Design
from ..problem import TuningProblem, load_problem
from ..references import PREVIOUS_DESIGN, REPORT_DESIGN
from ..report.text import evaluation_text, tune_text
from ..tuning.solve import Tuner
from .progress import Progress

__all__ = [
    "EXIT_OK",
    "EXIT_FAILED",
    "EXIT_BAD_INPUT",
    "DESIGN_OPTIONS",
    "check_writable",
    "design_options",
    "goal_views",
    "run_evaluate",
    "run_tune",
    "run_report",
    "run_mu",
]

#: exit statuses: done and every check passed; a verdict against the design; bad input
EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2
#: the options that set a Design's fields: its own range check names the field, the CLI the option
DESIGN_OPTIONS = {"`design.Kp`": "--kp", "`design.Kd`": "--kd", "`design.wc`": "--wc"}


def run_mu(args: argparse.Namespace, progress: Progress) -> int:
    """``seaopt mu``: mu-analysis (and with ``--synthesize`` D-K synthesis) written to ``args.out``."""
    problem = load_problem(args.problem)
    check_writable(args.out)
    from ..report.mu import write_mu

    path = write_mu(problem, args.out, synthesize=args.synthesize, progress=progress)
    progress.done(f"wrote {path}")
    return EXIT_OK


def run_report(args: argparse.Namespace, progress: Progress) -> int:
    """``seaopt report``: the source report's comparisons, tables and figures written to ``args.out``."""
    problem = load_problem(args.problem)
    check_writable(args.out)
    from ..report.build import write_report

    path = write_report(problem, args.out, progress)
    progress.done(f"wrote {path}")
    return EXIT_OK


def run_tune(args: argparse.Namespace, progress: Progress) -> int:
    """``seaopt tune``: optimise, print the result and the comparison; exit 0 only if it succeeded."""
    problem = load_problem(args.problem)
    if args.plot is not None:
        check_writable(args.plot)
    tuner = Tuner(mode=args.mode, time_limit_s=args.time_limit, plugin=args.solver)
    robust = None
    if problem.uncertainty.box is not None:
        from ..robust.robust_tune import robust_tune

        progress(f"robust tune of {problem.name} over its parameter box ({args.mode} mode): rounds of "
                 "tune, worst-case search, added worst points; then a Monte-Carlo validation ...")
        robust = robust_tune(problem, tuner=tuner, progress=progress)
        result = robust.result
    else:
        # Tuner.tune runs its stages in one call: name them here, report how it ended after
        progress(f"tune {problem.name} ({args.mode} mode): grid guess, NLP solve, exact check, "
                 "python-control cross-check ...")
        result = tuner.tune(problem)
    info = result.solver
    progress(f"  {result.status}: {info.iterations} iterations of {info.name} in {info.solves} solve(s), "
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
        if robust is not None:
            from ..report.robust_text import robust_dict

            data["robust"] = robust_dict(robust)
        print(json.dumps(data, indent=2, allow_nan=False))
    else:
        print(tune_text(result, rows))
        if robust is not None:
            from ..report.robust_text import robust_text

            print("\n" + robust_text(robust))
    if args.plot is not None:
        from .. import plots

        progress("objective landscape figure ...")
        fig = plots.objective_landscape(problem, tuner.kd_of(problem), result=result)
        path = plots.save(fig, Path(args.plot) / "landscape.png")
        progress.done(f"saved {path}")
        progress("each goal against its bound ...")
        views = goal_views(problem, result.design)
        for name, figure in plots.goal_figures(views):
            progress.done(f"saved {plots.save(figure, Path(args.plot) / f'{name}.png')}")
        if robust is not None and robust.monte_carlo is not None:
            fig = plots.monte_carlo_histogram(robust.monte_carlo, f"{problem.name}: {robust.status}")
            progress.done(f"saved {plots.save(fig, Path(args.plot) / 'monte_carlo.png')}")
    ok = result.success and (robust is None or robust.status == "robust")
    return EXIT_OK if ok else EXIT_FAILED


def goal_views(problem: TuningProblem, design: Design) -> list[GoalView]:
    """Each goal's views on the nominal plant, then on every variant (named ``..._plant<i>``)."""
    views = [v for goal in problem.requirements for v in goal.view(problem.spec(), design, problem.loads)]
    if problem.measured is not None:  # the widest measured band (every load's, if they differ)
        bands = [problem.measured.band(v) for v in problem.measured.inertias]
        band = (min(b[0] for b in bands), max(b[1] for b in bands))
        views = [dataclasses.replace(v, measured_band=band) if v.kind == "frequency" else v for v in views]
    for i, (spec, variant) in enumerate(zip(problem.variant_specs(), problem.uncertainty.variants,
                                            strict=True), start=1):
        views += [dataclasses.replace(v, name=f"{v.name}_plant{i}", title=f"{v.title} - {variant.label}")
                  for goal in problem.requirements if goal.per_scenario
                  for v in goal.view(spec, design, problem.loads)]
    return views


@contextlib.contextmanager
def design_options() -> Iterator[None]:
    """Name the option in a design's range error (``--wc: `design.wc` must be in ...``)."""
    try:
        yield
    except ValidationError as err:
        option = next((o for field, o in DESIGN_OPTIONS.items() if str(err).startswith(field)), None)
        if option is None:
            raise
        raise ValidationError(f"{option}: {err}") from err


def check_writable(directory: str) -> None:
    """Create ``directory`` if needed and fail early, in one line, if it cannot be written."""
    if not directory.strip():  # Path("") is the current directory: never what an empty argument meant
        raise SeaoptError(f"the output directory must be a path, got {directory!r}")
    path = Path(directory)
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".seaopt-write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as err:
        raise SeaoptError(f"cannot write to {path}: {err.strerror or err}") from err


def run_evaluate(args: argparse.Namespace, progress: Progress) -> int:
    """``seaopt evaluate``: one design's exact metrics; exit 0 only if feasible and the cross-check agrees."""
    problem = load_problem(args.problem)
    what = "exact metrics" + ("" if args.no_check else " and the python-control cross-check")
    progress(f"evaluate {problem.name}: {what} at {len(problem.loads)} load(s) ...")
    with design_options():
        ev = evaluate(problem, Kp=args.kp, Kd=args.kd, wc=args.wc, kd_rule=args.kd_rule,
                      check=not args.no_check)
    if args.json:
        print(json.dumps(ev.to_dict(), indent=2, allow_nan=False))
    else:
        print(evaluation_text(ev))
    # both verdicts are in the output already; the status lets scripts act on them
    return EXIT_OK if ev.feasible and (ev.check is None or ev.check.agrees) else EXIT_FAILED
