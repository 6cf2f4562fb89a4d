"""The step IAE goal: integral of the absolute tracking error of the reference step.

NLP form: see :mod:`seaopt.goals.step`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from ..errors import ValidationError
from ..loop.step import StepResponse
from .batch import GuessBatch
from .context import ExchangeContext, RowBuilder
from .step_base import GUESS_TIMES, RELAX, StepGoal, chains
from .step_control import ControlStep

__all__ = ["IAE"]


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
    #: split samples per load (movable)
    splits: ClassVar[int] = 6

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

    def rows(self, b: RowBuilder) -> None:
        level = b.level(self) + 1e-12
        times = chains(b, "H_ry")[0].grid.times
        edges = np.concatenate([[0.0], times])
        n, m = times.size, self.splits
        # sign parameters (1: y < y_f, 2: y > y_f; movable samples are positive): N intervals, the tail,
        # then (left, right) of each split; the defaults make every split neutral
        signs = b.sample(f"{self.key}:sign", np.ones((b.n_scenarios, n + 1 + 2 * m)), upper=2.0)
        splits = b.sample(f"{self.key}:t", np.tile(times[np.linspace(8, n - 8, m).astype(int)] * 1.01,
                                                   (b.n_scenarios, 1)))
        for i, ch in enumerate(chains(b, "H_ry")):
            sigma = 2.0 * signs[i, :].T - 3.0
            q = ca.vertcat(0.0, ch.q, ch.q_inf)
            model = ca.dot(sigma[:n + 1], q[1:] - q[:-1])
            for j in range(m):
                t = splits[i, j]
                w = ca.vertcat(*((t >= edges[k]) * (t < edges[k + 1]) for k in range(n)))
                qa, qb, sk = ca.dot(w, q[:n]), ca.dot(w, q[1:n + 1]), ca.dot(w, sigma[:n])
                qz = ch.at(t)[1]
                left, right = sigma[n + 1 + 2 * j], sigma[n + 2 + 2 * j]
                model += left * (qz - qa) + right * (qb - qz) - sk * (qb - qa)
            b.add(f"{self.key}[{i}]", model / level - 1.0, -math.inf, -RELAX)

    def exchange(self, x: ExchangeContext) -> None:
        if self.key not in x.violated:
            return
        times = x.state["step:H_ry"][0].grid.times
        edges = np.concatenate([[0.0], times])
        n, m = times.size, self.splits
        signs = np.array(x.samples[f"{self.key}:sign"], dtype=float)
        t = np.array(x.samples[f"{self.key}:t"], dtype=float)
        for i, load in enumerate(x.loads):
            r = self.response(x.spec, x.design, load)
            if not r.stable or not self.metric(r) > self.level:
                continue
            q = np.array([*(r.at(float(e))[2] for e in edges), r.q_inf])
            signs[i, :n + 1] = np.where(np.diff(q) >= 0.0, 2.0, 1.0)
            best: dict[int, tuple[float, float, float]] = {}  # interval -> (loss, zero, q at it)
            for z in r.crossings(r.final):
                k = int(np.searchsorted(edges, z, side="right")) - 1
                if k < n:
                    qz = r.at(z)[2]
                    loss = abs(qz - q[k]) + abs(q[k + 1] - qz) - abs(q[k + 1] - q[k])
                    if k not in best or loss > best[k][0]:
                        best[k] = (loss, z, qz)
            chosen = sorted(best, key=lambda k: -best[k][0])[:m]
            spare = [k for k in range(n - 1, -1, -1) if k not in chosen][:m - len(chosen)]
            for j, k in enumerate(sorted(chosen) + spare):
                if k in best:
                    _, z, qz = best[k]
                    lr = (qz - q[k], q[k + 1] - qz)
                else:  # neutral: both sides take the interval's own sign
                    z, lr = 0.5 * (edges[k] + edges[k + 1]), (q[k + 1] - q[k],) * 2
                t[i, j] = z
                signs[i, n + 1 + 2 * j:n + 3 + 2 * j] = np.where(np.asarray(lr) >= 0.0, 2.0, 1.0)
        x.move(f"{self.key}:sign", signs)
        x.move(f"{self.key}:t", t)
