"""Frequency-dependent bounds on any closed-loop map (systune's LoopShape / WeightedGain).

A problem file gives any number of ``[[requirements.bound]]`` entries, each on one map of
:data:`seaopt.loop.maps.MAPS`, as either

- a curve: ``omega = [...]`` [rad/s] and ``db = [...]``, piecewise linear in ``log omega``;
  the bound holds on ``[omega[0], omega[-1]]`` only; or
- a weight: ``num = [...]``, ``den = [...]`` (a proper transfer function ``W``, highest power
  first); the bound is ``|W(jw) H(jw)| <= 1`` at every frequency, DC and infinity included.

One goal, ``bound``, holds them all. Its value is the worst excess over every bound [dB]:
``max(20 log10 |H| - b)`` (curves) and ``20 log10 sup |W H|`` (weights); it must be ``<= 0``.

- exact: each bound's grid maximum refined by a bounded search inside its segment (the
  curve is smooth there), with the breakpoints, and for weights the DC limit and infinity;
- NLP: ``|H(j w_k)|^2 / 10^(b(w_k)/10) <= 1`` on the problem's grid inside each bound's range,
  at every breakpoint and on movable samples per bound and load;
- python-control: the same on its own dense grid and block-diagram maps.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from ..errors import ValidationError
from ..loop.maps import MAPS
from ..loop.metrics import MetricGrid
from ..loop.refine import OMEGA_INF
from ..loop.responses import dc_value, response_function
from ..loop.sampled import db
from .base import BACKOFF, Goal, Sense
from .batch import GuessBatch
from .context import ExchangeContext, RowBuilder, Scenario
from .control import DENSE, EPS_DC, ControlScenario, refined_max
from .sampling import N_REFINE, moved
from .view import Curve, GoalView, load_label

__all__ = ["Bound", "FrequencyBounds", "MAX_BOUNDS", "MAX_BREAKPOINTS"]

#: most ``[[requirements.bound]]`` entries, and breakpoints per curve (each adds NLP rows per load)
MAX_BOUNDS = 20
MAX_BREAKPOINTS = 50


@dataclass(frozen=True)
class Bound:
    """One bound on one map: a curve (``omega``, ``db``) or a weight (``num``, ``den``)."""

    map_name: str
    omega: tuple[float, ...] = ()
    db: tuple[float, ...] = ()
    num: tuple[float, ...] = ()
    den: tuple[float, ...] = ()

    @property
    def weighted(self) -> bool:
        """A weight ``W`` rather than a curve."""
        return bool(self.den)

    @property
    def range(self) -> tuple[float, float]:
        """Where the bound holds [rad/s]."""
        return (0.0, math.inf) if self.weighted else (self.omega[0], self.omega[-1])

    def limit_db(self, w: np.ndarray) -> np.ndarray:
        """The bound [dB] at ``w`` [rad/s] (inside :attr:`range`)."""
        if self.weighted:
            s = 1j * np.asarray(w, dtype=float)
            return -np.asarray(db(np.abs(np.polyval(self.num, s) / np.polyval(self.den, s))))
        return np.interp(np.log(w), np.log(self.omega), self.db)

    def weight_at(self, s: complex) -> complex:
        """``W(s)`` (a weight only)."""
        return complex(np.polyval(self.num, s) / np.polyval(self.den, s))

    def points(self, grid: np.ndarray) -> np.ndarray:
        """``grid`` inside the range, with the breakpoints (finite, positive) [rad/s]."""
        lo, hi = self.range
        inside = grid[(grid > lo) & (grid < hi)]
        return np.unique(np.concatenate([inside, [w for w in self.omega if w > 0.0]]))

    def excess(self, h: Callable[[np.ndarray], np.ndarray], dc: float) -> tuple[float, float]:
        """``(max dB over the bound, where)`` of the map ``h`` (``dc``: its DC limit)."""
        from scipy.optimize import minimize_scalar

        w = self.points(MetricGrid().omega())
        values = np.asarray(db(np.abs(h(w)))) - self.limit_db(w)
        i = int(np.argmax(values))
        best, where = float(values[i]), float(w[i])
        if 0 < i < w.size - 1:
            def f(x: float) -> float:
                v = np.array([math.exp(x)])
                return -float(db(abs(h(v)[0])) - self.limit_db(v)[0])

            res = minimize_scalar(f, bounds=(math.log(w[i - 1]), math.log(w[i + 1])), method="bounded",
                                  options={"xatol": 1e-12})
            if -res.fun > best:
                best, where = float(-res.fun), math.exp(float(res.x))
        if self.weighted:  # the limits at DC and infinity count for a weight
            w0 = self.weight_at(0.0)
            ends = ((float(db(abs(w0 * dc))) if w0 != 0.0 else -math.inf, 0.0),
                    (float(db(abs(self.weight_at(1j * OMEGA_INF) * h(np.array([OMEGA_INF]))[0]))), math.inf))
            for value, at in ends:
                if value > best:
                    best, where = value, at
        return best, where


def bound_from_table(entry: Any, index: int) -> Bound:
    """One ``[[requirements.bound]]`` entry, checked; errors name ``requirements.bound[index]``."""
    name = f"requirements.bound[{index}]"
    if not isinstance(entry, Mapping):
        raise ValidationError(f"`{name}` must be a table with `map` and either `omega`/`db` or `num`/`den`")
    unknown = sorted(set(entry) - {"map", "omega", "db", "num", "den"})
    if unknown:
        raise ValidationError(f"unknown key `{name}.{unknown[0]}`; allowed: map, omega, db, num, den")
    if entry.get("map") not in MAPS:
        raise ValidationError(f"`{name}.map` must be one of {', '.join(MAPS)}, got {entry.get('map')!r}")
    curve, weight = "omega" in entry or "db" in entry, "num" in entry or "den" in entry
    if curve == weight:
        raise ValidationError(f"`{name}` needs either `omega` and `db` (a curve) or `num` and `den` "
                              "(a weight)")
    if curve:
        omega, level = (_numbers(f"{name}.{k}", entry.get(k), 2, MAX_BREAKPOINTS) for k in ("omega", "db"))
        if len(omega) != len(level):
            raise ValidationError(f"`{name}.omega` and `{name}.db` must have the same length")
        if omega[0] < 1e-3 or omega[-1] > 1e7 or any(np.diff(omega) <= 0.0):
            raise ValidationError(f"`{name}.omega` must increase strictly within [1e-3, 1e7] rad/s, "
                                  f"got {omega}")
        if any(abs(v) > 400.0 for v in level):
            raise ValidationError(f"`{name}.db` must be in [-400, 400] dB, got {level}")
        return Bound(str(entry["map"]), omega=omega, db=level)
    num, den = (_numbers(f"{name}.{k}", entry.get(k), 1, 20) for k in ("num", "den"))
    if den[0] == 0.0 or len(num) > len(den) or not any(num):
        raise ValidationError(f"`{name}`: the weight num/den must be proper, nonzero, with den[0] != 0")
    if np.any(np.roots(den).real >= 0.0) if len(den) > 1 else False:
        raise ValidationError(f"`{name}.den` must have its roots in the open left half-plane")
    return Bound(str(entry["map"]), num=num, den=den)


def _numbers(name: str, value: Any, least: int, most: int) -> tuple[float, ...]:
    ok = isinstance(value, (list, tuple)) and least <= len(value) <= most and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and abs(v) < 1e300
        for v in value)
    if not ok:
        raise ValidationError(f"`{name}` must be a list of {least} to {most} finite numbers, got {value!r}")
    return tuple(float(v) for v in value)


@dataclass(frozen=True)
class FrequencyBounds(Goal):
    """Every ``[[requirements.bound]]``: the worst excess of a map over its bound [dB]."""

    bounds_list: tuple[Bound, ...] = ()

    key: ClassVar[str] = "bound"
    unit: ClassVar[str] = "dB"
    sense: ClassVar[Sense] = "max"
    label: ClassVar[str] = "excess over the bounds"
    definition: ClassVar[str] = ("max over [[requirements.bound]] of 20 log10|H(jw)| - bound(w) (curve: "
                                 "omega/db, log-linear) or 20 log10|W H| (weight: num/den); <= 0")
    bounds: ClassVar[tuple[float, float]] = (-100.0, 100.0)  # the level is 0 from a problem file
    tolerance: ClassVar[tuple[float, float]] = (0.0, 1e-6)
    numeric: ClassVar[bool] = False

    def __post_init__(self) -> None:
        super().__post_init__()
        if not 1 <= len(self.bounds_list) <= MAX_BOUNDS:
            raise ValidationError(f"`requirements.bound` needs 1 to {MAX_BOUNDS} entries, "
                                  f"got {len(self.bounds_list)}")

    @classmethod
    def from_value(cls, value: Any, options: Mapping[str, Any]) -> FrequencyBounds:
        """The goal of a problem file's ``[[requirements.bound]]`` list (or of :class:`Bound` values)."""
        if isinstance(value, Mapping):
            value = [value]
        if not isinstance(value, (list, tuple)) or not 1 <= len(value) <= MAX_BOUNDS:
            raise ValidationError(f"`requirements.bound` must be 1 to {MAX_BOUNDS} [[requirements.bound]] "
                                  f"tables, got {value!r}"[:200])
        entries = tuple(e if isinstance(e, Bound) else bound_from_table(e, i) for i, e in enumerate(value))
        return cls(0.0, entries)

    def file_value(self) -> Any:
        return list(self.bounds_list)

    def to_entries(self) -> list[dict[str, Any]]:
        """The bounds as ``[[requirements.bound]]`` tables."""
        return [_entry(b) for b in self.bounds_list]

    def structure(self) -> tuple[Any, ...]:
        return (self.key, self.bounds_list)

    def nlp_level(self) -> float:
        return self.level - 1e2 * BACKOFF  # dB: 1e-4 dB, the exact check's margin over IPOPT's tolerance

    def _worst(self, spec: Any, design: Any, load: Any, fn: Callable[..., Any]) -> tuple[float, float, int]:
        best = (-math.inf, math.nan, -1)
        for j, b in enumerate(self.bounds_list):
            h = fn(b.map_name)
            value, where = b.excess(h, _dc(spec, b.map_name, design, load, h))
            if value > best[0]:
                best = (value, where, j)
        return best

    def exact(self, s: Scenario) -> float:
        return self._worst(s.spec, s.design, s.load,
                           lambda name: response_function(s.spec, name, s.design, s.load))[0]

    def control(self, c: ControlScenario) -> float:
        from ..loop.measured_systems import map_function

        worst = -math.inf
        for b in self.bounds_list:
            h = map_function(c.spec, b.map_name, c.design, c.load, c.diagrams)
            fast = map_function(c.spec, b.map_name, c.design, c.load, c.diagrams, modal=True)
            worst = max(worst, refined_max(_excess(h, b), b.points(DENSE), locate=_excess(fast, b)))
            if b.weighted:
                re = h(np.array([EPS_DC, 2.0 * EPS_DC])).real
                dc = float((4.0 * re[0] - re[1]) / 3.0)
                top = h(np.array([OMEGA_INF]))[0]
                w0 = b.weight_at(0.0)
                ends = [abs(w0 * dc) if w0 != 0.0 else 0.0, abs(b.weight_at(1j * OMEGA_INF) * top)]
                worst = max(worst, float(db(max(ends))))
        return worst

    def sampled(self, b: GuessBatch, load: Any) -> np.ndarray:
        worst = np.full(b.Kp.size, -np.inf)
        for bound in self.bounds_list:
            lo, hi = bound.range
            inside = (b.omega >= lo) & (b.omega <= hi)
            if inside.any():
                mag = np.abs(b.response(bound.map_name, load)[:, inside])
                excess = db(mag) - bound.limit_db(b.omega[inside])
                worst = np.maximum(worst, np.asarray(excess).max(axis=1))
        return worst

    def rows(self, b: RowBuilder) -> None:
        margin = 10.0 ** (b.level(self) / 10.0)
        for j, bound in enumerate(self.bounds_list):
            fixed = bound.points(b.grid)
            lo, hi = max(bound.range[0], b.grid[0]), min(bound.range[1], b.grid[-1])
            default = np.tile(np.geomspace(lo, max(hi, lo), N_REFINE), (b.n_scenarios, 1))
            refine = b.sample(f"{self.key}[{j}]:omega", default, upper=bound.range[1])
            for i in range(b.n_scenarios):
                w = ca.vertcat(ca.DM(fixed), refine[i, :].T)
                # the bound as a power ratio: a symbolic interpolation for movable samples
                limit = ca.vertcat(ca.DM(10.0 ** (bound.limit_db(fixed) / 10.0)),
                                   _limit_power(bound, refine[i, :].T))
                ratio = b.mag2(bound.map_name, w, b.loads[i]).T / (limit * margin)
                b.add(f"{self.key}[{j}][{i}]", ratio - 1.0, -math.inf, 0.0)
                if bound.weighted and bound.weight_at(0.0) != 0.0:
                    try:
                        dc = b.dc(bound.map_name, b.loads[i]) * abs(bound.weight_at(0.0))
                    except ValueError:
                        raise ValidationError(
                            f"`requirements.bound[{j}]`: |W {bound.map_name}| is unbounded at DC with this "
                            "load (W(0) != 0); give the weight a zero at s = 0 (num ending in 0)") from None
                    b.add(f"{self.key}[{j}]:dc[{i}]", dc * dc / margin - 1.0, -math.inf, 0.0)

    def view(self, spec: Any, design: Any, loads: tuple[Any, ...]) -> tuple[GoalView, ...]:
        views = []
        for j, bound in enumerate(self.bounds_list):
            lo, hi = bound.range
            w = bound.points(np.geomspace(max(lo, 1e-1) if lo > 0.0 else 1e-1, min(hi, 1e6), 1000))
            label = f"|{bound.map_name}|" if not bound.weighted else f"|W {bound.map_name}| - |W| [dB]"
            curves = tuple(Curve(load_label(ld), w, np.asarray(db(np.abs(
                response_function(spec, bound.map_name, design, ld)(w))))) for ld in loads)
            views.append(GoalView(f"goal_bound_{j}", f"bound {j} on {bound.map_name}", "frequency [rad/s]",
                                  f"{label} [dB]", curves, Curve("bound", w, bound.limit_db(w) + self.level),
                                  "max"))
        return tuple(views)

    def exchange(self, x: ExchangeContext) -> None:
        if self.key not in x.violated:
            return
        for j, bound in enumerate(self.bounds_list):
            name = f"{self.key}[{j}]:omega"
            refine = np.array(x.samples[name], dtype=float)
            for i, load in enumerate(x.loads):
                h = response_function(x.spec, bound.map_name, x.design, load)
                value, where = bound.excess(h, _dc(x.spec, bound.map_name, x.design, load, h))
                lo, hi = bound.range
                if value > self.level and lo < where < hi and 0.0 < where < math.inf:
                    refine[i] = moved(refine[i], where, hi)
            x.move(name, refine)


def _excess(h: Callable[[np.ndarray], np.ndarray], bound: Bound) -> Callable[[np.ndarray], np.ndarray]:
    """``w -> 20 log10 |h(jw)| - b(w)`` [dB]."""
    return lambda w: np.asarray(db(np.abs(h(w)))) - bound.limit_db(w)


def _limit_power(bound: Bound, w: ca.SX) -> ca.SX:
    """``10^(b(w)/10)`` for symbolic ``w``: the curve interpolated in ``log w``, or ``1 / |W|^2``."""
    if bound.weighted:
        s_re, s_im = 0.0 * w, w
        num = _cx_poly(bound.num, s_re, s_im)
        den = _cx_poly(bound.den, s_re, s_im)
        return (den[0] ** 2 + den[1] ** 2) / (num[0] ** 2 + num[1] ** 2)
    logw, level = np.log(bound.omega), np.asarray(bound.db)
    x = ca.log(ca.fmax(ca.fmin(w, bound.omega[-1]), bound.omega[0]))
    out = 0.0 * w + level[0]
    for k in range(logw.size - 1):  # each segment's line, switched on beyond its start (continuous)
        slope = (level[k + 1] - level[k]) / (logw[k + 1] - logw[k])
        out = out + slope * ca.fmax(0.0, ca.fmin(x, logw[k + 1]) - logw[k])
    return 10.0 ** (out / 10.0)


def _cx_poly(p: Sequence[float], re: Any, im: Any) -> tuple[Any, Any]:
    acc_re, acc_im = 0.0 * re + p[0], 0.0 * im
    for c in p[1:]:
        acc_re, acc_im = acc_re * re - acc_im * im + c, acc_re * im + acc_im * re
    return acc_re, acc_im


def _dc(spec: Any, name: str, design: Any, load: Any, h: Callable[[np.ndarray], np.ndarray]) -> float:
    try:
        return float(dc_value(spec, name, design, load))
    except (ValueError, ArithmeticError):  # unbounded at DC (H_nu with a free load): as the map says
        return math.inf


def _entry(b: Bound) -> dict[str, Any]:
    out: dict[str, Any] = {"map": b.map_name}
    if b.weighted:
        out.update(num=list(b.num), den=list(b.den))
    else:
        out.update(omega=list(b.omega), db=list(b.db))
    return out
