"""Step-response goals of the reference step ``r -> y`` and of the input-disturbance step ``d -> y``.

The IAE lives in :mod:`seaopt.goals.step_iae`, the shared pieces in :mod:`seaopt.goals.step_base`.

Exact metrics: :mod:`seaopt.loop.step` (the loop's polynomials realised, exactly discretised,
extrema and crossings root-found). Cross-check: :mod:`seaopt.goals.step_control` (python-control's
simulation of the block diagram). Guess: :func:`seaopt.loop.batch_responses.batch_step` (poles and residues
on a log time grid). With a loop delay the step goals are not defined (exact metric nan; the NLP
refuses them).

NLP form, on :class:`seaopt.loop.step_cx.StepChain` (samples ``t_k`` of a doubling grid from
``1 / (8 omega_max)`` to past ``8 / omega_min`` of the problem's grid, and parametric times), at
every load, with ``e = y / y_f - 1``; every bound is moved inwards by :data:`seaopt.goals.step_base.RELAX`
(the overshoot's by at most half its level, so that no overshoot at all can be met):

- overshoot: ``e(t_k) <= OS / 100`` at every sample and at the peak itself. Per load a peak time
  ``t_p`` is a decision variable (a *follower*) held on an extremum of the current design's ``y`` by
  ``|y'(t_p) t_p / y_f| <= STATIONARY`` (the local reduction of semi-infinite programming), started
  on the start design's highest lively maximum (:func:`~seaopt.goals.step_base.lively_maximum`);
  the peak row then follows the peak while IPOPT moves the design. Where the exact check finds a
  higher peak elsewhere, the exchange step restarts ``t_p`` there (through the sample ``{key}:t``
  it follows). Any ``t_p`` gives a valid row, since a sample of ``y`` never exceeds its maximum;
- rise time: the crossing times as variables, ``y(t_10) = 0.1 y_f`` and ``y(t_90) = 0.9 y_f`` at those
  (decision-variable) times, ``y`` below each level on a band of ratios of its crossing time (so both
  are first crossings) and ``t_90 - t_10 <= level``;
- settling time ``T_s``: ``(e(t_k) / 0.02)^2 <= 1`` at the samples ``t_k >= T_s`` (the rows before
  it are freed at every solve, so ``T_s`` stays a parameter), at ``T_s``, and at a follower
  ``t_e >= T_s`` held on an extremum of ``e`` as the peak time is (started on the start design's
  worst lively excursion after ``T_s``, restarted by the exchange on the worst exact one; with
  ``T_s`` past the grid's last time the row ``t_e >= T_s`` is freed and ``t_e`` parks on the tail);
- IAE: per load five followers ``z_1 < ... < z_5`` held on the first zeros of ``y - y_f``
  (``|y(z) - y_f| / |y'(z) z| <= STATIONARY``, the scale a sample) and the row
  ``sum_j s_j (q(z_{j+1}) - q(z_j)) <= level`` from ``z_0 = 0`` to ``z_6 = inf`` (``q_inf``), with
  ``q = int (y - y_f)`` (exact) and ``s_j`` the sign after ``t = 0`` flipped at each zero (the last,
  for the lobes after the last follower taken as one, the sign of their sum: a sample). For any
  ``z`` and signs a lower bound of the IAE, exact once the followers sit on the zeros and the later
  lobes are negligible; its gradient there is the IAE's (``y - y_f = 0`` at the followers). A
  follower with no zero to follow (its lobe below :data:`~seaopt.goals.step_iae.SMALL` of the IAE)
  is *parked* on the horizon by the sample ``{key}:on``. The start design's zeros, scales and signs
  start the first solve (:meth:`~seaopt.goals.context.RowBuilder.sample`'s ``start``), and the
  exchange step resets them from the exact response;
- disturbance peak ``P``: ``(y(t_k) / P)^2 <= 1`` at every sample and at a peak time held on an
  extremum of ``y`` (``|y'(t_p) t_p / P| <= STATIONARY``), as for the overshoot;
- disturbance recovery: as the settling time with ``(y / 0.02)^2 <= 1``.

The samples cannot see between themselves; the exact check decides, and the exchange step moves
the movable samples and restarts the followers on what it found (no rebuild). A follower is a
semi-infinite programming device with one weakness: an extremum can vanish while the design moves
(it merges with its neighbour), and a follower then left on a slope makes IPOPT report local
infeasibility; the tuner restarts from its other grid points as for any failed solve.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from ..loop.model import Load
from ..loop.step import StepResponse
from ..loop.step_cx import StepChain
from .base import Goal
from .batch import GuessBatch
from .context import ExchangeContext, RowBuilder, StartContext
from .control import ControlScenario
from .step_base import (
    BAND,
    RELAX,
    STATIONARY,
    StepGoal,
    chains,
    first_crossings,
    last_exit,
    lively_maximum,
)
from .step_control import Y_ERROR, ControlStep
from .step_iae import IAE

__all__ = ["Overshoot", "RiseTime", "SettlingTime", "IAE", "DisturbancePeak", "DisturbanceRecovery",
           "STEP_GOALS"]



# ---------------------------------------------------------------------------------- peaks
@dataclass(frozen=True)
class _PeakGoal(StepGoal):
    """Peak goals: rows on every sample and at a peak time held on a maximum (see the module docstring)."""

    def excess(self, y: Any, chain: StepChain, level: Any) -> Any:
        """Rows ``<= 0`` where the goal holds at the samples ``y``."""
        raise NotImplementedError

    def peak(self, r: StepResponse | ControlStep) -> tuple[float, float]:
        """``(metric, the time it is attained at [s])`` of a stable response."""
        raise NotImplementedError

    def metric(self, r: StepResponse | ControlStep) -> float:
        return self.peak(r)[0] if r.stable else math.nan

    def slope_scale(self, chain: StepChain, level: Any) -> Any:
        """What ``y' t`` is divided by in the stationarity row (the size of ``y`` at the peak)."""
        raise NotImplementedError

    def shift(self, level: Any) -> Any:
        """How far inside its bound every row is moved: :data:`~seaopt.goals.step_base.RELAX`."""
        return RELAX

    def rows(self, b: RowBuilder) -> None:
        level = b.level(self)
        times = chains(b, self.map_name)[0].grid.times
        middle = math.sqrt(float(times[0]) * float(times[-1]))  # until the exchange first restarts them
        log_t = self.follower(b, lambda r, s: self.peak_start(r), middle)
        shift = self.shift(level)
        for i, ch in enumerate(chains(b, self.map_name)):
            b.add(f"{self.key}[{i}]", self.excess(ch.y, ch, level) + shift, -math.inf, 0.0)
            t = ca.exp(log_t[i])
            y, slope = ch.slope(t)
            stationary = slope * t / self.slope_scale(ch, level)
            b.add(f"{self.key}:stationary[{i}]", stationary, -STATIONARY, STATIONARY)
            b.add(f"{self.key}:peak[{i}]", self.excess(y, ch, level) + shift, -math.inf, 0.0)

    def peak_start(self, r: StepResponse) -> float:
        """Where a peak time starts [s]: :func:`~seaopt.goals.step_base.lively_maximum` of :meth:`view_curve`.

        The first peak of a design still far below ``y_f`` is the one that grows, not a later ripple
        of its tail.
        """
        return lively_maximum(r.t, self.view_curve(r))

    def exchange(self, x: ExchangeContext) -> None:
        self.restart_followers(x, lambda r: self.peak(r)[1])


@dataclass(frozen=True)
class Overshoot(_PeakGoal):
    """Maximum overshoot of the reference step [%]."""

    key: ClassVar[str] = "overshoot_max_pct"
    unit: ClassVar[str] = "%"
    label: ClassVar[str] = "step overshoot"
    definition: ClassVar[str] = ("100 (max_t y(t) - y_f) / y_f for a unit step of r (0 if y never exceeds "
                                 "y_f), y_f = H_ry(0)")
    bounds: ClassVar[tuple[float, float]] = (0.0, 1000.0)
    tolerance: ClassVar[tuple[float, float]] = (1e-6, 1e-5)

    def peak(self, r: StepResponse | ControlStep) -> tuple[float, float]:
        top, at = r.peak()
        return (100.0 * max(0.0, top / r.final - 1.0) if r.final > 0.0 else math.nan), at

    def sampled(self, b: GuessBatch, load: Any) -> np.ndarray:
        y, final = self.batch(b, load)
        with np.errstate(all="ignore"):
            return np.where(final > 0.0, 100.0 * np.maximum(np.max(y, axis=1) / final - 1.0, 0.0), np.nan)

    def excess(self, y: Any, chain: StepChain, level: Any) -> Any:
        return y / chain.final - 1.0 - level / 100.0

    def slope_scale(self, chain: StepChain, level: Any) -> Any:
        return chain.final

    def shift(self, level: Any) -> Any:
        # RELAX, or half the level when that is smaller: a level of 0 (no overshoot at all) is met by
        # a response that settles from below, whose tail rows sit at e -> 0-, never at -RELAX
        return ca.fmin(RELAX, level / 200.0)

    def envelope(self, t: np.ndarray) -> np.ndarray | None:
        return np.full(t.size, 1.0 + self.level / 100.0)


@dataclass(frozen=True)
class DisturbancePeak(_PeakGoal):
    """Maximum torque excursion after a unit input-disturbance step [N m per N m]."""

    key: ClassVar[str] = "disturbance_peak_max"
    unit: ClassVar[str] = "N m/N m"
    label: ClassVar[str] = "disturbance step peak"
    definition: ClassVar[str] = "max_t |y(t)| for a unit step of the input disturbance d (H_dy)"
    bounds: ClassVar[tuple[float, float]] = (0.0, 100.0)
    tolerance: ClassVar[tuple[float, float]] = (1e-6, 1e-9)
    map_name: ClassVar[str] = "H_dy"

    def envelope(self, t: np.ndarray) -> np.ndarray | None:
        return np.full(t.size, self.level)

    def peak(self, r: StepResponse | ControlStep) -> tuple[float, float]:
        return r.peak_abs()

    def sampled(self, b: GuessBatch, load: Any) -> np.ndarray:
        return np.max(np.abs(self.batch(b, load)[0]), axis=1)

    def excess(self, y: Any, chain: StepChain, level: Any) -> Any:
        return (y / (level + 1e-12)) ** 2 - 1.0  # one row per sample; IPOPT's 1e-8 is relative here

    def slope_scale(self, chain: StepChain, level: Any) -> Any:
        return level + 1e-12


# ---------------------------------------------------------------------------------- settling
@dataclass(frozen=True)
class _BandGoal(StepGoal):
    """Last exit from a band: rows on the samples after the level, at the level and at its worst excursion."""

    def offset(self, y: Any, chain: StepChain) -> Any:
        """``e`` whose band is ``|e| <= BAND``."""
        raise NotImplementedError

    def centre_band(self, r: StepResponse | ControlStep) -> tuple[float, float]:
        """Centre and half-width of the band in ``y``."""
        raise NotImplementedError

    def metric(self, r: StepResponse | ControlStep) -> float:
        if not r.stable:
            return math.nan
        centre, band = self.centre_band(r)
        return r.last_outside(centre, band) if band > 0.0 else math.nan

    def rows(self, b: RowBuilder) -> None:
        level = b.level(self)
        log_t = self.follower(b, lambda r, s: self.excursion_start(r, s.levels.get(self.key, self.level)))
        times = chains(b, self.map_name)[0].grid.times
        freed, order = [], []
        for i, ch in enumerate(chains(b, self.map_name)):
            e = self.offset(ch.y, ch)
            freed.append(b.add(f"{self.key}[{i}]", 1.0 - (e / BAND) ** 2, RELAX, math.inf))
            t = ca.exp(log_t[i])
            y, slope = ch.slope(t)
            at = ca.vertcat(self.offset(ch.at(level)[0], ch), self.offset(y, ch))
            b.add(f"{self.key}:after[{i}]", 1.0 - (at / BAND) ** 2, RELAX, math.inf)
            e_slope = self.offset(slope, ch) - self.offset(0.0, ch)  # the offset is affine in y
            b.add(f"{self.key}:stationary[{i}]", e_slope * t / BAND, -STATIONARY, STATIONARY)
            order.append(b.add(f"{self.key}:order[{i}]", log_t[i] - ca.log(ca.fmax(level, float(times[0]))),
                               0.0, math.inf))

        def before_level(problem: Any, lbg: np.ndarray) -> None:
            level = problem.requirements.get(self.key).level
            free = np.where(times >= level, RELAX, -math.inf)
            for index in freed:
                lbg[index] = free
            for index in order:  # t_e >= T_s, unless T_s is past the grid's last time, t_e's bound
                lbg[index] = 0.0 if level < times[-1] else -math.inf

        b.on_rows(before_level)

    def agreement(self, c: ControlScenario) -> tuple[float, float]:
        """The tolerance, widened where the last exit is ill-conditioned.

        A time found as a crossing moves by the route's error in ``y`` over the slope there:
        :data:`~seaopt.goals.step_control.Y_ERROR` of the largest excursion ``max |y - centre|``
        over ``|y'(T_s)|``. That is below ``rtol T_s`` for an ordinary response, but not for one
        that crosses the band on a slow tail after a swing of many band widths (e.g. ``K_p = K_d =
        0``, ``w_c = 1e-3``: ``T_s = 2766 s``, the two routes 3.3 ms apart).
        """
        rtol, atol = self.tolerance
        cs = self.control_step(c)
        end = math.nan if cs is None else self.metric(cs)  # the last exit :meth:`control` compares
        if cs is None or not (math.isfinite(end) and end > 0.0):
            return rtol, atol
        slope = abs(float(np.interp(end, cs.t, cs.dy)))
        size = float(np.max(np.abs(cs.y - self.centre_band(cs)[0])))
        return rtol, max(atol, Y_ERROR * size / slope) if slope > 0.0 else math.inf

    def excursion(self, r: StepResponse) -> np.ndarray:
        """``|y - centre| / band`` at the knots: what the goal bounds by 1 after its level."""
        centre, band = self.centre_band(r)
        return np.abs(r.y - centre) / band

    def excursion_start(self, r: StepResponse, level: float) -> float:
        """Where an excursion time starts [s]: the worst lively excursion after ``level`` [s].

        Never before ``level``: without such an excursion, the later of the horizon and ``level``.
        """
        if not self.centre_band(r)[1] > 0.0:
            return math.nan
        return max(lively_maximum(r.t, self.excursion(r), level), level)

    def exchange(self, x: ExchangeContext) -> None:
        def worst(r: StepResponse) -> float | None:
            after = np.flatnonzero(r.t >= self.level)
            return float(r.t[after[int(np.argmax(self.excursion(r)[after]))]]) if after.size else None

        self.restart_followers(x, worst)


@dataclass(frozen=True)
class SettlingTime(_BandGoal):
    """Maximum 2 % settling time of the reference step [s]."""

    key: ClassVar[str] = "settling_time_max_s"
    unit: ClassVar[str] = "s"
    label: ClassVar[str] = "step settling time (2 %)"
    definition: ClassVar[str] = "last t with |y(t) - y_f| >= 0.02 y_f for a unit step of r, y_f = H_ry(0)"
    bounds: ClassVar[tuple[float, float]] = (0.0, 1e3)
    tolerance: ClassVar[tuple[float, float]] = (1e-6, 1e-9)

    def centre_band(self, r: StepResponse | ControlStep) -> tuple[float, float]:
        return r.final, BAND * r.final

    def envelope(self, t: np.ndarray) -> np.ndarray | None:
        # |y / y_f - 1| <= 2 % after the level (both sides of the band at once), unbounded before
        # (shown as 1)
        return np.where(t >= self.level, BAND, 1.0)

    def view_curve(self, r: StepResponse) -> np.ndarray:
        return np.abs(r.y / r.final - 1.0)

    def view_label(self) -> str:
        return "|y / y_f - 1|"

    def offset(self, y: Any, chain: StepChain) -> Any:
        return y / chain.final - 1.0

    def sampled(self, b: GuessBatch, load: Any) -> np.ndarray:
        y, final = self.batch(b, load)
        with np.errstate(all="ignore"):
            return last_exit(np.abs(y / final[:, None] - 1.0) >= BAND)


@dataclass(frozen=True)
class DisturbanceRecovery(_BandGoal):
    """Maximum recovery time from a unit input-disturbance step [s]."""

    key: ClassVar[str] = "disturbance_recovery_max_s"
    unit: ClassVar[str] = "s"
    label: ClassVar[str] = "disturbance step recovery"
    definition: ClassVar[str] = ("last t with |y(t)| >= 0.02 N m for a unit step (1 N m) of the input "
                                 "disturbance d (H_dy); 0 if never, inf if |H_dy(0)| >= 0.02")
    bounds: ClassVar[tuple[float, float]] = (0.0, 1e3)
    tolerance: ClassVar[tuple[float, float]] = (1e-6, 1e-9)
    map_name: ClassVar[str] = "H_dy"

    def centre_band(self, r: StepResponse | ControlStep) -> tuple[float, float]:
        return 0.0, BAND

    def envelope(self, t: np.ndarray) -> np.ndarray | None:
        return np.where(t >= self.level, BAND, 1.0)

    def offset(self, y: Any, chain: StepChain) -> Any:
        return y

    def sampled(self, b: GuessBatch, load: Any) -> np.ndarray:
        return last_exit(np.abs(self.batch(b, load)[0]) >= BAND)


@dataclass(frozen=True)
class RiseTime(StepGoal):
    """Maximum 10-90 % rise time of the reference step [s]."""

    key: ClassVar[str] = "rise_time_max_s"
    unit: ClassVar[str] = "s"
    label: ClassVar[str] = "step rise time (10-90 %)"
    definition: ClassVar[str] = ("t_90 - t_10, t_p the first t with y(t) = p y_f for a unit step of r, "
                                 "y_f = H_ry(0)")
    bounds: ClassVar[tuple[float, float]] = (0.0, 1e3)
    tolerance: ClassVar[tuple[float, float]] = (1e-6, 1e-9)
    #: ratios of each crossing time where ``y`` must still be below the crossing's level (a first crossing)
    band: ClassVar[tuple[float, ...]] = (0.2, 0.5, 0.8, 0.95)

    def metric(self, r: StepResponse | ControlStep) -> float:
        if not r.stable or not r.final > 0.0:
            return math.nan
        return r.first_crossing(0.9 * r.final) - r.first_crossing(0.1 * r.final)

    def sampled(self, b: GuessBatch, load: Any) -> np.ndarray:
        y, final = self.batch(b, load)
        return first_crossings(y, 0.9 * final) - first_crossings(y, 0.1 * final)

    def rows(self, b: RowBuilder) -> None:
        level, spec = b.level(self), b.spec
        for i, ch in enumerate(chains(b, "H_ry")):
            def start(s: StartContext, i: int = i) -> np.ndarray:
                m = s.scenarios[i]
                r = self.response(spec, s.design, Load(I_l=m.I_l, d_l=m.d_l))
                t = [r.first_crossing(p * r.final) for p in (0.1, 0.9)] if r.stable else [math.nan] * 2
                return np.log([v if math.isfinite(v) and v > 0.0 else 1e-3 for v in t])

            times = ch.grid.times
            lt = b.variable(f"{self.key}:log_t[{i}]", 2, math.log(times[0]), math.log(times[-1]), start)
            t10, t90 = ca.exp(lt[0]), ca.exp(lt[1])

            def rel(t: Any, p: float, ch: StepChain = ch) -> Any:
                return ch.at(t)[0] / ch.final - p

            b.add(f"{self.key}:cross[{i}]", ca.vertcat(rel(t10, 0.1), rel(t90, 0.9)), 0.0, 0.0)
            first = [rel(t10 * c, 0.1) for c in self.band] + [rel(t90 * c, 0.9) for c in self.band]
            b.add(f"{self.key}:first[{i}]", ca.vertcat(*first), -math.inf, -RELAX)
            b.add(f"{self.key}[{i}]", (t90 - t10) / level - 1.0, -math.inf, -RELAX)


#: the step goals, in the order of tables and output (in :data:`seaopt.goals.requirements.REGISTRY`)
STEP_GOALS: tuple[type[Goal], ...] = (Overshoot, RiseTime, SettlingTime, IAE, DisturbancePeak,
                                      DisturbanceRecovery)
