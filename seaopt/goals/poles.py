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

Figure: the pole map of every scenario (the exact route's poles) with the forbidden part of the
``s``-plane (:meth:`PoleGoal.region`) shaded, each pole red where its own damping or decay rate
is below the level.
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
from .batch import GuessBatch
from .context import RowBuilder, Scenario
from .control import ControlScenario
from .view import GoalView, Points, Region, load_label

__all__ = ["PoleGoal", "DampingMin", "DecayRateMin", "pole_window"]


def pole_window(poles: np.ndarray, edge: float) -> tuple[float, float, float, float]:
    """``(x_lo, x_hi, y_lo, y_hi)`` [1/s] showing every pole, the origin and the line ``Re s = edge``."""
    re = np.r_[poles.real, 0.0, edge]
    span = float(np.ptp(re)) or 1.0
    half = 1.1 * max(float(np.max(np.abs(poles.imag), initial=0.0)), 0.25 * span)
    pad = 0.1 * span
    return float(np.min(re)) - pad, float(np.max(re)) + pad, -half, half


@dataclass(frozen=True)
class PoleGoal(Goal):
    """A bound on every closed-loop pole of every scenario (subclasses state which)."""

    on_data: ClassVar[bool] = False  # the fitted model's poles / step / H_qly, never the data's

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

    def violating(self, poles: np.ndarray) -> np.ndarray:
        """Per pole: its own metric (:meth:`of_poles` of that pole alone) is below the level."""
        return np.array([not self.of_poles(p[None]) >= self.level for p in poles], dtype=bool)

    def edge(self) -> float:
        """``Re s`` [1/s] where the region's boundary meets the real axis (the pole map shows it)."""
        return 0.0

    def region(self, reach: float) -> Region:
        """The part of the ``s``-plane where a pole breaks the goal, cut off at ``reach`` [1/s]."""
        raise NotImplementedError

    def view(self, spec: Any, design: Any, loads: tuple[Any, ...]) -> tuple[GoalView, ...]:
        if spec.delay > 0.0:
            return ()  # infinitely many poles: the goal refuses the problem, there is nothing to draw
        sets = [(ld, minimal_poles(spec, design, ld)) for ld in loads]
        points = tuple(Points(load_label(ld), p.real, p.imag, self.violating(p)) for ld, p in sets)
        window = pole_window(np.concatenate([p for _, p in sets]), self.edge())
        unit = "" if self.unit == "-" else f" {self.unit}"
        title = f"{self.label} >= {self.level:g}{unit}: no closed-loop pole in the red region"
        return (GoalView(f"goal_{self.key}", title, "Re s [1/s]", "Im s [rad/s]", (), None, "min",
                         kind="poles", points=points, regions=(self.region(10.0 * max(map(abs, window))),),
                         verdict="points", window=window),)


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

    def region(self, reach: float) -> Region:
        # damping -cos(arg s) < zeta where |arg s| < 180 deg - acos(zeta): all but the left cone
        half = math.pi - math.acos(self.level)
        arc = reach * np.exp(1j * np.linspace(-half, half, 181))
        return Region(f"damping < {self.level:g}", np.r_[0.0, arc.real, 0.0], np.r_[0.0, arc.imag, 0.0])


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

    def edge(self) -> float:
        return -self.level

    def region(self, reach: float) -> Region:
        a = self.level
        return Region(f"decay rate < {a:g} 1/s (Re s > {-a:g})", np.array([-a, reach, reach, -a]),
                      np.array([-reach, -reach, reach, reach]))
