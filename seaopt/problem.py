"""Tuning problems as data: the frozen :class:`TuningProblem` and its TOML file format.

A problem file has one plain ``key = value`` line per parameter, in these
tables (every key optional unless marked; unknown tables or keys are errors):

``name``
    Problem name (top level, string).
``[plant]``
    The :class:`~seaopt.loop.model.SEAParams` fields ``n, k_tau, I_m, d_m, d_mg, d_gl,
    k_g, k_b`` (all required) and ``d_cm``.
``[loads]``
    Either ``I_l = [..]`` (list of inertias) or ``I_l_min``, ``I_l_max``, ``count``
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
    inertia the objective is evaluated at; default the smallest).
``[grid]``
    ``omega_min``, ``omega_max`` [rad/s] and ``points`` of the optimiser's grid.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import ProblemFileError, ValidationError
from .goals.requirements import Requirements
from .loop.controller import QFilter, check_proper
from .loop.model import (
    Load,
    SEAParams,
    check_nonnegative,
    check_positive,
    log_spaced_loads,
    lumped_actuator,
)
from .loop.responses import LoopSpec

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["Bounds", "Objective", "Grid", "TuningProblem", "load_problem", "problem_from_dict"]


def _check_interval(name: str, pair: tuple[float, float], unit: str) -> None:
    lo, hi = pair
    check_nonnegative("bounds", f"{name}[0]", lo, unit)
    check_nonnegative("bounds", f"{name}[1]", hi, unit)
    if not lo < hi:
        raise ValidationError(f"`bounds.{name}` must have lower < upper ({unit}), got [{lo!r}, {hi!r}]")


@dataclass(frozen=True, kw_only=True)
class Bounds:
    """Box bounds on the tunables: ``Kp`` [-], ``Kd`` [s], ``wc`` [rad/s]."""

    Kp: tuple[float, float] = (0.0, 20.0)
    Kd: tuple[float, float] = (0.0, 0.2)
    wc: tuple[float, float] = (0.0, 1500.0)

    def __post_init__(self) -> None:
        _check_interval("Kp", self.Kp, "-")
        _check_interval("Kd", self.Kd, "s")
        _check_interval("wc", self.wc, "rad/s")


@dataclass(frozen=True, kw_only=True)
class Objective:
    """Report eq. 14 ``w / omega_b + (1 - w) / omega_0dB`` at ``design_load``."""

    weight: float = 0.5
    design_load: Load = field(default_factory=lambda: Load(I_l=0.04))

    def __post_init__(self) -> None:
        check_nonnegative("objective", "weight", self.weight, "-")
        if self.weight > 1.0:
            raise ValidationError(f"`objective.weight` must be in [0, 1], got {self.weight!r}")


@dataclass(frozen=True, kw_only=True)
class Grid:
    """Log frequency grid of the optimiser's sampled requirements [rad/s]."""

    omega_min: float = 1.0
    omega_max: float = 1e5
    points: int = 200

    def __post_init__(self) -> None:
        check_positive("grid", "omega_min", self.omega_min, "rad/s")
        check_positive("grid", "omega_max", self.omega_max, "rad/s")
        if not self.omega_min < self.omega_max:
            raise ValidationError(
                f"`grid` must have omega_min < omega_max, got {self.omega_min!r} >= {self.omega_max!r}"
            )
        if isinstance(self.points, bool) or not isinstance(self.points, int) or self.points < 10:
            raise ValidationError(f"`grid.points` must be an integer >= 10, got {self.points!r}")


@dataclass(frozen=True, kw_only=True)
class TuningProblem:
    """Everything that defines a tuning problem (formulation.md section 5)."""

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
        if not self.loads:
            raise ValidationError("`loads` must hold at least one load inertia")
        if not 0.0 < self.damping_ratio < 1.0:
            raise ValidationError(
                f"`controller.damping_ratio` must be in (0, 1), got {self.damping_ratio!r}"
            )
        deg = self.damping_fit_degree
        if isinstance(deg, bool) or not isinstance(deg, int) or not 0 <= deg <= 20:
            raise ValidationError(
                f"`controller.damping_fit_degree` must be an integer in [0, 20], got {deg!r}"
            )
        check_proper(self.filt, lumped_actuator(self.plant))
        check_nonnegative("controller", "loop_delay_s", self.loop_delay_s, "s")
        for goal in self.requirements:
            goal.validate(self.loads)

    def spec(self) -> LoopSpec:
        """Loop structure: lumped plant controlled with the lumped model inside the DOB."""
        act = lumped_actuator(self.plant)
        return LoopSpec(act, act, self.filt, self.loop_delay_s)


_TABLES = {"plant", "loads", "controller", "requirements", "bounds", "objective", "grid"}


def _take(table: dict[str, Any], name: str, allowed: set[str]) -> dict[str, Any]:
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise ProblemFileError(
            f"unknown key `{name}.{unknown[0]}`; allowed keys in [{name}]: {', '.join(sorted(allowed))}"
        )
    return table


def _number(table: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ProblemFileError(f"`{table}.{key}` must be a number, got {value!r}")
    return float(value)


def _pair(key: str, value: Any) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise ProblemFileError(f"`bounds.{key}` must be a list [lower, upper], got {value!r}")
    return (_number("bounds", key, value[0]), _number("bounds", key, value[1]))


def _table(data: dict[str, Any], name: str) -> dict[str, Any]:
    value = data.get(name, {})
    if not isinstance(value, dict):
        raise ProblemFileError(f"`{name}` must be a table [{name}], got {value!r}")
    return value


def _loads(t: dict[str, Any]) -> tuple[Load, ...]:
    _take(t, "loads", {"I_l", "I_l_min", "I_l_max", "count", "d_l"})
    d_l = _number("loads", "d_l", t.get("d_l", 0.0))
    if "I_l" in t:
        if {"I_l_min", "I_l_max", "count"} & set(t):
            raise ProblemFileError("`loads`: give either `I_l` or `I_l_min`/`I_l_max`/`count`, not both")
        values = t["I_l"] if isinstance(t["I_l"], list) else [t["I_l"]]
        return tuple(Load(I_l=_number("loads", "I_l", v), d_l=d_l) for v in values)
    missing = {"I_l_min", "I_l_max", "count"} - set(t)
    if missing:
        raise ProblemFileError(f"`loads`: missing `{sorted(missing)[0]}` (or give `I_l = [...]`)")
    count = t["count"]
    if isinstance(count, bool) or not isinstance(count, int):
        raise ProblemFileError(f"`loads.count` must be an integer, got {count!r}")
    lo, hi = _number("loads", "I_l_min", t["I_l_min"]), _number("loads", "I_l_max", t["I_l_max"])
    return log_spaced_loads(lo, hi, count, d_l)


def _requirements(t: dict[str, Any]) -> Requirements:
    return Requirements.from_table(t)


def problem_from_dict(data: dict[str, Any], default_name: str = "problem") -> TuningProblem:
    """Build a :class:`TuningProblem` from the parsed contents of a problem file.

    Raises
    ------
    ProblemFileError
        On an unknown table or key, or a value of the wrong type.
    ValidationError
        On a value outside its allowed range (the message names the field).
    """
    unknown = sorted(set(data) - _TABLES - {"name"})
    if unknown:
        raise ProblemFileError(
            f"unknown table or key `{unknown[0]}`; allowed: name, {', '.join(sorted(_TABLES))}"
        )
    plant_t = _take(_table(data, "plant"), "plant", set(SEAParams.field_names()))
    missing = [n for n in SEAParams.field_names() if n not in plant_t and n != "d_cm"]
    if missing:
        raise ProblemFileError(f"`plant.{missing[0]}` is required")
    plant = SEAParams(**{k: _number("plant", k, v) for k, v in plant_t.items()})
    loads = _loads(_table(data, "loads"))
    if not loads:
        raise ValidationError("`loads.I_l` must hold at least one load inertia [kg m^2], got []")
    ctrl = _take(
        _table(data, "controller"),
        "controller",
        {"filter", "filter_order", "damping_ratio", "damping_fit_degree", "loop_delay_s"},
    )
    bounds_t = _take(_table(data, "bounds"), "bounds", {"Kp", "Kd", "wc"})
    obj_t = _take(_table(data, "objective"), "objective", {"weight", "design_load"})
    grid_t = _take(_table(data, "grid"), "grid", {"omega_min", "omega_max", "points"})
    design_I = _number("objective", "design_load", obj_t.get("design_load", min(ld.I_l for ld in loads)))
    check_positive("objective", "design_load", design_I, "kg m^2")
    d_l = loads[0].d_l
    return TuningProblem(
        name=str(data.get("name", default_name)),
        plant=plant,
        loads=loads,
        filt=QFilter(kind=ctrl.get("filter", "butterworth"), order=ctrl.get("filter_order", 2)),
        damping_ratio=_number("controller", "damping_ratio", ctrl.get("damping_ratio", 0.875)),
        damping_fit_degree=ctrl.get("damping_fit_degree", 8),
        loop_delay_s=_number("controller", "loop_delay_s", ctrl.get("loop_delay_s", 0.0)),
        requirements=_requirements(_table(data, "requirements")),
        bounds=Bounds(**{k: _pair(k, v) for k, v in bounds_t.items()}),
        objective=Objective(
            weight=_number("objective", "weight", obj_t.get("weight", 0.5)),
            design_load=Load(I_l=design_I, d_l=d_l),
        ),
        grid=Grid(
            omega_min=_number("grid", "omega_min", grid_t.get("omega_min", 1.0)),
            omega_max=_number("grid", "omega_max", grid_t.get("omega_max", 1e5)),
            points=grid_t.get("points", 200),
        ),
    )


def load_problem(path: str | Path) -> TuningProblem:
    """Read a problem file (TOML, format in this module's docstring and the README).

    Raises
    ------
    ProblemFileError
        If the file does not exist, is not valid TOML, or holds an unknown key.
    ValidationError
        If a value is outside its allowed range.
    """
    p = Path(path)
    if not p.is_file():
        raise ProblemFileError(f"problem file not found: {p}")
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as err:
        raise ProblemFileError(f"{p}: not valid TOML: {err}") from err
    except UnicodeDecodeError as err:
        raise ProblemFileError(f"{p}: not a text file: {err}") from err
    return problem_from_dict(data, default_name=p.stem)


