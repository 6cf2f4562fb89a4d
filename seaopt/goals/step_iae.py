"""The step IAE goal: integral of the absolute tracking error of the reference step.

NLP form: see :mod:`seaopt.goals.step`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from ..errors import ValidationError
from ..loop.model import Load
from ..loop.step import StepResponse
from .batch import GuessBatch
from .context import ExchangeContext, RowBuilder, StartContext
from .step_base import GUESS_TIMES, RELAX, STATIONARY, StepGoal, chains
from .step_control import ControlStep
from .view import Curve, GoalView, load_label

__all__ = ["IAE", "SMALL"]

#: the samples :meth:`IAE.pattern` gives, in order
PATTERN = ("on", "scale", "tail")
#: a lobe of ``y - y_f`` below this fraction of the IAE gets no follower (the check's tolerance: 1e-6)
SMALL = 1e-9


@dataclass(frozen=True)
class IAE(StepGoal):
    """Maximum integral of the absolute tracking error of the reference step [N m s per N m]."""

    key: ClassVar[str] = "iae_max"
    unit: ClassVar[str] = "N m s/N m"
    label: ClassVar[str] = "step IAE"
    definition: ClassVar[str] = ("int_0^inf |r - y| dt for a unit step of r (inf unless H_ry(0) = 1; "
                                 "needs viscous loads)")
    bounds: ClassVar[tuple[float, float]] = (0.0, 1e3)
    tolerance: ClassVar[tuple[float, float]] = (1e-6, 1e-12)
    #: followers per load: the first zeros of ``y - y_f`` (the lobes after the last are taken as one)
    followers: ClassVar[int] = 5

    def validate(self, loads: tuple[Any, ...]) -> None:
        if any(ld.d_l == 0.0 for ld in loads):
            raise ValidationError(f"`requirements.{self.key}` needs viscous loads (`loads.d_l` > 0): with a "
                                  "free load the torque settles at H_ry(0) < 1 (motor friction), so the IAE "
                                  "of r - y is infinite")

    def metric(self, r: StepResponse | ControlStep) -> float:
        if not r.stable:
            return math.nan
        return r.iae() if abs(r.final - 1.0) <= 1e-9 else math.inf

    def sampled(self, b: GuessBatch, load: Any) -> np.ndarray:
        y, final = self.batch(b, load)
        iae = np.trapezoid(np.abs(1.0 - y), GUESS_TIMES, axis=1)
        return np.where(np.abs(final - 1.0) <= 1e-9, iae, math.inf)

    def zeros(self, r: StepResponse) -> list[float]:
        """The first :attr:`followers` zeros [s] of ``y - y_f`` whose lobes count (the followers' starts).

        A zero is kept while the lobe after it holds at least :data:`SMALL` of the IAE: later lobes
        (rounding-sized in the tail) change the IAE by less than its check tolerance, and their zeros
        cannot be followed.
        """
        return self.zeros_and_next(r)[0]

    def zeros_and_next(self, r: StepResponse) -> tuple[list[float], float | None]:
        """:meth:`zeros`, and the first zero of ``y - y_f`` after them [s] (``None``: there is none)."""
        if not r.stable:
            return [], None
        crossings = r.crossings(r.final)
        q = np.array([0.0, *(r.at(z)[2] for z in crossings[:self.followers]), r.q_inf])
        lobes = np.abs(np.diff(q))
        small = np.flatnonzero(lobes[1:] < SMALL * np.sum(lobes))
        kept = int(small[0]) if small.size else min(len(crossings), self.followers)
        return crossings[:kept], (crossings[kept] if kept < len(crossings) else None)

    def pattern(self, r: StepResponse) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Rows of the samples ``{key}:on``, ``{key}:scale`` and ``{key}:tail`` for the response ``r``.

        ``on``: 2 for a follower on a zero of ``r``, 1 for a parked one. ``scale``: ``|y' t|`` at
        that zero (1 if parked), so that its row measures the follower's offset in ``log t``.
        ``tail``: 2 where the lobes after the last zero add up to the sign opposite to the first of
        them (a slow creep after the ripples), else 1.
        """
        m = self.followers
        zeros, after = self.zeros_and_next(r)
        scale = np.ones(m)
        scale[:len(zeros)] = [max(abs(r.at(z)[1] * z), 1e-300) for z in zeros]
        flip = 1.0
        if r.stable:
            q_last = r.at(zeros[-1])[2] if zeros else 0.0
            first = (r.at(after)[2] if after is not None else r.q_inf) - q_last
            flip = 2.0 if first * (r.q_inf - q_last) < 0.0 else 1.0
        return np.where(np.arange(m) < len(zeros), 2.0, 1.0), scale, np.array([flip])

    def rows(self, b: RowBuilder) -> None:
        level = b.level(self) + 1e-12
        m, n = self.followers, b.n_scenarios
        top = math.log(chains(b, "H_ry")[0].grid.times[-1])
        log_z = self.follower(b, lambda r, s: self.zeros(r), count=m)
        start = self.start_pattern(b.spec)
        on = b.sample(f"{self.key}:on", np.full((n, m), 2.0), upper=2.0, start=lambda s: start(s, 0)) - 1.0
        scale = b.sample(f"{self.key}:scale", np.ones((n, m)), start=lambda s: start(s, 1))
        flip = b.sample(f"{self.key}:tail", np.ones((n, 1)), upper=2.0, start=lambda s: start(s, 2)) - 1.0
        for i, ch in enumerate(chains(b, "H_ry")):
            at = [ch.at(ca.exp(log_z[j * n + i])) for j in range(m)]
            model = self.model(ch, [q for _, q in at], on[i, :], 1.0 - 2.0 * flip[i, 0])
            b.add(f"{self.key}[{i}]", model / level - 1.0, -math.inf, -RELAX)
            # an active follower is held on its zero, a parked one on the horizon (no flat direction)
            held = [on[i, j] * (y - ch.final) / scale[i, j] + (1.0 - on[i, j]) * (log_z[j * n + i] - top)
                    for j, (y, _) in enumerate(at)]
            b.add(f"{self.key}:stationary[{i}]", ca.vertcat(*held), -STATIONARY, STATIONARY)
            order = [on[i, j + 1] * (log_z[(j + 1) * n + i] - log_z[j * n + i]) for j in range(m - 1)]
            b.add(f"{self.key}:order[{i}]", ca.vertcat(*order), 0.0, math.inf)

    def start_pattern(self, spec: Any) -> Callable[[StartContext, int], np.ndarray]:
        """``start(s, part)``: part ``part`` of :meth:`pattern` at each load of the start design ``s``."""
        last: dict[Any, list[tuple[np.ndarray, ...]]] = {}  # the last design's (its three samples read it)

        def start(s: StartContext, part: int) -> np.ndarray:
            key = (s.design, tuple((c.I_l, c.d_l) for c in s.scenarios))
            if key not in last:
                last.clear()
                last[key] = [self.pattern(self.response(spec, s.design, Load(I_l=c.I_l, d_l=c.d_l)))
                             for c in s.scenarios]
            return np.array([p[part] for p in last[key]])

        return start

    @staticmethod
    def model(ch: Any, q: list[Any], on: Any, tail: Any) -> Any:
        """A lower bound of the IAE, exact when the active followers sit on the zeros of ``y - y_f``.

        ``sum_j s_j (q(z_{j+1}) - q(z_j))`` over ``z_0 = 0`` (``q = 0``), the active zeros
        ``z_1 < ... < z_L`` at which ``q`` is ``q[j]`` and ``z_{L+1} = inf`` (``q_inf``), with ``s_j``
        the sign of ``y - y_f`` after ``t = 0`` flipped at each zero, except ``s_L`` times ``tail``
        (``-1`` where the lobes after ``z_L`` add up to the other sign). Those lobes count as one,
        which loses what they cancel of each other.
        """
        sign = ca.if_else(ch.direct < ch.final, -1.0, 1.0)
        model, last = 0.0, 0.0
        for j, qj in enumerate(q):
            model += on[j] * 2.0 * sign * qj  # sum_j s_j (Q_{j+1} - Q_j) = sum_j 2 s_{j-1} Q_j + s_L Q_L
            sign = sign * (1.0 - 2.0 * on[j])
            last = on[j] * qj + (1.0 - on[j]) * last
        return model + sign * last + tail * sign * (ch.q_inf - last)

    def view(self, spec: Any, design: Any, loads: tuple[Any, ...]) -> tuple[GoalView, ...]:
        """``|y - y_f|``, whose area is the IAE, up to where 99.9 % of it is reached (with a margin).

        The title gives the worst load's exact IAE against the level: the bound is on an area,
        not on a curve, so no sample is shaded.
        """
        if spec.delay > 0.0:
            return ()
        curves, values, end = [], [], 0.0
        for ld in loads:
            r = self.response(spec, design, ld)
            if not r.stable or r.t.size < 2:
                continue
            e = np.abs(r.y - r.final)
            area = np.concatenate([[0.0], np.cumsum(0.5 * (e[1:] + e[:-1]) * np.diff(r.t))])
            end = max(end, 1.5 * float(r.t[min(int(np.searchsorted(area, 0.999 * area[-1])), r.t.size - 1)]))
            curves.append(Curve(load_label(ld), r.t, e))
            values.append(self.metric(r))
        if not curves:
            return ()
        shown = tuple(Curve(c.label, c.x[c.x <= end], c.y[c.x <= end]) for c in curves)
        title = (f"{self.label} {max(values):.4g} {self.unit} (limit {self.level:g} {self.unit}): the area "
                 "of |y - y_f|, unit reference step")
        return (GoalView(f"goal_{self.key}", title, "time [s]", "|y - y_f| [N m per N m]", shown, None,
                         self.sense, kind="time"),)

    def exchange(self, x: ExchangeContext) -> None:
        restarted = self.restart_followers(x, self.zeros)
        parts = [np.array(x.samples[f"{self.key}:{name}"], dtype=float) for name in PATTERN]
        for i in restarted:
            rows = self.pattern(self.response(x.spec, x.design, x.loads[i]))
            for part, row in zip(parts, rows, strict=True):
                part[i] = row
        for name, part in zip(PATTERN, parts, strict=True):
            x.move(f"{self.key}:{name}", part)
