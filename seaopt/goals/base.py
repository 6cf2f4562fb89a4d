"""The goal protocol: one class per kind of requirement, owning every place it appears.

A :class:`Goal` is a frozen dataclass holding its level. Its class states the
problem-file key, unit, sense and allowed range, and implements the evaluators:

============================  ==================================================
hook                          used by
============================  ==================================================
:meth:`Goal.exact`            the exact check (:mod:`seaopt.evaluate`), per scenario
:meth:`Goal.rows`             the NLP (:mod:`seaopt.tuning.nlp`): smooth rows
:meth:`Goal.sampled`          the gridded guess (:mod:`seaopt.tuning.guess`), vectorised
:meth:`Goal.control`          the python-control cross-check (:mod:`seaopt.check`)
:meth:`Goal.exchange`         the exchange step (:mod:`seaopt.tuning.exchange`)
:meth:`Goal.validate`         the problem (:class:`seaopt.problem.TuningProblem`)
============================  ==================================================

The sense is stated once (:attr:`Goal.sense`); slack, back-off and normalisation
follow from it here and nowhere else.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar, Literal

import casadi as ca
import numpy as np

from ..errors import ValidationError

if TYPE_CHECKING:  # the contexts import the loop layer only; kept out of the runtime import graph
    from .batch import GuessBatch
    from .context import ExchangeContext, RowBuilder, Scenario
    from .control import ControlScenario
    from .view import GoalView

__all__ = ["Sense", "Scale", "Goal", "BACKOFF", "check_level"]

Sense = Literal["min", "max"]
Scale = Literal["ratio", "db", "offset"]

#: levels are tightened by this fraction inside the NLP so that the exact check, which is strict,
#: is not failed by the solver's own constraint tolerance (1e-8: the SQP's ``tol_pr``, IPOPT's
#: ``bound_relax_factor``)
BACKOFF = 1e-6


def check_level(key: str, value: Any, lo: float, hi: float, unit: str) -> float:
    """``value`` as a float in ``[lo, hi]``, else a one-line error naming ``requirements.key``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValidationError(f"`requirements.{key}` must be a finite number of {unit}, got {value!r}")
    if not lo <= value <= hi:
        raise ValidationError(f"`requirements.{key}` must be in [{lo:g}, {hi:g}] {unit}, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class Goal:
    """A requirement at a level; subclasses fill in the class attributes and hooks.

    Attributes
    ----------
    level : float
        The required level, in :attr:`unit`.
    soft : bool
        A soft goal is an objective, not a constraint: ``tune`` minimises the worst
        :meth:`normalised_value` of the soft goals subject to the hard ones (systune's form);
        the exact check reports it but does not require it.
    """

    level: float
    soft: bool = field(default=False, kw_only=True)

    #: problem-file key in ``[requirements]``
    key: ClassVar[str]
    #: unit of the level and the metric
    unit: ClassVar[str]
    #: ``"min"``: the metric must be >= the level; ``"max"``: <= the level
    sense: ClassVar[Sense]
    #: short human label for tables
    label: ClassVar[str]
    #: the exact definition, one line (the README's table of keys)
    definition: ClassVar[str]
    #: allowed range of the level
    bounds: ClassVar[tuple[float, float]]
    #: (rtol, atol) within which the python-control route must agree with the exact metric
    tolerance: ClassVar[tuple[float, float]]
    #: ``False`` for a goal that does not depend on the load (evaluated once, reported per scenario)
    per_scenario: ClassVar[bool] = True
    #: ``False`` for a goal a measured plant cannot show (poles, step responses, ``H_qly``): on a
    #: measured plant (:mod:`seaopt.loop.measured`) it is evaluated on the fitted model
    on_data: ClassVar[bool] = True
    #: problem-file keys in ``[requirements]`` that are options of this goal (e.g. ``disk_skew``)
    option_keys: ClassVar[tuple[str, ...]] = ()
    #: the level ``key = true`` stands for (``None``: the goal takes numbers only)
    true_level: ClassVar[float | None] = None
    #: ``False`` for a goal whose problem-file value is not a number (``[[requirements.bound]]``)
    numeric: ClassVar[bool] = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "level", check_level(self.key, self.level, *self.bounds, self.unit))

    @classmethod
    def make(cls, level: float, options: Mapping[str, Any]) -> Goal:
        """The goal at ``level`` with its :attr:`option_keys` taken from ``options`` (default: none)."""
        return cls(level)

    @classmethod
    def from_value(cls, value: Any, options: Mapping[str, Any]) -> Goal:
        """The goal of a problem-file value: a level, or ``true`` for :attr:`true_level`."""
        if value is True and cls.true_level is not None:
            value = cls.true_level
        return cls.make(value, options)

    def file_value(self) -> Any:
        """What :meth:`from_value` rebuilds this goal from (its level by default)."""
        return self.level

    # ------------------------------------------------------------------ sense, derived once
    def slack(self, value: float) -> float:
        """``value - level`` (min) or ``level - value`` (max): >= 0 when met; nan stays nan."""
        return value - self.level if self.sense == "min" else self.level - value

    def worst(self, values: tuple[float, ...]) -> float:
        """The worst of per-scenario values (nan if any is nan)."""
        if any(math.isnan(v) for v in values):
            return math.nan
        return min(values) if self.sense == "min" else max(values)

    def normalised(self, value: Any) -> Any:
        """Relative slack ``slack / max(|level|, 1e-12)`` (>= 0 when met), the guess's scale."""
        return self.slack(value) / max(abs(self.level), 1e-12)

    @property
    def scale(self) -> Scale:
        """How the level is compared (:meth:`normalised_value`).

        ``"db"`` for levels in dB, ``"offset"`` where a level may be 0 and the value change sign,
        ``"ratio"`` otherwise.
        """
        return "db" if self.unit == "dB" else "ratio"

    def normalised_value(self, value: Any) -> Any:
        """The value against the level, ``<= 1`` when met (systune's normalised goal value).

        ``"ratio"``: ``value / level`` (max) or ``level / value`` (min); ``"db"``: the same of
        the magnitudes, ``10^(+-(value - level) / 20)``; ``"offset"``: ``1 + value - level`` (max)
        or ``1 + level - value`` (min). Works on arrays.
        """
        v = np.asarray(value, dtype=float)
        sign = 1.0 if self.sense == "max" else -1.0
        with np.errstate(divide="ignore", invalid="ignore"):
            if self.scale == "db":
                out = 10.0 ** (sign * (v - self.level) / 20.0)
            elif self.scale == "offset":
                out = 1.0 + sign * (v - self.level)
            elif self.sense == "max":
                out = v / self.level if self.level > 0.0 else np.where(v <= 0.0, 0.0, np.inf)
            else:
                out = np.where(v > 0.0, self.level / v, np.inf)
        return float(out) if np.ndim(out) == 0 else out

    def relaxed(self, level: Any, t: Any) -> Any:
        """The level a soft goal's rows use when its normalised value may reach ``t`` (symbolic)."""
        sign = 1.0 if self.sense == "max" else -1.0
        if self.scale == "db":
            return level + sign * 20.0 * ca.log10(t)
        if self.scale == "offset":
            return level + sign * (t - 1.0)
        return level * t if self.sense == "max" else level / t

    def nlp_level(self) -> float:
        """The level the NLP states: tightened by :data:`BACKOFF` towards feasibility."""
        step = BACKOFF * max(abs(self.level), 1e-9)
        return self.level + step if self.sense == "min" else self.level - step

    def structure(self) -> tuple[Any, ...]:
        """What of this goal fixes the NLP's shape (its level is a parameter)."""
        return (self.key,)

    def options(self) -> dict[str, Any]:
        """Problem-file keys besides :attr:`key` that this goal was given (for output)."""
        return {}

    # ------------------------------------------------------------------ evaluators
    def validate(self, loads: tuple[Any, ...]) -> None:  # noqa: B027 - optional hook
        """Reject a problem where this goal can never hold (default: accept)."""

    def exact(self, s: Scenario) -> float:
        """Exact metric of one scenario, in :attr:`unit`."""
        raise NotImplementedError

    def control(self, c: ControlScenario) -> float:
        """The same metric through python-control (an independent route)."""
        raise NotImplementedError

    def agreement(self, c: ControlScenario) -> tuple[float, float]:
        """``(rtol, atol)`` within which :meth:`control` must agree with :meth:`exact` at ``c``.

        :attr:`tolerance`, unless the python-control route's accuracy at this design calls for
        more (a goal whose value is ill-conditioned there overrides this).
        """
        return self.tolerance

    def sampled(self, b: GuessBatch, load: Any) -> np.ndarray:
        """The metric of every design of a batch on a grid (vectorised; ranks designs only)."""
        raise NotImplementedError

    def rows(self, b: RowBuilder) -> None:
        """Add this goal's smooth rows (and variables, parameters, bounds) to the NLP."""
        raise NotImplementedError

    def exchange(self, x: ExchangeContext) -> None:  # noqa: B027 - optional hook
        """Move this goal's parametric samples onto what the exact check found between them."""

    def view(self, spec: Any, design: Any, loads: tuple[Any, ...]) -> tuple[GoalView, ...]:
        """The goal against its bound at every load, as figure data (default: no figure)."""
        return ()
