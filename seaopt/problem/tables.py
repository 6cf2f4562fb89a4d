"""A problem file's tables, as :func:`tomllib.loads` returns them, to a :class:`TuningProblem`.

The format is described in :mod:`seaopt.problem`; reading the file: :mod:`seaopt.problem.file`.
Every error is one line naming the field and what is allowed: a wrong type or an unknown key is a
:class:`~seaopt.errors.ProblemFileError`, a value out of its range or a size over its budget a
:class:`~seaopt.errors.ValidationError`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ProblemFileError, SeaoptError, ValidationError
from ..goals.requirements import Requirements, goal_class
from ..loop.controller import DESIGN_RANGES, QFilter
from ..loop.frf_data import parse_source, read_frf_csv
from ..loop.measured import MeasuredPlant
from ..loop.model import LOAD_RANGES, PLANT_RANGES, Load, ParamRange, SEAParams, log_spaced_loads, short
from .budgets import (
    DAMPING_RATIO,
    DESIGN_LOAD_RTOL,
    GRID_OMEGA,
    INTEGERS,
    LOOP_DELAY,
    MAX_GRID_POINTS,
    MAX_LOAD_POINTS,
    MAX_LOADS,
    WEIGHT,
    estimate_text,
    integer_in,
    over_limit,
    shown,
)
from .tuning_problem import Bounds, Grid, Objective, TuningProblem
from .uncertainty_table import uncertainty_from_table, uncertainty_range

__all__ = ["problem_from_dict", "allowed_range", "TABLES"]

# ----------------------------------------------------------------------------- the file's tables

#: the tables of a problem file (besides the top-level ``name``)
TABLES = {"plant", "loads", "controller", "requirements", "bounds", "objective", "grid", "uncertainty"}


def _take(table: dict[str, Any], name: str, allowed: set[str]) -> dict[str, Any]:
    unknown = sorted(set(table) - allowed, key=str)  # key=str: a dict from code may have other keys
    if unknown:
        raise ProblemFileError(
            f"unknown key `{name}.{unknown[0]}`; allowed keys in [{name}]: {', '.join(sorted(allowed))}"
        )
    return table


def allowed_range(table: str, key: str) -> str:
    """What ``table.key`` of a problem file allows, as the range messages say it ("" if unknown).

    Examples
    --------
    >>> allowed_range("plant", "k_g"), allowed_range("loads", "count"), allowed_range("plant", "x")
    ('in [1, 1e8] N m/rad', 'an integer in [1, 200]', '')
    """
    if table == "plant" and key in PLANT_RANGES:
        return str(PLANT_RANGES[key])
    if table == "requirements":
        try:
            cls = goal_class(key)
        except (KeyError, SeaoptError):
            return ""
        if not getattr(cls, "numeric", True) or getattr(cls, "bounds", None) is None:
            return ""  # a goal whose level is no number states what it takes itself
        lo, hi = cls.bounds
        return f"in [{short(lo)}, {short(hi)}]" + ("" if cls.unit == "-" else f" {cls.unit}")
    if table == "uncertainty":
        return uncertainty_range(key)
    allowed = _RANGES.get(f"{table}.{key}")
    return "" if allowed is None else str(allowed)


#: the ranges of the file's numbers besides the plant's and the goals' (the checks are in the classes)
_RANGES: dict[str, ParamRange | str] = {
    "loads.I_l": LOAD_RANGES["I_l"], "loads.I_l_min": LOAD_RANGES["I_l"], "loads.I_l_max": LOAD_RANGES["I_l"],
    "loads.d_l": LOAD_RANGES["d_l"], "objective.design_load": LOAD_RANGES["I_l"],
    "objective.weight": WEIGHT, "controller.damping_ratio": DAMPING_RATIO,
    "controller.loop_delay_s": LOOP_DELAY, "grid.omega_min": GRID_OMEGA, "grid.omega_max": GRID_OMEGA,
    "bounds.Kp": DESIGN_RANGES["Kp"], "bounds.Kd": DESIGN_RANGES["Kd"],
    "bounds.wc": ParamRange(0.0, DESIGN_RANGES["wc"].hi, "rad/s"),
    "loads.count": f"an integer in [1, {MAX_LOADS}]", "grid.points": f"an integer in [10, {MAX_GRID_POINTS}]",
    "controller.filter_order": "an integer in [1, 8] (0 with filter 'none')",
    "controller.damping_fit_degree": "an integer in [0, 20]",
    "controller.filter": "'butterworth', 'binomial' or 'none'",
}


def _check_sizes(value: Any, where: str) -> None:
    """Refuse an integer no float can hold anywhere in ``value`` (a TOML integer has no size limit)."""
    if isinstance(value, dict):
        for key, item in value.items():
            _check_sizes(item, f"{where}.{key}" if where else str(key))
    elif isinstance(value, (list, tuple)):
        for item in value:
            _check_sizes(item, where)
    elif isinstance(value, INTEGERS) and not isinstance(value, bool):
        try:
            float(value)
        except OverflowError:
            table, _, key = where.partition(".")
            allowed = allowed_range(table, key) or "a number a float can hold"
            raise ValidationError(f"`{where}` must be {allowed}, got {shown(value)}") from None


def _number(table: str, key: str, value: Any) -> float:
    """``value`` as a float; a wrong type or an integer beyond a float's range names the field's range."""
    allowed = allowed_range(table, key)
    if isinstance(value, bool) or not isinstance(value, (*INTEGERS, float, np.floating)):
        raise ProblemFileError(
            f"`{table}.{key}` must be a number{f' ({allowed})' if allowed else ''}, got {shown(value)}")
    try:
        return float(value)
    except OverflowError:  # a TOML integer has no size limit
        raise ValidationError(
            f"`{table}.{key}` must be a finite number{f' {allowed}' if allowed else ''}, got {shown(value)}"
        ) from None


def _levels(table: dict[str, Any]) -> dict[str, Any]:
    """The ``[requirements]`` table with every level (not ``false``) a finite float.

    A wrong type, an integer beyond a float or a non-finite level is refused here, naming the
    goal's range; whether the level lies in it is the goal's own check.
    """
    levels = dict(table)
    for key, value in table.items():
        if value is False or not isinstance(key, str):
            continue
        try:
            cls = goal_class(key)
        except KeyError:  # an option (effort_map) or an unknown key: Requirements.from_table names them
            continue
        if (value is True and cls.true_level is not None) or not cls.numeric:
            continue  # `passive = true`, `[[requirements.bound]]`: the goal reads its own value
        allowed = allowed_range("requirements", key)
        if isinstance(value, bool) or not isinstance(value, (*INTEGERS, float, np.floating)):
            raise ProblemFileError(
                f"`requirements.{key}` must be a number {allowed} or false, got {shown(value)}")
        level = _number("requirements", key, value)
        if not math.isfinite(level):
            raise ValidationError(
                f"`requirements.{key}` must be a finite number {allowed}, got {shown(value)}")
        levels[key] = level
    return levels


def _pair(key: str, value: Any) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        allowed = allowed_range("bounds", key)
        raise ProblemFileError(
            f"`bounds.{key}` must be a list [lower, upper]{f', each {allowed}' if allowed else ''}, "
            f"got {shown(value)}")
    return (_number("bounds", key, value[0]), _number("bounds", key, value[1]))


def _table(data: Mapping[str, Any], name: str) -> dict[str, Any]:
    value = data.get(name, {})
    if not isinstance(value, dict):
        raise ProblemFileError(f"`{name}` must be a table [{name}], got {shown(value)}")
    return value


def _loads(t: dict[str, Any], points: int) -> tuple[Load, ...]:
    _take(t, "loads", {"I_l", "I_l_min", "I_l_max", "count", "d_l"})
    d_l = _number("loads", "d_l", t.get("d_l", 0.0))
    budget = "the NLP grows with every load: {}; see docs/ranges.md"
    if "I_l" in t:
        both = sorted({"I_l_min", "I_l_max", "count"} & set(t))
        if both:
            raise ProblemFileError(f"`loads.I_l` and `loads.{both[0]}`: give either the list `I_l` or the "
                                   "log-spaced `I_l_min`/`I_l_max`/`count`, not both")
        values = list(t["I_l"]) if isinstance(t["I_l"], (list, tuple)) else [t["I_l"]]
        if len(values) > MAX_LOADS:  # refused before anything is built
            raise ValidationError(
                f"`loads.I_l` must hold at most {MAX_LOADS} inertias, got {len(values)} "
                f"({budget.format(estimate_text(len(values), points))})"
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
    count = t["count"]
    if isinstance(count, bool) or not isinstance(count, INTEGERS):
        raise ProblemFileError(f"`loads.count` must be an integer in [1, {MAX_LOADS}], got {shown(count)}")
    why = budget.format(estimate_text(int(count), points)) if over_limit(count, MAX_LOADS) else ""
    count = integer_in("loads", "count", count, 1, MAX_LOADS, why)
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
    listed, count = [f"{ld.I_l:.7g}" for ld in loads], ""
    if len(listed) > 12:  # one line: the ends of a long list
        listed, count = [*listed[:6], "...", *listed[-3:]], f" ({len(loads)} loads)"
    raise ValidationError(
        f"`objective.design_load` must be one of the loads [{', '.join(listed)}] kg m^2{count}, got {given!r}"
    )


def _measured(plant_t: dict[str, Any], loads_t: dict[str, Any], base: Path) -> MeasuredPlant | None:
    """``plant.frf``: measured responses (``"FILE"`` load locked, ``"FILE@0.3"`` at a known load)."""
    if "frf" not in plant_t:
        return None
    names = plant_t.pop("frf")
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise ProblemFileError(f"`plant.frf` must be a list of file names (\"FILE\" or \"FILE@I_l\"), "
                               f"got {shown(names)}")
    if len(names) > MAX_LOADS:
        raise ValidationError(f"`plant.frf` must name at most {MAX_LOADS} files, got {len(names)}")
    data = []
    for text in names:
        name, inertia = parse_source(text)
        path = Path(name) if Path(name).is_absolute() else base / name
        data.append(read_frf_csv(path, inertia))
    return MeasuredPlant(tuple(data), _number("loads", "d_l", loads_t.get("d_l", 0.0)))


def _measured_loads(measured: MeasuredPlant, loads_t: dict[str, Any], points: int) -> tuple[Load, ...]:
    """The measured configurations are the loads; a given ``loads`` table must list the same ones."""
    if not ({"I_l", "I_l_min", "I_l_max", "count"} & set(loads_t)):
        return tuple(Load(I_l=v, d_l=measured.d_l) for v in measured.inertias)
    return _loads(loads_t, points)  # TuningProblem pairs them with the measurements


def problem_from_dict(data: Mapping[str, Any], default_name: str = "problem",
                      base: str | os.PathLike[str] | None = None) -> TuningProblem:
    """Build a :class:`TuningProblem` from the parsed contents of a problem file.

    Parameters
    ----------
    data : dict
        The tables of a problem file, as :func:`tomllib.loads` returns them.
    default_name : str
        Name of the problem when ``data`` has no ``name``.
    base : path-like or None
        The directory the file names of ``plant.frf`` are relative to (default: the current one).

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
    unknown = sorted(set(data) - TABLES - {"name"}, key=str)
    if unknown:
        raise ProblemFileError(
            f"unknown table or key `{unknown[0]}`; allowed: name, {', '.join(sorted(TABLES))}"
        )
    _check_sizes(dict(data), "")
    name = data.get("name", default_name)
    if not isinstance(name, str):
        raise ProblemFileError(f"`name` must be a string, got {shown(name)}")
    plant_t = _take(dict(_table(data, "plant")), "plant", {*SEAParams.field_names(), "frf"})
    missing = [n for n in SEAParams.field_names() if n not in plant_t and n != "d_cm"]
    if missing:
        raise ProblemFileError(f"`plant.{missing[0]}` is required")
    measured = _measured(plant_t, _table(data, "loads"), Path(base) if base is not None else Path.cwd())
    plant = SEAParams(**{k: _number("plant", k, v) for k, v in plant_t.items()})
    grid_t = _take(_table(data, "grid"), "grid", {"omega_min", "omega_max", "points"})
    points = grid_t.get("points", 200)
    # the file's budgets, before the loads are made (a Grid alone accepts REFINEMENT times more)
    points = integer_in("grid", "points", points, 10, MAX_GRID_POINTS,
                        estimate_text(1, points) if over_limit(points, MAX_GRID_POINTS) else "")
    loads_t = _table(data, "loads")
    loads = _loads(loads_t, points) if measured is None else _measured_loads(measured, loads_t, points)
    if not loads:
        raise ValidationError("`loads.I_l` must hold at least one load inertia [kg m^2], got []")
    uncertainty = uncertainty_from_table(_table(data, "uncertainty"), plant)
    plants = 1 + len(uncertainty.variants)  # every load on every plant: the NLP's scenarios
    if len(loads) * plants * points > MAX_LOAD_POINTS:
        sizes, got, fewer = ("`loads` x `grid.points`", f"{len(loads)}", "loads") if plants == 1 else (
            "`loads` x plants x `grid.points`", f"{len(loads)} x {plants}", "loads, variants")
        raise ValidationError(
            f"{sizes} must be at most {MAX_LOAD_POINTS}, got {got} x {points} "
            f"({estimate_text(len(loads) * plants, points)}); use fewer {fewer} or points"
        )
    ctrl = _take(
        _table(data, "controller"),
        "controller",
        {"filter", "filter_order", "damping_ratio", "damping_fit_degree", "loop_delay_s"},
    )
    bounds_t = _take(_table(data, "bounds"), "bounds", {"Kp", "Kd", "wc"})
    obj_t = _take(_table(data, "objective"), "objective", {"weight", "design_load", "kind", "margin"})
    kind = ctrl.get("filter", "butterworth")
    if kind not in ("butterworth", "binomial", "none"):  # QFilter's message would print any value whole
        error = ValidationError if isinstance(kind, str) else ProblemFileError
        raise error(f"`controller.filter` must be {allowed_range('controller', 'filter')}, got {shown(kind)}")
    order = integer_in("controller", "filter_order", ctrl.get("filter_order", 2), 0, 8)
    return TuningProblem(
        name=name,
        plant=plant,
        loads=loads,
        filt=QFilter(kind=kind, order=order),
        damping_ratio=_number("controller", "damping_ratio", ctrl.get("damping_ratio", 0.875)),
        damping_fit_degree=ctrl.get("damping_fit_degree", 8),
        loop_delay_s=_number("controller", "loop_delay_s", ctrl.get("loop_delay_s", 0.0)),
        requirements=Requirements.from_table(_levels(_table(data, "requirements"))),
        bounds=Bounds(**{k: _pair(k, v) for k, v in bounds_t.items()}),
        objective=Objective(
            weight=_number("objective", "weight", obj_t.get("weight", 0.5)),
            design_load=_design_load(obj_t.get("design_load"), loads),
            kind=obj_t.get("kind", "report"),
            margin=obj_t.get("margin"),
        ),
        grid=Grid(
            omega_min=_number("grid", "omega_min", grid_t.get("omega_min", 1.0)),
            omega_max=_number("grid", "omega_max", grid_t.get("omega_max", 1e5)),
            points=points,
        ),
        uncertainty=uncertainty,
        measured=measured,
    )
