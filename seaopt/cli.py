"""Command-line interface: ``seaopt tune``, ``seaopt evaluate`` and ``seaopt report``."""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from .errors import SeaoptError
from .evaluate import evaluate
from .problem import load_problem
from .references import PREVIOUS_DESIGN, REPORT_DESIGN
from .report_text import evaluation_text, tune_text
from .solve import Tuner

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="seaopt", description="Tune and evaluate DOB torque controllers of series-elastic actuators."
    )
    sub = parser.add_subparsers(dest="command", required=True)
    ev = sub.add_parser("evaluate", help="exact metrics and requirement checks of one design")
    ev.add_argument("problem", help="problem file (TOML), e.g. problems/paper.toml")
    ev.add_argument("--kp", type=float, required=True, help="proportional gain K_p [-]")
    ev.add_argument("--kd", type=float, default=None, help="derivative gain K_d [s] (default: damping rule)")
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
    return parser


def _report(args: argparse.Namespace) -> int:
    problem = load_problem(args.problem)
    check_writable(args.out)
    from .report import write_report

    def progress(message: str) -> None:
        print(f"[{time.perf_counter() - start:5.1f} s] {message}", file=sys.stderr, flush=True)

    start = time.perf_counter()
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
    ev = evaluate(problem, Kp=args.kp, Kd=args.kd, wc=args.wc, check=not args.no_check)
    if args.json:
        print(json.dumps(ev.to_dict(), indent=2, allow_nan=False))
    else:
        print(evaluation_text(ev))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit status (2 for bad input, with a one-line message)."""
    args = _parser().parse_args(argv)
    try:
        command = {"tune": _tune, "evaluate": _evaluate, "report": _report}[args.command]
        return command(args)
    except SeaoptError as err:
        print(f"seaopt: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
