"""Step-response goals of the reference step ``r -> y`` and of the input-disturbance step ``d -> y``.

The IAE lives in :mod:`seaopt.goals.step_iae`, the shared pieces in :mod:`seaopt.goals.step_base`.

Exact metrics: :mod:`seaopt.loop.step` (the loop's polynomials realised, exactly discretised,
extrema and crossings root-found). Cross-check: :mod:`seaopt.goals.step_control` (python-control's
simulation of the block diagram). Guess: :func:`seaopt.loop.step.batch_step` (poles and residues
on a log time grid). With a loop delay the step goals are not defined (exact metric nan; the NLP
refuses them).

NLP form, on :class:`seaopt.loop.step_cx.StepChain` (samples ``t_k`` of a doubling grid from
``1 / (8 omega_max)`` to past ``8 / omega_min`` of the problem's grid, and parametric times), at
every load, with ``e = y / y_f - 1``; every bound is moved inwards by :data:`seaopt.goals.step_base.RELAX`:

- overshoot: ``e(t_k) <= OS / 100`` at every sample and at one sample that follows the peak: from a
  movable base time per load (the exchange step puts it on the exact peak),
  :data:`UPHILL_STEPS` safeguarded Newton steps on the excess (:meth:`_PeakGoal.uphill`) move it
  to the nearest maximum of the current design, so the row holds the peak itself while the design
  moves;
- rise time: the crossing times as variables, ``y(t_10) = 0.1 y_f`` and ``y(t_90) = 0.9 y_f`` at those
  (decision-variable) times, ``y`` below each level on a band of ratios of its crossing time (so both
  are first crossings) and ``t_90 - t_10 <= level``;
- settling time ``T_s``: ``(e(t_k) / 0.02)^2 <= 1`` at the samples ``t_k >= T_s`` (the rows before
  it are freed at every solve, so ``T_s`` stays a parameter), at ``T_s`` and at three movable ratios
  ``>= 1`` of it (put on the worst exact excursion after ``T_s``);
- IAE: ``sum_k sigma_k (q(t_k) - q(t_{k-1})) <= level`` with ``q = int (y - 1)`` (exact) and signs
  ``sigma_k`` (parameters), plus split samples at parametric times ``z`` inside an interval, whose
  term becomes ``sigma_l (q(z) - q(t_{k-1})) + sigma_r (q(t_k) - q(z))``. For any signs a lower
  bound of the IAE, and exact once the signs are those of ``y - 1`` and the splits sit on its zeros;
  the exchange step sets them from the exact response (the splits on the zeros whose intervals lose
  most), and the bound's gradient there is the IAE's (``y - 1 = 0`` at the splits);
- disturbance peak ``P``: ``(y(t_k) / P)^2 <= 1`` at every sample and at one following the peak of
  ``|y|``, as for the overshoot;
- disturbance recovery: as the settling time with ``(y / 0.02)^2 <= 1``.

The samples cannot see between themselves; the exact check decides, and the exchange step moves
the movable samples onto what it found (no rebuild).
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
from .sampling import moved
from .step_base import BAND, N_MOVABLE, RELAX, StepGoal, chains, first_crossings, last_exit
from .step_control import ControlStep
from .step_iae import IAE

#: the most one uphill step of a peak goal's sample moves it: this fraction of its time
UPHILL_REACH = 0.25
#: uphill steps from the movable base to the sample that follows the peak: from 3 % away (an
#: exchange's base, where the design moved little) three leave it within 1e-9 of the peak, from
#: 5 % within 3e-8 (tests/test_step.py); farther off, the exchange moves the base again
UPHILL_STEPS = 3

__all__ = ["UPHILL_REACH", "UPHILL_STEPS", "Overshoot", "RiseTime", "SettlingTime", "IAE", "DisturbancePeak",
           "DisturbanceRecovery", "STEP_GOALS"]


# ---------------------------------------------------------------------------------- peaks
@dataclass(frozen=True)
class _PeakGoal(StepGoal):
    """Peak goals: rows on every sample and on movable samples the exchange puts on the exact peak."""

    def excess(self, y: Any, chain: StepChain, level: Any) -> Any:
        """Rows ``<= 0`` where the goal holds at the samples ``y``."""
        raise NotImplementedError

    def peak(self, r: StepResponse | ControlStep) -> tuple[float, float]:
        """``(metric, the time it is attained at [s])`` of a stable response."""
        raise NotImplementedError

    def metric(self, r: StepResponse | ControlStep) -> float:
        return self.peak(r)[0] if r.stable else math.nan

    def rows(self, b: RowBuilder) -> None:
        level = b.level(self)
        grid = chains(b, self.map_name)[0].grid
        middle = math.sqrt(grid.times[0] * grid.times[-1])  # until the exchange puts it on the peak
        base = b.sample(f"{self.key}:t", np.full((b.n_scenarios, 1), middle))
        for i, ch in enumerate(chains(b, self.map_name)):
            b.add(f"{self.key}[{i}]", self.excess(ch.y, ch, level), -math.inf, -RELAX)
            t = base[i, 0]
            for _ in range(UPHILL_STEPS):
                t = self.uphill(ch, t, level)
            b.add(f"{self.key}:peak[{i}]", self.excess(ch.at(t)[0], ch, level), -math.inf, -RELAX)

    def uphill(self, ch: StepChain, t0: Any, level: Any) -> Any:
        """One safeguarded Newton step from ``t0`` [s] towards the nearest maximum of the excess.

        With ``g(t)`` the excess at ``t`` (from the state at ``t0``: ``y' = (M xi)_0``,
        ``y'' = (M^2 xi)_0``), the step ``g' / sqrt(g''^2 + (g' / t0)^2)`` is Newton's
        ``-g' / g''`` at a maximum (``g'' < 0``, ``g'`` small), moves uphill elsewhere, is smooth in
        the design and never exceeds ``t0``; ``tanh`` keeps it within :data:`UPHILL_REACH` of ``t0``.
        Every sample of ``y`` is a valid row of a peak goal, wherever it lands.
        """
        y, d1, d2 = ch.derivatives(t0)
        tau = ca.SX.sym("tau")
        g = self.excess(y + d1 * tau + 0.5 * d2 * tau * tau, ch, level)
        g1 = ca.substitute(ca.jacobian(g, tau), tau, 0.0)
        g2 = ca.substitute(ca.hessian(g, tau)[0], tau, 0.0)
        step = g1 / ca.sqrt(g2 * g2 + (g1 / t0) ** 2 + (1e-12 / (t0 * t0)) ** 2)
        reach = UPHILL_REACH * t0
        return t0 + reach * ca.tanh(step / reach)

    def exchange(self, x: ExchangeContext) -> None:
        if self.key not in x.violated:
            return
        t = np.array(x.samples[f"{self.key}:t"], dtype=float)
        for i, load in enumerate(x.loads):
            r = self.response(x.spec, x.design, load)
            if self.metric(r) > self.level:
                t[i] = self.peak(r)[1]
        x.move(f"{self.key}:t", t)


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


# ---------------------------------------------------------------------------------- settling
@dataclass(frozen=True)
class _BandGoal(StepGoal):
    """Last exit from a band: rows on the samples after the level, at the level and at movable ratios."""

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
        ratios = b.sample(f"{self.key}:ratio", np.tile(np.linspace(1.25, 2.0, N_MOVABLE), (b.n_scenarios, 1)))
        freed = []
        for i, ch in enumerate(chains(b, self.map_name)):
            e = self.offset(ch.y, ch)
            freed.append(b.add(f"{self.key}[{i}]", 1.0 - (e / BAND) ** 2, RELAX, math.inf))
            at = ca.vertcat(self.offset(ch.at(level)[0], ch),
                            *(self.offset(ch.at(level * ratios[i, j])[0], ch) for j in range(N_MOVABLE)))
            b.add(f"{self.key}:after[{i}]", 1.0 - (at / BAND) ** 2, RELAX, math.inf)
        times = chains(b, self.map_name)[0].grid.times

        def before_level(problem: Any, lbg: np.ndarray) -> None:
            free = np.where(times >= problem.requirements.get(self.key).level, RELAX, -math.inf)
            for index in freed:
                lbg[index] = free

        b.on_rows(before_level)

    def exchange(self, x: ExchangeContext) -> None:
        if self.key not in x.violated:
            return
        ratios = np.array(x.samples[f"{self.key}:ratio"], dtype=float)
        for i, load in enumerate(x.loads):
            r = self.response(x.spec, x.design, load)
            if not r.stable or not self.metric(r) > self.level:
                continue
            centre, _ = self.centre_band(r)
            after = np.flatnonzero(r.t >= self.level)
            if after.size:
                worst = after[int(np.argmax(np.abs(r.y[after] - centre)))]
                ratios[i] = moved(ratios[i], float(r.t[worst]) / self.level, math.inf)
        x.move(f"{self.key}:ratio", ratios)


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
        # y / y_f inside 1 +- 2 % after the level: its upper side, unbounded before (shown as 2)
        return np.where(t >= self.level, 1.0 + BAND, 2.0)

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
