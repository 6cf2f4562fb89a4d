"""Command-line interface: ``seaopt tune``, ``evaluate``, ``report``, ``simulate`` and ``mu``.

Exit status (:data:`EXIT_STATUS`): 0 done and every check passed; 1 a requirement is violated, the
python-control cross-check disagrees or a simulated loop diverged; 2 bad input (one line on
stderr). Work that takes more than about 2 s says what it is doing on stderr, one stage per line
with the elapsed time (:class:`Progress`), unless ``--quiet`` or ``--json``.

The parts live in :mod:`seaopt.cli.parser` (options and their ranges), :mod:`seaopt.cli.progress`
(stage lines), :mod:`seaopt.cli.commands` (evaluate, tune, report, mu) and
:mod:`seaopt.cli.simulate` (simulate and its budget); their public names are re-exported here.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Sequence

from ..errors import SeaoptError
from .commands import (
    DESIGN_OPTIONS,
    EXIT_BAD_INPUT,
    EXIT_FAILED,
    EXIT_OK,
    check_writable,
    design_options,
    run_evaluate,
    run_mu,
    run_report,
    run_tune,
)
from .identify import run_identify, run_measure
from .parser import EXIT_STATUS, SEED_MAX, build_parser
from .progress import PROGRESS_AFTER_S, PROGRESS_HEARTBEAT_S, Progress
from .simulate import (
    DELAY_SAMPLES_MAX,
    DURATION_MIN,
    SIMULATE_FIXED_S,
    check_simulate_budget,
    run_simulate,
    simulate_cost,
    simulate_limits,
)
from .threads import single_blas_thread

__all__ = [
    "main",
    "COMMANDS",
    "Progress",
    "EXIT_STATUS",
    "EXIT_OK",
    "EXIT_FAILED",
    "EXIT_BAD_INPUT",
    "check_writable",
    "design_options",
    "DESIGN_OPTIONS",
    "build_parser",
    "SEED_MAX",
    "DURATION_MIN",
    "DELAY_SAMPLES_MAX",
    "SIMULATE_FIXED_S",
    "PROGRESS_AFTER_S",
    "PROGRESS_HEARTBEAT_S",
    "simulate_cost",
    "simulate_limits",
    "check_simulate_budget",
    "run_evaluate",
    "run_tune",
    "run_report",
    "run_mu",
    "run_simulate",
    "run_measure",
    "run_identify",
]

#: the implementation of each subcommand: parsed arguments and stage lines in, exit status out
COMMANDS: dict[str, Callable[[argparse.Namespace, Progress], int]] = {
    "tune": run_tune, "evaluate": run_evaluate, "report": run_report, "simulate": run_simulate, "mu": run_mu,
    "measure": run_measure, "identify": run_identify}


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit status (:data:`EXIT_STATUS`; bad input: 2 and a one-line message)."""
    try:
        args = build_parser().parse_args(argv)
        with Progress(quiet=args.quiet or getattr(args, "json", False)) as progress, single_blas_thread():
            return COMMANDS[args.command](args, progress)
    except SeaoptError as err:
        print(f"seaopt: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:
        # the reader (e.g. `| head`) left: no traceback; Python's own flush at exit must not fail either
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_FAILED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
