"""The registry of goals and :class:`Requirements`, the set of goals of a problem.

:data:`REGISTRY` lists every goal class; the problem file's ``[requirements]`` table,
the README's table of keys and the generated tests are all read off it. A key left out
of the table takes the goal's default level (``None``: off); ``key = false`` switches a
goal off.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator, Mapping
from typing import Any

from ..errors import ProblemFileError, ValidationError
from .bandwidth import Bandwidth, DCGain
from .base import Goal
from .bounds import FrequencyBounds
from .effort import EFFORT_MAPS, LoadedEffort, NominalEffort
from .margins import DelayMargin, GainMargin, PhaseMargin
from .passivity import Passive
from .peaks import PeakDy, PeakNy, PeakRy
from .poles import DampingMin, DecayRateMin
from .sensitivity import ComplementaryPeak, DiskMargin, NoiseEffortPeak, SensitivityPeak
from .step import STEP_GOALS

__all__ = ["REGISTRY", "DEFAULTS", "Requirements", "goal_class"]

#: every goal class, in the order of tables and output
REGISTRY: tuple[type[Goal], ...] = (PhaseMargin, DelayMargin, GainMargin, Bandwidth, DCGain, NominalEffort,
                                    LoadedEffort, PeakRy, PeakDy, PeakNy, SensitivityPeak, ComplementaryPeak,
                                    NoiseEffortPeak, DiskMargin, Passive, FrequencyBounds, DampingMin,
                                    DecayRateMin, *STEP_GOALS)

#: the report's requirements: the level a key takes when the problem file leaves it out
DEFAULTS: dict[str, float] = {"phase_margin_deg": 45.0, "delay_margin_s": 1.25e-3, "bandwidth_min": 40.0,
                              "effort_max_db": 15.0}

#: problem-file keys that are options of a goal rather than a level: option -> the goal's key
OPTIONS = {"effort_map": "effort_max_db", **{k: cls.key for cls in REGISTRY for k in cls.option_keys}}


def goal_class(key: str, options: Mapping[str, Any] | None = None) -> type[Goal]:
    """The goal class for a problem-file key (and its options, e.g. ``effort_map``)."""
    if key == NominalEffort.key:
        effort_map = (options or {}).get("effort_map", "nominal")
        if effort_map not in EFFORT_MAPS:
            raise ValidationError(
                f"`requirements.effort_map` must be 'nominal' or 'loaded', got {effort_map!r}")
        return NominalEffort if effort_map == "nominal" else LoadedEffort
    for cls in REGISTRY:
        if cls.key == key:
            return cls
    raise KeyError(key)


class Requirements:
    """The goals of a problem, at most one per key; immutable and hashable.

    Parameters
    ----------
    levels
        ``key = level`` per goal (``None`` switches it off); keys left out take
        :data:`DEFAULTS`. ``effort_map`` (``"nominal"`` or ``"loaded"``) chooses the effort map.

    Examples
    --------
    >>> r = Requirements(gain_margin_db=6.0, effort_max_db=None)
    >>> sorted(r.active())
    ['bandwidth_min', 'delay_margin_s', 'gain_margin_db', 'phase_margin_deg']
    """

    __slots__ = ("goals",)
    goals: tuple[Goal, ...]

    def __init__(self, **levels: Any) -> None:
        soft = _soft_keys(levels.pop("soft", ()))
        keys = {cls.key for cls in REGISTRY} | set(OPTIONS)
        unknown = sorted(set(levels) - keys)
        if unknown:
            raise ValidationError(f"unknown requirement `requirements.{unknown[0]}`; allowed: "
                                  + ", ".join(sorted(keys)))
        options = {k: levels[k] for k in OPTIONS if k in levels}
        merged = {**DEFAULTS, **{k: v for k, v in levels.items() if k not in OPTIONS}}
        for option, owner in OPTIONS.items():
            if option in options and option != "effort_map" and merged.get(owner) is None:
                raise ValidationError(f"`requirements.{option}` is an option of `requirements.{owner}`, "
                                      "which is off: give its level too")
        goals = []
        for key in dict.fromkeys(cls.key for cls in REGISTRY):
            level = merged.get(key)
            if level is not None:
                goal = goal_class(key, options).from_value(level, options)
                goals.append(dataclasses.replace(goal, soft=True) if key in soft else goal)
        missing = sorted(soft - {g.key for g in goals})
        if missing:
            raise ValidationError(f"`requirements.soft` names `{missing[0]}`, which is off: "
                                  "give its level too")
        object.__setattr__(self, "goals", tuple(goals))

    @property
    def soft(self) -> tuple[str, ...]:
        """Keys of the soft goals (objectives rather than constraints)."""
        return tuple(g.key for g in self.goals if g.soft)

    def hard(self) -> tuple[Goal, ...]:
        """The goals that must hold."""
        return tuple(g for g in self.goals if not g.soft)

    @classmethod
    def of(cls, goals: tuple[Goal, ...]) -> Requirements:
        """Requirements holding exactly ``goals``."""
        req = cls.__new__(cls)
        if len({g.key for g in goals}) != len(goals):
            raise ValidationError("at most one goal per requirement key")
        object.__setattr__(req, "goals", tuple(goals))
        return req

    @classmethod
    def from_table(cls, table: Mapping[str, Any]) -> Requirements:
        """From a problem file's ``[requirements]`` table (``false`` switches a goal off)."""
        keys = {cls.key for cls in REGISTRY} | set(OPTIONS) | {"soft"}
        unknown = sorted(set(table) - keys)
        if unknown:
            raise ProblemFileError(f"unknown key `requirements.{unknown[0]}`; "
                                   "allowed keys in [requirements]: "
                                   + ", ".join(sorted(keys)))
        levels: dict[str, Any] = {}
        for key, value in table.items():
            if key in OPTIONS or key == "soft":
                levels[key] = value
            elif value is False:
                levels[key] = None
            elif (value is True and goal_class(key).true_level is not None) or not goal_class(key).numeric:
                levels[key] = value
            elif isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ProblemFileError(f"`requirements.{key}` must be a number or false, got {value!r}")
            else:
                levels[key] = float(value)
        return cls(**levels)

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("Requirements is immutable")

    def __iter__(self) -> Iterator[Goal]:
        return iter(self.goals)

    def __len__(self) -> int:
        return len(self.goals)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Requirements) and self.goals == other.goals

    def __hash__(self) -> int:
        return hash(self.goals)

    def __repr__(self) -> str:
        soft = f", soft={list(self.soft)}" if self.soft else ""
        return "Requirements(" + ", ".join(f"{g.key}={g.level!r}" for g in self.goals) + soft + ")"

    def get(self, key: str) -> Goal:
        """The goal of ``key`` (``KeyError`` if off)."""
        for g in self.goals:
            if g.key == key:
                return g
        raise KeyError(key)

    def active(self) -> dict[str, float]:
        """The switched-on goals, key -> level."""
        return {g.key: g.level for g in self.goals}

    def replace(self, **levels: Any) -> Requirements:
        """A copy with some levels changed (``None`` switches a goal off)."""
        current: dict[str, Any] = {cls.key: None for cls in REGISTRY}
        for g in self.goals:
            current[g.key] = g.file_value()
            current.update(g.options())
        merged = {**current, **levels}
        if "soft" not in levels:  # the soft goals stay soft while they are on
            merged["soft"] = [k for k in self.soft if merged.get(k) is not None]
        return Requirements(**merged)


def _soft_keys(value: Any) -> frozenset[str]:
    """The ``soft = [...]`` list of goal keys, checked."""
    known = {cls.key for cls in REGISTRY}
    if not isinstance(value, (list, tuple)) or not all(isinstance(k, str) for k in value):
        raise ValidationError(f"`requirements.soft` must be a list of goal keys, got {value!r}")
    unknown = sorted(set(value) - known)
    if unknown:
        raise ValidationError(f"`requirements.soft` names an unknown goal `{unknown[0]}`; allowed: "
                              + ", ".join(sorted(known)))
    return frozenset(value)


def goal_table() -> str:
    """The README's table of ``[requirements]`` keys, read off :data:`REGISTRY` (Markdown)."""
    rows = ["| key | unit | sense | range | default | definition |", "|---|---|---|---|---|---|"]
    seen = set()
    for cls in REGISTRY:
        if cls.key in seen:
            continue
        seen.add(cls.key)
        default = DEFAULTS.get(cls.key)
        sense = ">= level" if cls.sense == "min" else "<= level"
        lo, hi = cls.bounds
        text = cls.definition.replace("|", "\\|")  # a bare | would end the Markdown cell
        level = "off" if default is None else f"{default:g}"
        rows.append(f"| `{cls.key}` | {cls.unit} | {sense} | [{lo:g}, {hi:g}] | {level} | {text} |")
    return "\n".join(rows)
