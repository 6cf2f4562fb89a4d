"""Shared pieces of the step goals: constants, the symbolic responses of an NLP and the goal base.

See :mod:`seaopt.goals.step` for the goals and their NLP forms.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from ..errors import ValidationError
from ..loop.batch_responses import batch_step
from ..loop.model import Load
from ..loop.sampled import expected_origin_poles
from ..loop.step import StepResponse, step_response
from ..loop.step_cx import StepChain, doubling_grid
from .base import Goal, Sense
from .batch import GuessBatch
from .context import ExchangeContext, RowBuilder, Scenario, StartContext
from .control import ControlScenario
from .step_control import ControlStep
from .view import Curve, GoalView, load_label

__all__ = ["BAND", "RELAX", "STATIONARY", "LIVELY", "lively_maximum", "padded", "clipped_log", "GUESS_TIMES",
           "chains", "StepGoal", "last_exit", "first_crossings"]

#: the settling band: 2 % of the final value (reference step), 0.02 N m per N m (disturbance step)
BAND = 0.02
#: every row bound is moved inwards by this: IPOPT relaxes each bound by 1e-8 of the row
#: (``bound_relax_factor``) and the SQP meets rows to 1e-8 (``tol_pr``), more than the back-off of a
#: small level (an overshoot of 0.05 % is backed off by 5e-10), so the rows are in units of ``y`` (or
#: of the level) and shifted instead
RELAX = 2e-8
#: a follower's row: ``|y'(t) t| <= STATIONARY`` (over the size of ``y``), not ``= 0``. A flat tail
#: (a monotone response, whose maximum is its final value) meets it anywhere, so such a load leaves
#: ``t`` free instead of ill-conditioning the row; at a maximum of curvature ``b = y'' t^2`` (same
#: units) the row's value misses the peak by at most ``STATIONARY^2 / (2 b)``
STATIONARY = 1e-8
#: a step response is in its tail once it stays within this fraction of its size of its final value
LIVELY = 1e-6

#: the gridded guess's time grid [s]: 0, then log-spaced (enough to rank designs)
GUESS_TIMES = np.concatenate([[0.0], np.geomspace(1e-6, 1e3, 900)])
_INPUT = {"H_ry": "r", "H_dy": "d"}


def chains(b: RowBuilder, name: str) -> list[StepChain]:
    """The symbolic step responses of ``name`` at every load, built once per NLP."""
    key = f"step:{name}"
    if key not in b.state:
        if b.spec.delay > 0.0:
            raise ValidationError("step goals need `controller.loop_delay_s` = 0 (a delayed loop's step "
                                  "response is not rational)")
        grid = doubling_grid(float(b.grid[0]), float(b.grid[-1]))
        b.state[key] = [StepChain(b.spec, name, b.Kp, b.Kd, b.wc, b.loads[i], b.d_l, grid)
                        for i in range(b.n_scenarios)]
    return b.state[key]


@dataclass(frozen=True)
class StepGoal(Goal):
    """A metric of the unit-step response of one map (subclasses name the map and the metric)."""

    on_data: ClassVar[bool] = False  # the fitted model's poles / step / H_qly, never the data's

    sense: ClassVar[Sense] = "max"
    #: ``"H_ry"`` (reference step) or ``"H_dy"`` (input-disturbance step)
    map_name: ClassVar[str] = "H_ry"

    def metric(self, r: StepResponse | ControlStep) -> float:
        """The metric of a response (both routes have the same methods)."""
        raise NotImplementedError

    def response(self, spec: Any, design: Any, load: Load) -> StepResponse:
        """The exact response of this goal's map."""
        return step_response(spec, self.map_name, design, load)

    def follower(self, b: RowBuilder, when: Callable[[StepResponse, StartContext], Any],
                 park: float | None = None, count: int = 1) -> ca.SX:
        """Per load ``count`` log time variables, *followers*, and the sample ``{key}:t`` they restart from.

        They start at ``when(r, s)`` of the start design's exact response ``r`` at each load (a time,
        or up to ``count`` of them), and at ``park`` [s] (default: the symbolic grid's last time)
        where that is not a finite positive time or gives fewer; ``park`` is also the sample's
        default. :meth:`restart_followers` moves the sample. Entry ``j * n_loads + i`` is load
        ``i``'s ``j``-th follower (the sample's ``(i, j)``, in column order).
        """
        times = chains(b, self.map_name)[0].grid.times
        lo, hi = float(times[0]), float(times[-1])
        park = hi if park is None else park
        n = b.n_scenarios
        b.sample(f"{self.key}:t", np.full((n, count), park), upper=hi)
        spec = b.spec

        def start(s: StartContext) -> np.ndarray:
            responses = (self.response(spec, s.design, Load(I_l=m.I_l, d_l=m.d_l)) for m in s.scenarios)
            at = [padded(when(r, s) if r.stable else (), count) for r in responses]
            return clipped_log([at[i][j] for j in range(count) for i in range(n)], lo, hi, park)

        return b.variable(f"{self.key}:log_t", n * count, math.log(lo), math.log(hi), start,
                          follows=f"{self.key}:t")

    def restart_followers(self, x: ExchangeContext, worst: Callable[[StepResponse], Any],
                          park: float | None = None) -> list[int]:
        """Restart the followers of every load whose exact metric breaks the level at ``worst(r)`` [s].

        ``worst`` gives a time, a sequence of up to as many times as the load has followers (the
        rest go to ``park`` [s], default the symbolic grid's last time), or ``None`` (leave them).
        Returns the loads restarted.
        """
        if self.key not in x.violated:
            return []
        t = np.array(x.samples[f"{self.key}:t"], dtype=float)
        top = float(x.state[f"step:{self.map_name}"][0].grid.times[-1])  # the followers' upper bound
        park = top if park is None else park
        moved = []
        for i, load in enumerate(x.loads):
            r = self.response(x.spec, x.design, load)
            at = worst(r) if r.stable and self.metric(r) > self.level else None
            if at is not None:
                t[i] = np.clip(np.nan_to_num(padded(at, t.shape[1]), nan=park), 1e-300, top)
                moved.append(i)
        x.move(f"{self.key}:t", t)
        return moved

    def exact(self, s: Scenario) -> float:
        if s.spec.delay > 0.0:
            return math.nan
        return float(self.metric(self.response(s.spec, s.design, s.load)))

    def control(self, c: ControlScenario) -> float:
        cs = self.control_step(c)
        return math.nan if cs is None else float(self.metric(cs))

    def control_step(self, c: ControlScenario) -> ControlStep | None:
        """python-control's response of this goal's map at ``c`` (``None`` with a loop delay), cached."""
        if c.spec.delay > 0.0:
            return None
        inp = _INPUT[self.map_name]
        origin = expected_origin_poles(c.load, c.spec.filt.active)
        final = c.dc("y", inp)
        # a final value within the DC estimate's error of 0 is 0 (e.g. PD only, free load): the
        # exact route's limit is exactly 0 there, and metrics relative to it do not exist
        final = 0.0 if abs(final) <= DC_ZERO else final
        return c.cached(f"step:{self.map_name}",
                        lambda: ControlStep(c.closed_loop(), "y", inp, final, origin))

    def batch(self, b: GuessBatch, load: Any) -> tuple[np.ndarray, np.ndarray]:
        """``(y, y_f)`` of every design of the batch on :data:`GUESS_TIMES` (cached per map and load)."""
        return b.cached(("step", self.map_name, load),
                        lambda: batch_step(b.spec, self.map_name, b.Kp, b.Kd, b.wc, load, GUESS_TIMES))

    def envelope(self, t: np.ndarray) -> np.ndarray | None:
        """The bound of :meth:`view`'s curves at times ``t`` [s] (``None``: no envelope)."""
        return None

    def view_label(self) -> str:
        """The y-axis label of :meth:`view`: what :meth:`view_curve` draws."""
        return "y / y_f" if self.map_name == "H_ry" else "|y| [N m per N m]"

    def view_curve(self, r: StepResponse) -> np.ndarray:
        """What :meth:`view` draws: ``y / y_f`` for the reference step, ``|y|`` for the disturbance."""
        return r.y / r.final if self.map_name == "H_ry" else np.abs(r.y)

    def view(self, spec: Any, design: Any, loads: tuple[Any, ...]) -> tuple[GoalView, ...]:
        if spec.delay > 0.0:
            return ()
        responses = [(ld, self.response(spec, design, ld)) for ld in loads]
        curves = tuple(Curve(load_label(ld), r.t, self.view_curve(r)) for ld, r in responses
                       if r.stable and r.t.size > 1 and (self.map_name == "H_dy" or r.final > 0.0))
        if not curves:
            return ()
        end = max(float(c.x[-1]) for c in curves)
        t = np.linspace(0.0, end, 2001)
        bound = self.envelope(t)
        limit = None if bound is None else Curve("bound", t, bound)
        what = self.view_label()
        step = "reference" if self.map_name == "H_ry" else "input-disturbance"
        worst = max((self.metric(r) for _, r in responses if r.stable), default=math.nan)
        title = f"{self.label} {worst:.4g} {self.unit} (limit {self.level:g} {self.unit}), unit {step} step"
        return (GoalView(f"goal_{self.key}", title, "time [s]", what, curves, limit, self.sense,
                         kind="time"),)


#: |DC value| below which python-control's Richardson estimate stands for an exact 0
DC_ZERO = 1e-9


def last_exit(outside: np.ndarray) -> np.ndarray:
    """The sample after the last one outside the band, per row (0 if never; inf if still outside)."""
    n = outside.shape[1]
    last = n - 1 - np.argmax(outside[:, ::-1], axis=1)
    out = GUESS_TIMES[np.minimum(last + 1, n - 1)]
    out = np.where(outside.any(axis=1), out, 0.0)
    return np.where(outside[:, -1], math.inf, out)


def first_crossings(y: np.ndarray, level: np.ndarray) -> np.ndarray:
    """First time on :data:`GUESS_TIMES` where each row of ``y`` reaches its ``level`` (nan if never)."""
    above = y >= level[:, None]
    k = np.argmax(above, axis=1)
    ok = above.any(axis=1) & (k > 0)
    k = np.maximum(k, 1)
    rows = np.arange(y.shape[0])
    y0, y1 = y[rows, k - 1], y[rows, k]
    with np.errstate(all="ignore"):
        t = GUESS_TIMES[k - 1] + (GUESS_TIMES[k] - GUESS_TIMES[k - 1]) * (level - y0) / (y1 - y0)
    return np.where(ok, t, math.nan)


def lively_maximum(t: np.ndarray, v: np.ndarray, after: float = 0.0) -> float:
    """The time [s] of the highest interior maximum of ``v`` at the knots ``t >= after`` before its tail.

    The tail begins where ``v`` stays within :data:`LIVELY` of its size around its final value: its
    ripples are rounding-sized and their maxima too flat to hold a follower, which could not follow
    them once the design moves. Without such a maximum: ``t[-1]`` (the horizon, on the flat tail).
    """
    lively = np.flatnonzero(np.abs(v - v[-1]) > LIVELY * np.max(np.abs(v), initial=0.0))
    end = int(lively[-1]) + 2 if lively.size else 0
    k = np.arange(1, max(end - 1, 1))
    k = k[(k < v.size - 1) & (t[k] >= after)]
    inner = k[(v[k] > v[k - 1]) & (v[k] >= v[k + 1])]
    return float(t[inner[np.argmax(v[inner])]]) if inner.size else float(t[-1])


def padded(times: Any, count: int) -> list[float]:
    """``times`` (one time or a sequence) as ``count`` entries: the first ``count``, then nan."""
    seq = [float(times)] if np.ndim(times) == 0 else [float(t) for t in times]
    return (seq + [math.nan] * count)[:count]


def clipped_log(times: list[float], lo: float, hi: float, fallback: float) -> np.ndarray:
    """``log`` of ``times`` clipped to ``[lo, hi]`` [s], ``fallback`` for a missing one."""
    return np.log([min(max(t, lo), hi) if math.isfinite(t) and t > 0.0 else fallback for t in times])
