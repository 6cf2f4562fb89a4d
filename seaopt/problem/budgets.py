"""Budgets and ranges of a tuning problem: the sizes the NLP may have and the cost model behind them.

The NLP carries every goal's rows once per load and grid point, so its build time and memory grow
with ``loads x grid.points`` (:func:`nlp_build_estimate`, fitted to measured builds, docs/ranges.md).
A problem over a budget is refused up front with the estimate (:func:`estimate_text`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import ValidationError
from ..loop.model import ParamRange

__all__ = [
    "MAX_LOADS",
    "MAX_GRID_POINTS",
    "MAX_LOAD_POINTS",
    "REFINEMENT",
    "TIME_LIMIT",
    "TIME_LIMIT_DEFAULT",
    "MAX_FILE_BYTES",
    "GRID_OMEGA",
    "LOOP_DELAY",
    "DESIGN_LOAD_RTOL",
    "WEIGHT",
    "DAMPING_RATIO",
    "INTEGERS",
    "nlp_build_estimate",
    "estimate_text",
    "integer_in",
    "over_limit",
    "shown",
]

#: most load scenarios of a problem: the NLP carries every goal's rows once per load, so its build
#: grows with them (measured 0.28 / 0.48 / 1.9 / 12 s and 21 / 52 / 176 / 1055 MB for 1 / 7 / 31 / 200
#: loads at 200 points; one evaluate() with its cross-check takes 6 s at 200 loads)
MAX_LOADS = 200
#: most points of a problem file's frequency grid (estimated 2.9 s, 0.3 GB to build at 1 load)
MAX_GRID_POINTS = 5000
#: most ``loads x grid.points`` of a problem file, the NLP's size (estimated 13 s, 1.2 GB at 8 x 5000)
MAX_LOAD_POINTS = 40_000
#: factor by which ``tune`` may refine a problem's grid (four doublings when the exact check finds
#: what the samples missed); :class:`Grid` and :class:`TuningProblem` accept this much more than a file
REFINEMENT = 16
#: wall-time budget of one ``tune`` [s] (default 300, at most a day): no solve starts after it and IPOPT
#: stops at it. The 1600-problem campaign's median tune took 2.8 s and its slowest 24 min, before the
#: stability rows and DC certificates; a default keeps a hard problem from looking like a hang
TIME_LIMIT = ParamRange(1e-3, 86400.0, "s")
TIME_LIMIT_DEFAULT = 300.0
#: largest problem file read [bytes]: a problem file is a few kB of text
MAX_FILE_BYTES = 1_000_000
#: the optimiser's grid must lie inside the exact metrics' bracketing range (MetricGrid)
GRID_OMEGA = ParamRange(1e-3, 1e7, "rad/s")
#: loop delay [s]: 0.1 s is 80 times the paper's delay margin; the cross-check's order-8 Pade block
#: is accurate while omega T <= 5 at the loop's crossovers
LOOP_DELAY = ParamRange(0.0, 0.1, "s")
#: objective weight ``w`` [-]
WEIGHT = ParamRange(0.0, 1.0, "-")
#: damping ratio of the rule ``K_d(K_p)`` [-], an open interval
DAMPING_RATIO = "in (0, 1)"
#: relative tolerance of matching ``objective.design_load`` to one of the loads (the log-spaced
#: inertias are printed with 7 digits)
DESIGN_LOAD_RTOL = 1e-6

# NLP build model, fitted to Tuner().nlp builds of paper_robust.toml on this project's idle 2-core
# machine (docs/ranges.md): 1 / 7 / 31 / 200 loads x 200 points took 0.28 / 0.48 / 1.9 / 12 s,
# 1 load x 800 / 3200 points 0.45 / 1.9 s, 7 x 3200 6.7 s, 31 x 800 6.9 s
_BUILD_S = (0.17, 2.4e-4, 3.0e-4)  # [s]: fixed, per grid point, per load and grid point
_BUILD_GB = (0.0, 3.5e-5, 2.6e-5)  # [GB] resident memory: the same terms

#: what counts as an integer (numpy's too: a dict built in code may hold them)
INTEGERS = (int, np.integer)


def nlp_build_estimate(loads: int, points: int) -> tuple[float, float]:
    """Estimated time [s] and memory [GB] to build the tuning NLP of ``loads`` x ``points``.

    ``a + b points + c loads points``, fitted to measured builds (docs/ranges.md): within 35 % of
    each on an idle 2-core machine; a busy machine takes up to three times longer.

    Examples
    --------
    >>> [round(v, 2) for v in nlp_build_estimate(7, 200)]
    [0.64, 0.04]
    """
    p, lp = float(points), float(loads) * float(points)
    seconds = _BUILD_S[0] + _BUILD_S[1] * p + _BUILD_S[2] * lp
    return seconds, _BUILD_GB[0] + _BUILD_GB[1] * p + _BUILD_GB[2] * lp


def _duration(seconds: float) -> str:
    if seconds < 120.0:
        return f"{seconds:.2g} s"
    return f"{seconds / 60.0:.2g} min" if seconds < 7200.0 else f"{seconds / 3600.0:.2g} h"


def estimate_text(loads: int, points: int) -> str:
    """What building the NLP of ``loads`` x ``points`` would take, for a refusal's message.

    Examples
    --------
    >>> estimate_text(5000, 200)
    '5000 loads x 200 points would take about 5 min and 26 GB to build'
    >>> estimate_text(1, 10**400)
    '1 load x an integer of 401 digits points would take far longer and more memory than any machine has'
    """
    scenarios = "1 load" if loads == 1 else f"{shown(loads)} loads"
    try:
        seconds, gigabytes = nlp_build_estimate(loads, points)
    except OverflowError:  # beyond a float: a problem file's integers have no size limit
        seconds = gigabytes = math.inf
    if not seconds < 1e12:
        return (f"{scenarios} x {shown(points)} points would take far longer and more memory than any "
                "machine has")
    memory = f"{gigabytes:.2g} GB" if gigabytes < 1000.0 else f"{gigabytes / 1000.0:.2g} TB"
    return f"{scenarios} x {points} points would take about {_duration(seconds)} and {memory} to build"


def integer_in(table: str, key: str, value: Any, lo: int, hi: int, why: str = "") -> int:
    """``value`` as an int in ``[lo, hi]``; a bool, a float or anything else is refused.

    Raises
    ------
    ValidationError
        Naming ```table.key``` and ``[lo, hi]``, with ``why`` (if given) in parentheses.
    """
    because = f" ({why})" if why else ""
    if isinstance(value, bool) or not isinstance(value, INTEGERS) or not lo <= value <= hi:
        raise ValidationError(
            f"`{table}.{key}` must be an integer in [{lo}, {hi}], got {shown(value)}{because}")
    return int(value)


def over_limit(value: Any, limit: int) -> bool:
    """Whether ``value`` is an integer (not a bool) above ``limit``: a refusal then shows the estimate."""
    return isinstance(value, INTEGERS) and not isinstance(value, bool) and bool(value > limit)


def shown(value: Any, width: int = 60) -> str:
    """``repr(value)`` as a one-line message shows it: a huge integer by its length, a long repr cut.

    Examples
    --------
    >>> shown(10**400), shown(2.5), shown(list(range(100)), width=20)
    ('an integer of 401 digits', '2.5', '[0, 1, 2, 3, 4, 5, 6 ... (100 items)')
    """
    if isinstance(value, INTEGERS) and not isinstance(value, bool) and abs(int(value)) >= 10**15:
        big, kind = abs(int(value)), "a negative integer" if value < 0 else "an integer"
        if big.bit_length() > 14_000:  # str() of more than 4300 digits is refused by Python itself
            return f"{kind} of about {int(big.bit_length() * math.log10(2)) + 1} digits"
        return f"{kind} of {len(str(big))} digits"
    try:
        text = repr(value)
    except ValueError:  # a container of such integers
        return f"a {type(value).__name__} holding an integer of more than 4300 digits"
    if len(text) <= width:
        return text
    size = f" ({len(value)} items)" if isinstance(value, (list, tuple, dict)) else ""
    return f"{text[:width].rstrip(', ')} ...{size}"
