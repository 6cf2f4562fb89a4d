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
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Literal

import numpy as np

from ..errors import ValidationError

if TYPE_CHECKING:  # the contexts import the loop layer only; kept out of the runtime import graph
    from .context import ExchangeContext, GuessBatch, RowBuilder, Scenario
    from .control import ControlScenario

__all__ = ["Sense", "Goal", "BACKOFF", "check_level"]

Sense = Literal["min", "max"]

#: levels are tightened by this fraction inside the NLP so that the exact check, which is strict,
#: is not failed by IPOPT's own constraint tolerance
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
    """

    level: float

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

    def __post_init__(self) -> None:
        object.__setattr__(self, "level", check_level(self.key, self.level, *self.bounds, self.unit))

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

    def sampled(self, b: GuessBatch, load: Any) -> np.ndarray:
        """The metric of every design of a batch on a grid (vectorised; ranks designs only)."""
        raise NotImplementedError

    def rows(self, b: RowBuilder) -> None:
        """Add this goal's smooth rows (and variables, parameters, bounds) to the NLP."""
        raise NotImplementedError

    def exchange(self, x: ExchangeContext) -> None:  # noqa: B027 - optional hook
        """Move this goal's parametric samples onto what the exact check found between them."""
