"""The command line of ``seaopt``: its options, their ranges and the exit statuses (:func:`build_parser`)."""

from __future__ import annotations

import argparse
import math
import textwrap
from collections.abc import Callable, Sequence
from typing import Any, NoReturn

from ..errors import SeaoptError
from ..loop.controller import DESIGN_RANGES
from ..problem.budgets import TIME_LIMIT, TIME_LIMIT_DEFAULT
from .identify import add_identify_parsers
from .simulate import DELAY_SAMPLES_MAX, DURATION_MIN, simulate_epilog

__all__ = [
    "EXIT_STATUS",
    "SEED_MAX",
    "UsageError",
    "Parser",
    "number_type",
    "design_type",
    "integer_type",
    "add_common",
    "build_parser",
]

EXIT_STATUS = """\
exit status:
  0  done: every requirement holds, the cross-check agrees, every simulated loop stayed bounded
  1  a requirement is violated or no feasible optimum was found (tune, evaluate), the
     python-control cross-check disagrees (tune, evaluate), or a simulated loop diverged (simulate)
  2  bad input: an unknown option, an option out of range, a malformed problem file, an
     unwritable output directory, or a simulation over the budget of {budget}; one line on
     stderr naming the option or field and what it allows"""

SEED_MAX = 2**32 - 1  # numpy's SeedSequence takes any integer; a 32-bit seed is what people write down


class UsageError(SeaoptError):
    """A command line argparse cannot parse: reported in one line, exit status 2."""


class Parser(argparse.ArgumentParser):
    """``argparse`` that raises instead of printing the usage and exiting (one-line errors)."""

    def error(self, message: str) -> NoReturn:
        """Raise :class:`UsageError` with ``message`` and where to find the usage."""
        raise UsageError(f"{message} (see `{self.prog} --help`)")

    def parse_args(self, args: Sequence[str] | None = None,  # type: ignore[override]
                   namespace: argparse.Namespace | None = None) -> argparse.Namespace:
        """Parse ``args``; an unknown argument is reported with the subcommand's usage, not the top's."""
        parsed, extras = self.parse_known_args(args, namespace)
        if extras:
            command = getattr(parsed, "command", None)
            prog = f"{self.prog} {command}" if command else self.prog
            raise UsageError(f"unrecognized arguments: {' '.join(extras)} (see `{prog} --help`)")
        return parsed


def number_type(option: str, lo: float = -math.inf, hi: float = math.inf, *, lo_open: bool = False,
                unit: str = "") -> Callable[[str], float]:
    """Parse a finite float in ``[lo, hi]`` (``(lo, hi]`` with ``lo_open``; default: any finite).

    Examples
    --------
    >>> number_type("--duration", 0.01, unit="s")("2.5")
    2.5
    >>> number_type("--duration", 0.01, unit="s")("nan")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: must be a finite number >= 0.01 s, got 'nan'
    """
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


def design_type(option: str, name: str) -> Callable[[str], float]:
    """Parse a finite float for the design variable ``name`` (``"Kp"``, ``"Kd"``, ``"wc"``).

    A text that is no finite number is refused here, naming the variable's range
    (:data:`~seaopt.loop.controller.DESIGN_RANGES`); a finite one is left to the design's own
    range check, whose message names ``design.<name>`` (and the CLI the option).

    Examples
    --------
    >>> design_type("--wc", "wc")("inf")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: must be a finite number (design.wc is in [1e-3, 1e6] rad/s), got 'inf'
    """
    allowed = DESIGN_RANGES[name]

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(
                f"must be a finite number (design.{name} is {allowed}), got {text!r}")
        return value

    parse.__name__ = option
    return parse


def integer_type(option: str, lo: int, hi: int | None = None, *, limit: str = "") -> Callable[[str], int]:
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


def add_common(sub: argparse.ArgumentParser, *, json_flag: bool) -> None:
    """Add the problem file and the options every subcommand has (``--quiet``, ``--json``) to ``sub``."""
    sub.add_argument("problem", help="problem file (TOML), e.g. problems/paper.toml")
    if json_flag:
        sub.add_argument("--json", action="store_true",
                         help="print one JSON object instead of tables (and no stage lines)")
    sub.add_argument("--quiet", action="store_true", help="no stage lines on stderr")


def build_parser() -> argparse.ArgumentParser:
    """The ``seaopt`` parser: every subcommand, option and range, the exit statuses in each epilog."""
    from ..timedomain.sim_budget import DEFAULT_BUDGET

    kp_in, kd_in, wc_in = (DESIGN_RANGES[n] for n in ("Kp", "Kd", "wc"))
    status = EXIT_STATUS.format(budget=DEFAULT_BUDGET.describe())
    kw: dict[str, Any] = {"epilog": status, "formatter_class": argparse.RawDescriptionHelpFormatter}
    about = ("Tune and evaluate DOB torque controllers of series-elastic actuators. Work longer than about "
             "2 s prints stage lines with elapsed times on stderr (not with --quiet or --json).")
    parser = Parser(prog="seaopt", description=textwrap.fill(about, 96), **kw)  # raw formatter: wrap here
    sub = parser.add_subparsers(dest="command", required=True)
    ev = sub.add_parser("evaluate", help="exact metrics and requirement checks of one design", **kw)
    add_common(ev, json_flag=True)
    ev.add_argument("--kp", type=design_type("--kp", "Kp"), required=True,
                    help=f"proportional gain K_p [-], {kp_in} (and within the damping-rule fit's range)")
    ev.add_argument("--kd", type=design_type("--kd", "Kd"), default=None,
                    help=f"derivative gain K_d [s], {kd_in} (default: the damping rule, as --kd-rule says)")
    ev.add_argument("--kd-rule", choices=("fit", "exact"), default="fit",
                    help="K_d from the damping rule's polynomial fit (the one tune uses; default) or exact")
    ev.add_argument("--wc", type=design_type("--wc", "wc"), required=True,
                    help=f"DOB filter cut-off w_c [rad/s], {wc_in}")
    ev.add_argument("--no-check", action="store_true", help="skip the python-control cross-check")
    tu = sub.add_parser("tune", help="optimise the design (CasADi: SQP, else IPOPT), check it exactly",
                        **kw)
    add_common(tu, json_flag=True)
    tu.add_argument("--mode", choices=("rule", "free"), default="rule",
                    help="Kd from the damping-rule fit (default) or a free variable with damping >= zeta")
    tu.add_argument("--solver", choices=("sqpmethod", "ipopt"), default="sqpmethod",
                    help="NLP solver: CasADi's SQP with qpOASES, IPOPT where it does not converge "
                         "(default), or IPOPT alone")
    tu.add_argument("--time-limit", dest="time_limit", default=TIME_LIMIT_DEFAULT, metavar="S",
                    type=number_type("--time-limit", TIME_LIMIT.lo, TIME_LIMIT.hi, unit="s"),
                    help=f"wall-time budget of the tune [s], in [{TIME_LIMIT.lo:g}, {TIME_LIMIT.hi:g}] "
                         f"(default {TIME_LIMIT_DEFAULT:g}): then the best design found is returned, "
                         "marked as not proven optimal")
    tu.add_argument("--plot", metavar="DIR", default=None,
                    help="save the objective landscape (report Fig. 7) as DIR/landscape.png and each goal "
                         "against its bound, shaded where violated, as DIR/goal_<key>.png")
    rp = sub.add_parser("report", help="regenerate the source report's comparisons, tables and figures", **kw)
    add_common(rp, json_flag=False)
    rp.add_argument("--out", required=True, metavar="DIR",
                    help="output directory (report.md, results.json, PNGs)")
    si = sub.add_parser("simulate", help="time-domain chirp and step simulations (report section VI)",
                        epilog=simulate_epilog() + "\n\n" + status,
                        formatter_class=argparse.RawDescriptionHelpFormatter)
    add_common(si, json_flag=False)
    si.add_argument("--kp", type=design_type("--kp", "Kp"), default=None,
                    help=f"K_p [-], {kp_in} (default: tune the optimum)")
    si.add_argument("--kd", type=design_type("--kd", "Kd"), default=None,
                    help=f"K_d [s], {kd_in} (default: damping rule)")
    si.add_argument("--wc", type=design_type("--wc", "wc"), default=None,
                    help=f"w_c [rad/s] (with --kp), {wc_in} and below pi / Ts = 12566 rad/s")
    si.add_argument("--duration", default=200.0,
                    type=number_type("--duration", DURATION_MIN, unit="s (at most the budget's)"),
                    help=f"chirp length [s], >= {DURATION_MIN:g} and within the budget (default 200)")
    si.add_argument("--delay-samples", type=integer_type("--delay-samples", 0, DELAY_SAMPLES_MAX,
                                                     limit=" (the budget allows fewer)"), default=0,
                    help="loop delay in samples, an integer >= 0 within the budget (default 0)")
    si.add_argument("--seed", type=integer_type("--seed", 0, SEED_MAX), default=0,
                    help=f"noise seed, an integer in [0, {SEED_MAX}] (default 0)")
    si.add_argument("--out", required=True, metavar="DIR",
                    help="output directory (chirp_window.png, frf.png, simulate.json)")
    mu = sub.add_parser("mu", help="mu-analysis over the load range, the mu NLP and optionally D-K synthesis",
                        **kw)
    add_common(mu, json_flag=False)
    mu.add_argument("--synthesize", action="store_true",
                    help="also run the D-K mu-synthesis of the report's section 3.2 and check its controller")
    mu.add_argument("--out", required=True, metavar="DIR", help="output directory (mu.md, mu.json, PNGs)")
    add_identify_parsers(sub, kw, number_type, integer_type)
    return parser
