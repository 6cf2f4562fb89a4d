"""Tuning problems as data: the frozen :class:`TuningProblem` and its TOML file format.

A problem file has one plain ``key = value`` line per parameter, in these
tables (every key optional unless marked; unknown tables or keys are errors):

``name``
    Problem name (top level, string).
``[plant]``
    The :class:`~seaopt.loop.model.SEAParams` fields ``n, k_tau, I_m, d_m, d_mg, d_gl,
    k_g, k_b`` (all required) and ``d_cm``.
``[loads]``
    Either ``I_l = [..]`` (list of different inertias) or ``I_l_min``, ``I_l_max``, ``count``
    (log-spaced); ``d_l`` load viscous friction for all of them (default 0).
``[controller]``
    ``filter`` ("butterworth" | "binomial" | "none"), ``filter_order``, ``damping_ratio``
    (0.875), ``damping_fit_degree`` (8), ``loop_delay_s`` (loop delay ``T`` [s], 0: the
    plant sees the command delayed, ``P e^{-sT}``; margins then apply on top of it).
``[requirements]``
    one key per goal of :data:`seaopt.goals.REGISTRY` (a key left out takes its
    default level, ``false`` switches it off) and ``effort_map``.
``[bounds]``
    ``Kp = [lo, hi]``, ``Kd = [lo, hi]`` [s], ``wc = [lo, hi]`` [rad/s].
``[objective]``
    ``weight`` (w of report eq. 14, in [0, 1]) and ``design_load`` (the load
    inertia the objective is evaluated at, one of the loads; default the smallest).
``[grid]``
    ``omega_min``, ``omega_max`` [rad/s] and ``points`` of the optimiser's grid.

Every number has a range (docs/ranges.md; the plant's in
:data:`~seaopt.loop.model.PLANT_RANGES`, the tunables' in
:data:`~seaopt.loop.controller.DESIGN_RANGES`) and every size a budget
(:data:`MAX_LOADS`, :data:`MAX_GRID_POINTS`, :data:`MAX_LOAD_POINTS`, :data:`MAX_FILE_BYTES`).
An error is one line naming the field (and, from a file, the file and line) and what is allowed.
"""

from __future__ import annotations

import os
import re
import stat
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ProblemFileError, SeaoptError, ValidationError
from .goals.requirements import Requirements
from .loop.controller import KD_MAX, KP_MAX, WC_MAX, WC_MIN, QFilter, check_proper
from .loop.model import (
    LOAD_RANGES,
    Load,
    ParamRange,
    SEAParams,
    check_load_friction,
    log_spaced_loads,
    lumped_actuator,
    short,
)
from .loop.responses import LoopSpec

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = [
    "Bounds",
    "Objective",
    "Grid",
    "TuningProblem",
    "load_problem",
    "problem_from_dict",
    "nlp_build_estimate",
    "MAX_LOADS",
    "MAX_GRID_POINTS",
    "MAX_LOAD_POINTS",
    "REFINEMENT",
    "MAX_FILE_BYTES",
    "GRID_OMEGA",
    "LOOP_DELAY",
]

# ----------------------------------------------------------------------------- budgets and ranges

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
#: largest problem file read [bytes]: a problem file is a few kB of text
MAX_FILE_BYTES = 1_000_000
#: the optimiser's grid must lie inside the exact metrics' bracketing range (MetricGrid)
GRID_OMEGA = ParamRange(1e-3, 1e7, "rad/s")
#: loop delay [s]: 0.1 s is 80 times the paper's delay margin; the cross-check's order-8 Pade block
#: is accurate while omega T <= 5 at the loop's crossovers
LOOP_DELAY = ParamRange(0.0, 0.1, "s")
#: relative tolerance of matching ``objective.design_load`` to one of the loads (the log-spaced
#: inertias are printed with 7 digits)
DESIGN_LOAD_RTOL = 1e-6

# NLP build model, fitted to Tuner().nlp builds of paper_robust.toml on this project's idle 2-core
# machine (docs/ranges.md): 1 / 7 / 31 / 200 loads x 200 points took 0.28 / 0.48 / 1.9 / 12 s,
# 1 load x 800 / 3200 points 0.45 / 1.9 s, 7 x 3200 6.7 s, 31 x 800 6.9 s
_BUILD_S = (0.17, 2.4e-4, 3.0e-4)  # [s]: fixed, per grid point, per load and grid point
_BUILD_GB = (0.0, 3.5e-5, 2.6e-5)  # [GB] resident memory: the same terms

#: what counts as an integer (numpy's too: a dict built in code may hold them)
_INTEGERS = (int, np.integer)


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


def _estimate(loads: int, points: int) -> str:
    seconds, gigabytes = nlp_build_estimate(loads, points)
    scenarios = "1 load" if loads == 1 else f"{loads} loads"
    memory = f"{gigabytes:.2g} GB" if gigabytes < 1000.0 else f"{gigabytes / 1000.0:.2g} TB"
    return f"{scenarios} x {points} points would take about {_duration(seconds)} and {memory} to build"


def _integer(table: str, key: str, value: Any, lo: int, hi: int, why: str = "") -> int:
    """``value`` as an int in ``[lo, hi]``; a bool, a float or anything else is refused."""
    because = f" ({why})" if why else ""
    if isinstance(value, bool) or not isinstance(value, _INTEGERS) or not lo <= value <= hi:
        raise ValidationError(f"`{table}.{key}` must be an integer in [{lo}, {hi}], got {value!r}{because}")
    return int(value)


def _check_interval(name: str, pair: Any, lower: ParamRange, upper: ParamRange, why: str) -> None:
    if not isinstance(pair, (tuple, list)) or len(pair) != 2:
        raise ValidationError(f"`bounds.{name}` must be a pair (lower, upper), got {pair!r}")
    lo, hi = pair
    lower.check("bounds", f"{name}[0]", lo, why)
    upper.check("bounds", f"{name}[1]", hi, why)
    if not lo < hi:
        raise ValidationError(f"`bounds.{name}` must have lower < upper ({lower.unit}), got [{lo!r}, {hi!r}]")


@dataclass(frozen=True, kw_only=True)
class Bounds:
    """Box bounds on the tunables, each inside its :class:`~seaopt.loop.controller.Design` range.

    Parameters
    ----------
    Kp : tuple of float
        ``(lower, upper)`` [-], ``0 <= lower < upper <= 1e3``.
    Kd : tuple of float
        ``(lower, upper)`` [s], ``0 <= lower < upper <= 10``.
    wc : tuple of float
        ``(lower, upper)`` [rad/s], ``0 <= lower < upper``, ``1 <= upper <= 1e6``: ``tune`` searches
        ``w_c`` in ``[max(lower, 1e-3 upper), upper]``, which must lie in ``design.wc``'s
        ``[1e-3, 1e6]``.
    """

    Kp: tuple[float, float] = (0.0, 20.0)
    Kd: tuple[float, float] = (0.0, 0.2)
    wc: tuple[float, float] = (0.0, 1500.0)

    def __post_init__(self) -> None:
        kp, kd = ParamRange(0.0, KP_MAX, "-"), ParamRange(0.0, KD_MAX, "s")
        _check_interval("Kp", self.Kp, kp, kp, "the range of design.Kp")
        _check_interval("Kd", self.Kd, kd, kd, "the range of design.Kd")
        _check_interval(
            "wc", self.wc, ParamRange(0.0, WC_MAX, "rad/s"), ParamRange(1e3 * WC_MIN, WC_MAX, "rad/s"),
            f"design.wc is in [{short(WC_MIN)}, {short(WC_MAX)}] rad/s and tune searches "
            "from max(lower, 1e-3 upper)",
        )


@dataclass(frozen=True, kw_only=True)
class Objective:
    """Report eq. 14 ``w / omega_b + (1 - w) / omega_0dB`` at ``design_load``.

    Parameters
    ----------
    weight : float
        ``w`` [-], in [0, 1].
    design_load : Load
        The load the objective is evaluated at (a problem file requires one of its loads).
    """

    weight: float = 0.5
    design_load: Load = field(default_factory=lambda: Load(I_l=0.04))

    def __post_init__(self) -> None:
        ParamRange(0.0, 1.0, "-").check("objective", "weight", self.weight)
        if not isinstance(self.design_load, Load):
            raise TypeError(f"`objective.design_load` must be a Load, got {type(self.design_load).__name__}")


@dataclass(frozen=True, kw_only=True)
class Grid:
    """Log frequency grid of the optimiser's sampled requirements.

    Parameters
    ----------
    omega_min, omega_max : float
        Range [rad/s], ``omega_min < omega_max``, both in [1e-3, 1e7] (the exact metrics' range).
    points : int
        Number of points, in [10, 80000]: a problem file allows at most :data:`MAX_GRID_POINTS`
        (5000); the library accepts :data:`REFINEMENT` times that for ``tune``'s grid doublings.
    """

    omega_min: float = 1.0
    omega_max: float = 1e5
    points: int = 200

    def __post_init__(self) -> None:
        GRID_OMEGA.check("grid", "omega_min", self.omega_min)
        GRID_OMEGA.check("grid", "omega_max", self.omega_max)
        if not self.omega_min < self.omega_max:
            raise ValidationError(
                f"`grid` must have omega_min < omega_max, got {self.omega_min!r} >= {self.omega_max!r}"
            )
        hi = REFINEMENT * MAX_GRID_POINTS
        why = _estimate(1, self.points) if _big(self.points, hi) else ""
        _integer("grid", "points", self.points, 10, hi, why)


def _big(value: Any, limit: int) -> bool:
    return isinstance(value, _INTEGERS) and not isinstance(value, bool) and bool(value > limit)


@dataclass(frozen=True, kw_only=True)
class TuningProblem:
    """Everything that defines a tuning problem (formulation.md section 5).

    Parameters
    ----------
    name : str
        Problem name.
    plant : SEAParams
        The lumped-gearbox plant (every field in its range, docs/ranges.md).
    loads : tuple of Load
        1 to :data:`MAX_LOADS` (200) different load scenarios; a positive ``d_l`` must keep each
        load's friction time constant ``(I_l + I_m) / d_l`` within 1000 s.
    filt : QFilter
        Shape of the DOB filter ``Q``.
    damping_ratio : float
        Damping of the rule ``K_d(K_p)`` [-], in (0, 1).
    damping_fit_degree : int
        Degree of the rule's polynomial fit, in [0, 20].
    loop_delay_s : float
        Loop delay [s], in [0, 0.1].
    requirements : Requirements
        The goals.
    bounds : Bounds
        Box bounds of the tunables.
    objective : Objective
        Weight and design load (which may lie outside ``loads`` here; a problem file requires it
        to be one of them).
    grid : Grid
        The optimiser's frequency grid; ``len(loads) * grid.points`` at most
        ``REFINEMENT * MAX_LOAD_POINTS`` (a problem file: :data:`MAX_LOAD_POINTS`).

    Raises
    ------
    TypeError
        If a field has the wrong type.
    ValidationError
        If a value is out of range or a size over its budget.
    """

    name: str = "problem"
    plant: SEAParams
    loads: tuple[Load, ...]
    filt: QFilter = field(default_factory=QFilter)
    damping_ratio: float = 0.875
    damping_fit_degree: int = 8
    loop_delay_s: float = 0.0
    requirements: Requirements = field(default_factory=Requirements)
    bounds: Bounds = field(default_factory=Bounds)
    objective: Objective = field(default_factory=Objective)
    grid: Grid = field(default_factory=Grid)

    def __post_init__(self) -> None:
        self._check_types()
        if not self.loads:
            raise ValidationError("`loads` must hold at least one load inertia")
        if len(self.loads) > MAX_LOADS:
            raise ValidationError(
                f"`loads` must hold at most {MAX_LOADS} load scenarios, got {len(self.loads)} "
                f"({_estimate(len(self.loads), self.grid.points)})"
            )
        seen: set[Load] = set()
        for load in self.loads:
            if load in seen:  # the NLP would carry the same scenario twice
                raise ValidationError(f"`loads` must be different from each other, got {load} twice")
            seen.add(load)
            check_load_friction(self.plant, load)
        check_load_friction(self.plant, self.objective.design_load, "objective.design_load")
        size, hi = len(self.loads) * self.grid.points, REFINEMENT * MAX_LOAD_POINTS
        if size > hi:
            raise ValidationError(
                f"`loads` x `grid.points` must be at most {hi}, got {size} "
                f"({_estimate(len(self.loads), self.grid.points)})"
            )
        if not 0.0 < self.damping_ratio < 1.0:
            raise ValidationError(
                f"`controller.damping_ratio` must be in (0, 1), got {self.damping_ratio!r}"
            )
        _integer("controller", "damping_fit_degree", self.damping_fit_degree, 0, 20)
        check_proper(self.filt, lumped_actuator(self.plant))
        LOOP_DELAY.check("controller", "loop_delay_s", self.loop_delay_s)
        for goal in self.requirements:
            goal.validate(self.loads)

    def _check_types(self) -> None:
        # a wrong type would otherwise end in an AttributeError deep inside the checks below
        if isinstance(self.loads, list):
            object.__setattr__(self, "loads", tuple(self.loads))
        expected: dict[str, type] = {
            "name": str, "plant": SEAParams, "loads": tuple, "filt": QFilter, "requirements": Requirements,
            "bounds": Bounds, "objective": Objective, "grid": Grid,
        }
        for name, kind in expected.items():
            value = getattr(self, name)
            if not isinstance(value, kind):
                raise TypeError(
                    f"`TuningProblem.{name}` must be a {kind.__name__}, got {type(value).__name__}")
        for load in self.loads:
            if not isinstance(load, Load):
                raise TypeError(f"`TuningProblem.loads` must hold Load objects, got {type(load).__name__}")

    def spec(self) -> LoopSpec:
        """Loop structure: lumped plant controlled with the lumped model inside the DOB."""
        act = lumped_actuator(self.plant)
        return LoopSpec(act, act, self.filt, self.loop_delay_s)


# ----------------------------------------------------------------------------- the file's tables

_TABLES = {"plant", "loads", "controller", "requirements", "bounds", "objective", "grid"}


def _take(table: dict[str, Any], name: str, allowed: set[str]) -> dict[str, Any]:
    unknown = sorted(set(table) - allowed, key=str)  # key=str: a dict from code may have other keys
    if unknown:
        raise ProblemFileError(
            f"unknown key `{name}.{unknown[0]}`; allowed keys in [{name}]: {', '.join(sorted(allowed))}"
        )
    return table


def _number(table: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (*_INTEGERS, float, np.floating)):
        raise ProblemFileError(f"`{table}.{key}` must be a number, got {value!r}")
    try:
        return float(value)
    except OverflowError:  # a TOML integer has no size limit
        raise ValidationError(
            f"`{table}.{key}` must be a finite number, got an integer of {len(str(abs(int(value))))} digits"
        ) from None


def _pair(key: str, value: Any) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise ProblemFileError(f"`bounds.{key}` must be a list [lower, upper], got {value!r}")
    return (_number("bounds", key, value[0]), _number("bounds", key, value[1]))


def _table(data: Mapping[str, Any], name: str) -> dict[str, Any]:
    value = data.get(name, {})
    if not isinstance(value, dict):
        raise ProblemFileError(f"`{name}` must be a table [{name}], got {value!r}")
    return value


def _loads(t: dict[str, Any], points: int) -> tuple[Load, ...]:
    _take(t, "loads", {"I_l", "I_l_min", "I_l_max", "count", "d_l"})
    d_l = _number("loads", "d_l", t.get("d_l", 0.0))
    budget = "the NLP grows with every load: {}; see docs/ranges.md"
    if "I_l" in t:
        if {"I_l_min", "I_l_max", "count"} & set(t):
            raise ProblemFileError("`loads`: give either `I_l` or `I_l_min`/`I_l_max`/`count`, not both")
        values = t["I_l"] if isinstance(t["I_l"], list) else [t["I_l"]]
        if len(values) > MAX_LOADS:  # refused before anything is built
            raise ValidationError(
                f"`loads.I_l` must hold at most {MAX_LOADS} inertias, got {len(values)} "
                f"({budget.format(_estimate(len(values), points))})"
            )
        inertias = [_number("loads", "I_l", v) for v in values]
        repeated = sorted({v for v in inertias if inertias.count(v) > 1})
        if repeated:  # the same scenario twice only doubles the work (and the report's rows)
            times = inertias.count(repeated[0])
            raise ValidationError(
                f"`loads.I_l` must hold different inertias, got {repeated[0]!r} kg m^2 "
                f"{'twice' if times == 2 else f'{times} times'}"
            )
        return tuple(Load(I_l=v, d_l=d_l) for v in inertias)
    missing = {"I_l_min", "I_l_max", "count"} - set(t)
    if missing:
        raise ProblemFileError(f"`loads`: missing `{sorted(missing)[0]}` (or give `I_l = [...]`)")
    if isinstance(t["count"], bool) or not isinstance(t["count"], _INTEGERS):
        raise ProblemFileError(f"`loads.count` must be an integer, got {t['count']!r}")
    count = int(t["count"])
    _integer("loads", "count", count, 1, MAX_LOADS,
             budget.format(_estimate(count, points)) if count > MAX_LOADS else "")
    lo, hi = _number("loads", "I_l_min", t["I_l_min"]), _number("loads", "I_l_max", t["I_l_max"])
    if lo == hi and count > 1:
        raise ValidationError(
            f"`loads.count` must be 1 when I_l_min = I_l_max (= {short(lo)} kg m^2), got {count}: "
            "the loads would all be the same"
        )
    return log_spaced_loads(lo, hi, count, d_l)


def _design_load(given: Any, loads: tuple[Load, ...]) -> Load:
    """The load ``objective.design_load`` names: one of ``loads`` (default the smallest)."""
    if given is None:
        return min(loads, key=lambda ld: ld.I_l)
    inertia = _number("objective", "design_load", given)
    LOAD_RANGES["I_l"].check("objective", "design_load", inertia)
    for load in loads:  # the comparison table and the objective must be about one of the loads
        if abs(load.I_l - inertia) <= DESIGN_LOAD_RTOL * load.I_l:
            return load
    shown, count = [f"{ld.I_l:.7g}" for ld in loads], ""
    if len(shown) > 12:  # one line: the ends of a long list
        shown, count = [*shown[:6], "...", *shown[-3:]], f" ({len(loads)} loads)"
    raise ValidationError(
        f"`objective.design_load` must be one of the loads [{', '.join(shown)}] kg m^2{count}, got {given!r}"
    )


def problem_from_dict(data: Mapping[str, Any], default_name: str = "problem") -> TuningProblem:
    """Build a :class:`TuningProblem` from the parsed contents of a problem file.

    Parameters
    ----------
    data : dict
        The tables of a problem file, as :func:`tomllib.loads` returns them.
    default_name : str
        Name of the problem when ``data`` has no ``name``.

    Raises
    ------
    TypeError
        If ``data`` is not a mapping or ``default_name`` not a string.
    ProblemFileError
        On an unknown table or key, or a value of the wrong type.
    ValidationError
        On a value outside its allowed range or a size over its budget (the message names the field).

    Examples
    --------
    >>> import dataclasses
    >>> from seaopt.loop.model import TABLE1
    >>> problem_from_dict({"plant": dataclasses.asdict(TABLE1), "loads": {"I_l": [0.04, 10.0]}}).loads
    (Load(I_l=0.04, d_l=0.0), Load(I_l=10.0, d_l=0.0))
    """
    if not isinstance(data, Mapping):
        raise TypeError(
            f"`data` must be a dict of the problem file's tables (see load_problem), "
            f"got {type(data).__name__}"
        )
    if not isinstance(default_name, str):
        raise TypeError(f"`default_name` must be a str, got {type(default_name).__name__}")
    unknown = sorted(set(data) - _TABLES - {"name"}, key=str)
    if unknown:
        raise ProblemFileError(
            f"unknown table or key `{unknown[0]}`; allowed: name, {', '.join(sorted(_TABLES))}"
        )
    name = data.get("name", default_name)
    if not isinstance(name, str):
        raise ProblemFileError(f"`name` must be a string, got {name!r}")
    plant_t = _take(_table(data, "plant"), "plant", set(SEAParams.field_names()))
    missing = [n for n in SEAParams.field_names() if n not in plant_t and n != "d_cm"]
    if missing:
        raise ProblemFileError(f"`plant.{missing[0]}` is required")
    plant = SEAParams(**{k: _number("plant", k, v) for k, v in plant_t.items()})
    grid_t = _take(_table(data, "grid"), "grid", {"omega_min", "omega_max", "points"})
    points = grid_t.get("points", 200)
    # the file's budgets, before the loads are made (a Grid alone accepts REFINEMENT times more)
    points = _integer("grid", "points", points, 10, MAX_GRID_POINTS,
                      _estimate(1, points) if _big(points, MAX_GRID_POINTS) else "")
    loads = _loads(_table(data, "loads"), points)
    if not loads:
        raise ValidationError("`loads.I_l` must hold at least one load inertia [kg m^2], got []")
    if len(loads) * points > MAX_LOAD_POINTS:
        raise ValidationError(
            f"`loads` x `grid.points` must be at most {MAX_LOAD_POINTS}, got {len(loads)} x {points} "
            f"({_estimate(len(loads), points)}); use fewer loads or points"
        )
    ctrl = _take(
        _table(data, "controller"),
        "controller",
        {"filter", "filter_order", "damping_ratio", "damping_fit_degree", "loop_delay_s"},
    )
    bounds_t = _take(_table(data, "bounds"), "bounds", {"Kp", "Kd", "wc"})
    obj_t = _take(_table(data, "objective"), "objective", {"weight", "design_load"})
    return TuningProblem(
        name=name,
        plant=plant,
        loads=loads,
        filt=QFilter(kind=ctrl.get("filter", "butterworth"), order=ctrl.get("filter_order", 2)),
        damping_ratio=_number("controller", "damping_ratio", ctrl.get("damping_ratio", 0.875)),
        damping_fit_degree=ctrl.get("damping_fit_degree", 8),
        loop_delay_s=_number("controller", "loop_delay_s", ctrl.get("loop_delay_s", 0.0)),
        requirements=Requirements.from_table(_table(data, "requirements")),
        bounds=Bounds(**{k: _pair(k, v) for k, v in bounds_t.items()}),
        objective=Objective(
            weight=_number("objective", "weight", obj_t.get("weight", 0.5)),
            design_load=_design_load(obj_t.get("design_load"), loads),
        ),
        grid=Grid(
            omega_min=_number("grid", "omega_min", grid_t.get("omega_min", 1.0)),
            omega_max=_number("grid", "omega_max", grid_t.get("omega_max", 1e5)),
            points=points,
        ),
    )


# ----------------------------------------------------------------------------- reading the file

_TOML_AT = re.compile(r"^(?P<what>.*) \(at (?:line (?P<line>\d+), column (?P<col>\d+)|end of document)\)$")
_FIELD = re.compile(r"`(?P<table>[A-Za-z_][\w-]*)(?:\.(?P<key>[A-Za-z_][\w-]*))?")
_HEADER = re.compile(r"^\[\s*(?P<name>[\w-]+)\s*\]\s*(#.*)?$")
_KEY = re.compile(r"^(?P<key>[\w-]+)\s*=")


def _line_of(text: str, table: str | None, key: str | None) -> int | None:
    """Line number of ``key`` in ``[table]`` (``key=None``: the header; ``table=None``: top level)."""
    current: str | None = None
    for number, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        header = _HEADER.match(line)
        if header:
            current = header["name"]
            if key is None and current == table:
                return number
            continue
        assignment = _KEY.match(line)
        if assignment and key is not None and current == table and assignment["key"] == key:
            return number
    return None


def _where(path: Path, text: str, message: str) -> str:
    """``path, line N`` of the field a validation message names first (just ``path`` if not written)."""
    found = _FIELD.search(message)
    line = None
    if found:
        table, key = found["table"], found["key"]
        line = _line_of(text, table, key) if key else (_line_of(text, table, None)
                                                        or _line_of(text, None, table))
    return f"{path}, line {line}" if line else f"{path}"


def _read_text(p: Path) -> str:
    """The text of problem file ``p`` (BOM stripped), or a :class:`ProblemFileError` saying what it is."""
    try:
        info = p.stat()
    except FileNotFoundError:
        raise ProblemFileError(f"problem file not found: {p}") from None
    except OSError as err:
        raise ProblemFileError(f"{p}: cannot read: {err.strerror or err}") from err
    if stat.S_ISDIR(info.st_mode):
        raise ProblemFileError(f"{p}: is a directory, not a problem file")
    if not stat.S_ISREG(info.st_mode):  # a device, pipe or socket: reading could block or never end
        raise ProblemFileError(f"{p}: is not a regular file (a problem file is a TOML text file)")
    if info.st_size > MAX_FILE_BYTES:
        raise ProblemFileError(
            f"{p}: is {info.st_size} bytes, more than the {MAX_FILE_BYTES} a problem file may have"
        )
    try:
        raw = p.read_bytes()
    except OSError as err:
        raise ProblemFileError(f"{p}: cannot read: {err.strerror or err}") from err
    try:
        text = raw.decode("utf-8-sig")  # an editor's UTF-8 byte-order mark is not part of the TOML
    except UnicodeDecodeError as err:
        line = raw[: err.start].count(b"\n") + 1
        hint = " (it looks like UTF-16; save it as UTF-8)" if raw[:2] in (b"\xff\xfe", b"\xfe\xff") else ""
        raise ProblemFileError(
            f"{p}, line {line}: not a text file: byte {raw[err.start]:#04x} is not UTF-8{hint}"
        ) from err
    if not text.strip():
        raise ProblemFileError(f"{p}: is empty (a problem file needs at least a [plant] table)")
    return text


def load_problem(path: str | os.PathLike[str]) -> TuningProblem:
    """Read a problem file (TOML, format in this module's docstring and the README).

    Parameters
    ----------
    path : str or os.PathLike
        The file; UTF-8, a leading byte-order mark is allowed.

    Raises
    ------
    TypeError
        If ``path`` is not a str or path-like.
    ProblemFileError
        If the file does not exist or is not a readable, non-empty regular text file of at most
        :data:`MAX_FILE_BYTES`, is not valid TOML, or holds an unknown key or a wrong type.
    ValidationError
        If a value is outside its allowed range or a size over its budget.

    Every message is one line starting with the file and, where it can be found, the line.
    """
    if isinstance(path, bool) or not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"`path` must be a str or os.PathLike, got {type(path).__name__}")
    p = Path(path)
    text = _read_text(p)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        at = _TOML_AT.match(str(err))
        if at and at["line"]:
            where = f"{p}, line {at['line']}, column {at['col']}"
        else:
            where = f"{p}, line {text.count(chr(10)) + 1}" if at else f"{p}"
        raise ProblemFileError(f"{where}: not valid TOML: {at['what'] if at else err}") from err
    try:
        return problem_from_dict(data, default_name=p.stem)
    except SeaoptError as err:  # the same error, now saying where in which file
        message = str(err)
        raise type(err)(f"{_where(p, text, message)}: {message}") from err
