"""Command-line interface: ``seaopt evaluate`` (and the later ``tune``)."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

from .errors import SeaoptError
from .evaluate import evaluate
from .problem import load_problem
from .report_text import evaluation_text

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
    return parser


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
        return _evaluate(args)
    except SeaoptError as err:
        print(f"seaopt: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
