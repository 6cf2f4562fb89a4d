"""Pole-placement goals: least damping ratio and least decay rate of the closed-loop poles.

Exact metric: the roots of the characteristic polynomial of every scenario
(:func:`seaopt.loop.poles.minimal_poles`), the free load's structural origin pole left out as
the stability check explains it (:func:`seaopt.loop.sampled.expected_origin_poles`; any other
pole at the origin counts, with damping and decay rate 0).

NLP form (:mod:`seaopt.loop.poles`): per scenario, every pivot of the Hermite matrix of the
time-scaled, monic ``p(s - a)`` (decay rate ``a``) or ``p(e^{-j theta} s)`` (damping ``zeta``,
``theta = asin(zeta)``) is at least :data:`~seaopt.loop.poles.HERMITE_MARGIN` > 0, where ``p``
is the characteristic polynomial symbolic in ``K_p, K_d, w_c`` and the load. By Hermite's
theorem these rows hold iff the requirement holds strictly at the backed-off level, so they
imply it; the level is a CasADi parameter (inside ``asin``, ``cos`` and ``sin`` for the
damping), so other levels re-solve without a rebuild.

A loop delay has no characteristic polynomial (infinitely many poles; their damping tends
to 0 along the root chains), so both goals refuse a problem with ``controller.loop_delay_s > 0``
with a one-line :class:`~seaopt.errors.ValidationError` from whichever hook meets it first (the
gridded guess, in ``tune``; the exact metric, in ``evaluate``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from ..errors import ValidationError
from ..loop.poles import (
    HERMITE_MARGIN,
    batch_poles,
    control_poles,
    damping_rows,
    decay_rows,
    least_damping,
    least_decay,
    minimal_poles,
    reduced_coefficients,
)
from ..loop.responses import LoopSpec
from .base import Goal, Sense
from .context import GuessBatch, RowBuilder, Scenario
from .control import ControlScenario

__all__ = ["PoleGoal", "DampingMin", "DecayRateMin"]


@dataclass(frozen=True)
class PoleGoal(Goal):
    """A bound on every closed-loop pole of every scenario (subclasses state which)."""

    sense: ClassVar[Sense] = "min"
    # both routes find simple roots to ~1e-11 relative (np.roots of chi against the eigenvalues of
    # the block diagram; measured worst 1e-11 over 300 random designs and loads)
    tolerance: ClassVar[tuple[float, float]] = (1e-8, 1e-9)

    def _no_delay(self, spec: LoopSpec) -> None:
        if spec.delay > 0.0:
            raise ValidationError(
                f"`requirements.{self.key}` needs `controller.loop_delay_s` = 0 (a loop delay has no "
                f"characteristic polynomial: infinitely many poles), got {spec.delay!r} s")

    def of_poles(self, poles: np.ndarray) -> float:
        """The metric of a set of poles."""
        raise NotImplementedError

    def exact(self, s: Scenario) -> float:
        self._no_delay(s.spec)
        return self.of_poles(minimal_poles(s.spec, s.design, s.load))

    def control(self, c: ControlScenario) -> float:
        self._no_delay(c.spec)  # eigenvalues of the block diagram (seaopt.loop.systems.closed_loop_poles)
        return self.of_poles(control_poles(c.spec, c.load, np.linalg.eigvals(c.closed_loop().A)))

    def sampled(self, b: GuessBatch, load: Any) -> np.ndarray:
        self._no_delay(b.spec)
        poles = batch_poles(b.spec, b.Kp, b.Kd, b.wc, load)
        return np.array([self.of_poles(p[~np.isnan(p)]) for p in poles])

    def conditions(self, p: list[Any], level: ca.SX) -> list[Any]:
        """Rows that are all positive iff the requirement holds strictly at ``level``."""
        raise NotImplementedError

    def rows(self, b: RowBuilder) -> None:
        self._no_delay(b.spec)
        level = b.level(self)
        for i in range(b.n_scenarios):
            p, at_origin = reduced_coefficients(b.spec, b.Kp, b.Kd, b.wc, b.loads[i], b.d_l)
            b.add(f"{self.key}[{i}]", ca.vertcat(*self.conditions(p, level)), HERMITE_MARGIN, math.inf)
            if at_origin:  # a pole at s = 0 in every design: damping and decay rate 0 >= level
                b.add(f"{self.key}:origin[{i}]", -level, 0.0, math.inf)


@dataclass(frozen=True)
class DampingMin(PoleGoal):
    """Minimum damping ratio of every closed-loop pole [-]."""

    key: ClassVar[str] = "damping_min"
    unit: ClassVar[str] = "-"
    label: ClassVar[str] = "least pole damping"
    definition: ClassVar[str] = ("min over closed-loop poles p (roots of the characteristic polynomial, "
                                 "the free load's structural pole at s = 0 left out) of -Re p / |p|")
    # 1 itself (every pole real) is a closed condition with no Hurwitz interior
    bounds: ClassVar[tuple[float, float]] = (0.0, 0.9999)

    def of_poles(self, poles: np.ndarray) -> float:
        return least_damping(poles)

    def conditions(self, p: list[Any], level: ca.SX) -> list[Any]:
        theta = ca.asin(level)
        return damping_rows(p, lambda k: ca.cos(k * theta), lambda k: ca.sin(k * theta))


@dataclass(frozen=True)
class DecayRateMin(PoleGoal):
    """Minimum decay rate of every closed-loop pole [1/s]: ``Re p <= -rate``."""

    key: ClassVar[str] = "decay_rate_min"
    unit: ClassVar[str] = "1/s"
    label: ClassVar[str] = "least pole decay rate"
    definition: ClassVar[str] = ("min over closed-loop poles p (roots of the characteristic polynomial, "
                                 "the free load's structural pole at s = 0 left out) of -Re p")
    bounds: ClassVar[tuple[float, float]] = (0.0, 1e6)

    def of_poles(self, poles: np.ndarray) -> float:
        return least_decay(poles)

    def conditions(self, p: list[Any], level: ca.SX) -> list[Any]:
        return decay_rows(p, level)
