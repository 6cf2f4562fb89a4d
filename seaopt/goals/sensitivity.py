"""Sensitivity goals: the peaks of ``S``, ``T`` and ``H_nu``, and the disk margin.

Each is the supremum over a band of frequencies of ``|H(jw) + c|`` for one closed-loop map
``H`` and a real shift ``c`` (zero except for the disk margin). The band is all of
``[0, inf]`` except for the noise effort: a differentiating PD makes ``|H_nu|`` grow like
``K_d w``, and with a free load the DOB's integral action makes it grow like ``1 / w`` at the
origin, so its supremum over all frequencies is infinite for every such design.

- exact: the bracketing grid's maximum refined by a bounded search, with the band's edges
  (the DC limit for a band from 0, the limit at infinity for an unbounded one);
- NLP: ``|H(j w_k) + c|^2 <= bound`` on the problem's grid inside the band, at its finite
  edges (the exact symbolic DC limit for an edge at 0) and on movable samples per load;
- python-control: the same supremum on its own block-diagram systems (the disk margin
  through ``control.disk_margins``).

The disk margin with skew ``sigma`` is ``alpha = 1 / sup_w |S + (sigma - 1) / 2|``: the loop
tolerates every simultaneous gain and phase change in the disk of that size
(Seiler, Packard, Gahinet, "An introduction to disk margins", IEEE CSM 2020).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from ..errors import ValidationError
from ..loop.metrics import MetricGrid
from ..loop.refine import peak
from ..loop.responses import dc_value, response_function
from ..loop.sampled import db
from .base import Goal, Sense, check_level
from .batch import GuessBatch
from .context import ExchangeContext, RowBuilder, Scenario
from .control import DENSE, EPS_DC, ControlScenario, peak_of, refined_max
from .sampling import N_REFINE, moved
from .view import Curve, Disk, GoalView, load_label

__all__ = ["ShiftedPeakGoal", "SensitivityPeak", "ComplementaryPeak", "NoiseEffortPeak", "DiskMargin",
           "NOISE_BAND"]

#: default band of the noise effort [rad/s]: above 1e4 rad/s (1.6 kHz, about the Nyquist frequency
#: of a torque loop sampled at a few kHz) the sensor chain filters; below 1 rad/s sensor noise is
#: an offset that the DOB integrates (with a free load ``|H_nu| ~ 1 / w`` there)
NOISE_BAND = (1.0, 1e4)


@dataclass(frozen=True)
class ShiftedPeakGoal(Goal):
    """A goal on ``sup_{0 <= w <= band} |H(jw) + shift|`` (subclasses name the map and the value)."""

    sense: ClassVar[Sense] = "max"
    map_name: ClassVar[str]

    @property
    def shift(self) -> float:
        """The real offset ``c`` added to the map."""
        return 0.0

    @property
    def band(self) -> tuple[float, float]:
        """The frequencies ``[lo, hi]`` the supremum runs over [rad/s] (default ``[0, inf]``)."""
        return 0.0, math.inf

    # ---------------------------------------------------------------- the value and its bound
    def value_of(self, magnitude: float) -> float:
        """The goal's value from the supremum of ``|H + c|`` (default: in dB)."""
        return float(db(magnitude))

    def bound_of(self, level: Any) -> Any:
        """``|H + c|^2`` may not exceed this at the (symbolic) level (default: a level in dB)."""
        return 10.0 ** (level / 10.0)

    # ---------------------------------------------------------------- evaluators
    def supremum(self, h: Callable[[np.ndarray], np.ndarray], dc: float) -> tuple[float, float]:
        """Exact ``(sup |h + c|, where)`` over the band (``where = inf`` for the limit at infinity)."""
        lo, hi = self.band
        grid = in_band(MetricGrid().omega(), lo, hi)  # finite edges are grid points themselves
        return peak(self._shifted(h), grid, dc + self.shift if lo == 0.0 else 0.0, at_infinity=math.isinf(hi))

    def exact(self, s: Scenario) -> float:
        h = response_function(s.spec, self.map_name, s.design, s.load)
        return self.value_of(self.supremum(h, dc_value(s.spec, self.map_name, s.design, s.load))[0])

    def control(self, c: ControlScenario) -> float:
        from ..loop.systems import map_response_function

        h = map_response_function(c.spec, self.map_name, c.design, c.load, c.diagrams)
        fast = map_response_function(c.spec, self.map_name, c.design, c.load, c.diagrams, modal=True)
        near = h(np.array([EPS_DC, 2.0 * EPS_DC]))
        dc = float((4.0 * near[0].real - near[1].real) / 3.0)  # Richardson, as every DC value of this route
        if abs(near[0]) > 1.5 * abs(near[1]):  # |h| ~ 1 / w: a pole at the origin (H_nu, free load)
            dc = math.inf
        lo, hi = self.band
        return self.value_of(dense_supremum(self._shifted(h), dc + self.shift if lo == 0.0 else 0.0, lo, hi,
                                            locate=self._shifted(fast)))

    def sampled(self, b: GuessBatch, load: Any) -> np.ndarray:
        lo, hi = self.band
        inside = (b.omega >= lo) & (b.omega <= hi)
        values = np.abs(b.response(self.map_name, load)[:, inside] + self.shift)
        return np.asarray([self.value_of(m) for m in values.max(axis=1, initial=0.0)])

    def rows(self, b: RowBuilder) -> None:
        bound = self.bound_of(b.level(self))
        lo, hi = self.band
        fixed = in_band(b.grid, lo, hi)
        default = np.tile(np.geomspace(max(lo, b.grid[0]), min(hi, b.grid[-1]), N_REFINE), (b.n_scenarios, 1))
        refine = b.sample(f"{self.key}:omega", default, upper=hi)
        for i in range(b.n_scenarios):
            omega = ca.vertcat(ca.DM(fixed), refine[i, :].T)
            b.add(f"{self.key}[{i}]", self._mag2(b, omega, b.loads[i]) / bound - 1.0, -math.inf, 0.0)
            if lo == 0.0:  # the supremum includes w = 0, below the grid: the exact DC limit as its own row
                dc = b.dc(self.map_name, b.loads[i]) + self.shift
                b.add(f"{self.key}:dc[{i}]", dc * dc / bound - 1.0, -math.inf, 0.0)

    def exchange(self, x: ExchangeContext) -> None:
        if self.key not in x.violated:
            return
        refine = np.array(x.samples[f"{self.key}:omega"], dtype=float)
        for i, load in enumerate(x.loads):
            h = response_function(x.spec, self.map_name, x.design, load)
            _, where = self.supremum(h, dc_value(x.spec, self.map_name, x.design, load))
            lo, hi = self.band
            if lo < where < hi and 0.0 < where < math.inf:  # the edges, DC and infinity have their rows
                refine[i] = moved(refine[i], where, hi)
        x.move(f"{self.key}:omega", refine)

    def view(self, spec: Any, design: Any, loads: tuple[Any, ...]) -> tuple[GoalView, ...]:
        lo, hi = self.band
        w = in_band(np.geomspace(1e-1, 1e6, 1400), lo, hi)
        curves = tuple(Curve(load_label(ld), w, np.array([self.value_of(m) for m in np.abs(
            response_function(spec, self.map_name, design, ld)(w) + self.shift)])) for ld in loads)
        return (GoalView(f"goal_{self.key}", f"{self.label} (limit {self.level:g} {self.unit})",
                         "frequency [rad/s]", self.curve_label(), curves,
                         Curve("limit", w, np.full(w.size, self.level)), self.sense),)

    def curve_label(self) -> str:
        """The y-axis of the goal's figure."""
        return f"|{self.map_name}(jw)| [dB]"

    # ---------------------------------------------------------------- helpers
    def _shifted(self, h: Callable[[np.ndarray], np.ndarray]) -> Callable[[np.ndarray], np.ndarray]:
        c = self.shift
        return h if c == 0.0 else (lambda w: h(w) + c)

    def _mag2(self, b: RowBuilder, omega: Any, I_l: Any) -> ca.SX:
        w = ca.vec(omega).T
        re, im = b.map(self.map_name).map(w.numel())(w, b.Kp, b.Kd, b.wc, I_l, b.d_l)
        re = re + self.shift
        return re * re + im * im


def in_band(grid: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """The points of ``grid`` inside ``[lo, hi]``, with the finite positive edges added [rad/s]."""
    inside = grid[(grid > lo) & (grid < hi)]
    edges = [w for w in (lo, hi) if 0.0 < w < math.inf]
    return np.unique(np.concatenate([inside, edges]))


def dense_supremum(h: Callable[[np.ndarray], np.ndarray], dc: float, lo: float = 0.0,
                   hi: float = math.inf, locate: Callable[[np.ndarray], np.ndarray] | None = None) -> float:
    """``sup |h|`` over ``[lo, hi]`` on python-control's dense grid, refined between neighbours.

    ``dc`` counts as the value at the band's lower edge 0 (pass 0 for a band above DC);
    ``locate``: a fast approximation of ``h`` that picks the grid point (:func:`peak_of`).
    """
    return peak_of(h, dc, in_band(DENSE, lo, hi), locate)


@dataclass(frozen=True)
class SensitivityPeak(ShiftedPeakGoal):
    """Maximum peak of the sensitivity ``|S|`` (the inverse of the modulus margin) [dB]."""

    key: ClassVar[str] = "sensitivity_peak_max_db"
    unit: ClassVar[str] = "dB"
    label: ClassVar[str] = "peak of |S|"
    definition: ClassVar[str] = "sup_w |S(jw)|, S = 1/(1 + L): 1/M_s is the least distance of L to -1"
    bounds: ClassVar[tuple[float, float]] = (0.0, 200.0)  # |S| -> 1 as w -> inf: the peak is >= 0 dB
    tolerance: ClassVar[tuple[float, float]] = (0.0, 1e-6)
    map_name: ClassVar[str] = "S"


@dataclass(frozen=True)
class ComplementaryPeak(ShiftedPeakGoal):
    """Maximum peak of the complementary sensitivity ``|T|`` [dB]."""

    key: ClassVar[str] = "complementary_peak_max_db"
    unit: ClassVar[str] = "dB"
    label: ClassVar[str] = "peak of |T|"
    definition: ClassVar[str] = "sup_w |T(jw)|, T = L/(1 + L) (equal in modulus to H_ny)"
    bounds: ClassVar[tuple[float, float]] = (-200.0, 200.0)
    tolerance: ClassVar[tuple[float, float]] = (0.0, 1e-6)
    map_name: ClassVar[str] = "T"


@dataclass(frozen=True)
class NoiseEffortPeak(ShiftedPeakGoal):
    """Maximum peak of ``|H_nu|``, torque-sensor noise to motor command, over a band [dB]."""

    noise_band: tuple[float, float] = NOISE_BAND

    key: ClassVar[str] = "noise_effort_peak_max_db"
    unit: ClassVar[str] = "dB"
    label: ClassVar[str] = "peak of |H_nu|"
    definition: ClassVar[str] = ("sup |H_nu(jw)| over w in noise_effort_band [rad/s] (default [1, 1e4]), "
                                 "torque-sensor noise -> motor command")
    bounds: ClassVar[tuple[float, float]] = (-200.0, 200.0)
    tolerance: ClassVar[tuple[float, float]] = (0.0, 1e-6)
    map_name: ClassVar[str] = "H_nu"
    option_keys: ClassVar[tuple[str, ...]] = ("noise_effort_band",)

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "noise_band", check_band("noise_effort_band", self.noise_band))

    @classmethod
    def make(cls, level: float, options: Mapping[str, Any]) -> NoiseEffortPeak:
        return cls(level, options.get("noise_effort_band", NOISE_BAND))

    @property
    def band(self) -> tuple[float, float]:
        return self.noise_band

    def options(self) -> dict[str, Any]:
        return {"noise_effort_band": list(self.noise_band)}

    def structure(self) -> tuple[Any, ...]:
        return (self.key, self.noise_band)


def check_band(key: str, value: Any) -> tuple[float, float]:
    """``[lo, hi]`` [rad/s] with ``0 <= lo < hi <= 1e7``, else a one-line error naming the key."""
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ValidationError(f"`requirements.{key}` must be two frequencies [lo, hi] [rad/s], "
                              f"got {value!r}")
    lo = check_level(key, value[0], 0.0, 1e7, "rad/s")
    hi = check_level(key, value[1], 1e-2, 1e7, "rad/s")
    if not lo < hi:
        raise ValidationError(f"`requirements.{key}` must have lo < hi, got {value!r}")
    return lo, hi


@dataclass(frozen=True)
class DiskMargin(ShiftedPeakGoal):
    """Minimum disk margin ``alpha = 1 / sup_w |S + (sigma - 1) / 2|`` (skew ``sigma``)."""

    skew: float = 0.0

    key: ClassVar[str] = "disk_margin_min"
    unit: ClassVar[str] = "-"
    sense: ClassVar[Sense] = "min"
    label: ClassVar[str] = "disk margin"
    definition: ClassVar[str] = ("min_w 1/|S(jw) + (disk_skew - 1)/2|, skew disk_skew in [-1, 1] "
                                 "(0 unless given: the balanced disk)")
    bounds: ClassVar[tuple[float, float]] = (1e-3, 100.0)
    tolerance: ClassVar[tuple[float, float]] = (1e-6, 0.0)
    map_name: ClassVar[str] = "S"
    option_keys: ClassVar[tuple[str, ...]] = ("disk_skew",)

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "skew", check_level("disk_skew", self.skew, -1.0, 1.0, "(dimensionless)"))

    @classmethod
    def make(cls, level: float, options: Mapping[str, Any]) -> DiskMargin:
        return cls(level, options.get("disk_skew", 0.0))

    @property
    def shift(self) -> float:
        return 0.5 * (self.skew - 1.0)

    def value_of(self, magnitude: float) -> float:
        return 1.0 / magnitude if magnitude > 0.0 else math.inf

    def bound_of(self, level: Any) -> Any:
        return 1.0 / (level * level)

    def options(self) -> dict[str, Any]:
        return {"disk_skew": self.skew}

    def ceiling(self) -> float:
        """The largest disk margin any loop can have: ``2 / (1 + sigma)``, from ``S -> 1`` as ``w -> inf``."""
        return 2.0 / (1.0 + self.skew) if self.skew > -1.0 else math.inf

    def rows(self, b: RowBuilder) -> None:
        super().rows(b)

        def certificate(problem: Any) -> str | None:
            goal = problem.requirements.get(self.key)
            stated = goal.level  # the stated level (TuningNLP.solve's `stated`): a loop can reach it
            if stated <= goal.ceiling() * (1.0 + 1e-12):
                return None
            return (f"`requirements.{self.key}` = {stated:g} exceeds {goal.ceiling():g}, the disk "
                    f"margin of skew {goal.skew:g} that no loop exceeds (|S| -> 1 as w -> inf)")

        b.on_certificate(certificate)

    def structure(self) -> tuple[Any, ...]:
        return (self.key, self.skew)

    def curve_label(self) -> str:
        return "alpha(w) = 1/|S + (skew - 1)/2| [-]"

    def exclusion_disk(self) -> tuple[float, float]:
        """Centre (on the real axis) and radius of the region ``L(jw)`` must avoid at this level."""
        a, sigma = self.level, self.skew
        g_min = (1.0 - 0.5 * a * (1.0 - sigma)) / (1.0 + 0.5 * a * (1.0 + sigma))
        g_max = (1.0 + 0.5 * a * (1.0 - sigma)) / (1.0 - 0.5 * a * (1.0 + sigma))
        ends = (-1.0 / g_min if g_min != 0.0 else -1e9, -1.0 / g_max)
        return 0.5 * (ends[0] + ends[1]), 0.5 * abs(ends[0] - ends[1])

    def view(self, spec: Any, design: Any, loads: tuple[Any, ...]) -> tuple[GoalView, ...]:
        (alpha,) = super().view(spec, design, loads)
        w = np.geomspace(1e-1, 1e6, 2000)
        loops = [response_function(spec, "L", design, ld)(w) for ld in loads]
        curves = tuple(Curve(load_label(ld), h.real, h.imag) for ld, h in zip(loads, loops, strict=True))
        centre, radius = self.exclusion_disk()
        disk = Disk((centre, 0.0), radius, f"exclusion disk, skew {self.skew:g}")
        title = f"Nyquist curve and the disk of alpha = {self.level:g}"
        nyquist = GoalView(f"goal_{self.key}_nyquist", title, "Re L", "Im L", curves, None, "min",
                           kind="nyquist", disk=disk)
        return alpha, nyquist

    def control(self, c: ControlScenario) -> float:
        import control as ct

        from ..loop.systems import loop_gain_system

        loop = loop_gain_system(c.spec, c.design, c.load, c.diagrams)

        def alpha(w: np.ndarray) -> np.ndarray:
            return np.asarray(ct.disk_margins(loop, np.atleast_1d(w), skew=self.skew, returnall=True)[0],
                              dtype=float)

        # control.disk_margins evaluates point by point: a coarse grid, refined around its minimum
        worst = -refined_max(lambda w: -alpha(w), DENSE[::10])
        return float(min(worst, *alpha(np.array([EPS_DC, 1e7]))))
