"""The passivity goal: the interaction port dissipates, over a band of frequencies.

``passive = true`` asks ``Re Z_p(jw) >= 0`` with ``Z_p = -H_qly / s`` (the sign in which the
PD loop without DOB is passive); a number ``c`` in [0, 1) asks the margin
``cos(arg Z_p) >= c``. ``passive_above = w`` and ``passive_below = w`` [rad/s] restrict the band.
Measured on the report's plant: the DOB makes the port active from DC up to a crossing near
102 rad/s (previous H-infinity design), 307 rad/s (the report's) and 233 rad/s (seaopt's
optimum), and passive above it; ``passive_above`` therefore caps that crossing, which
``w_c`` moves.

- exact: :func:`seaopt.loop.passivity.passivity` (sign changes from the roots of a
  polynomial in ``w^2``, root-found on the map; the worst ``cos(arg Z_p)`` refined);
- NLP: ``-Im H_qly(j w_k) / |H_qly(j w_k)| >= c`` (that is ``cos(arg Z_p) >= c``) on the
  grid inside the band, at its finite edges and on movable samples;
- python-control: the same cosine on the block diagram's ``H_qly``, dense grid refined.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from ..loop.passivity import passivity, port_cosine
from .base import BACKOFF, Goal, Scale, Sense, check_level
from .batch import GuessBatch
from .context import ExchangeContext, RowBuilder, Scenario
from .control import DENSE, ControlScenario, refined_max
from .sampling import N_REFINE, moved
from .sensitivity import in_band
from .view import Curve, GoalView, load_label

__all__ = ["Passive"]


@dataclass(frozen=True)
class Passive(Goal):
    """The interaction port is passive (``cos(arg Z_p) >= level``) over a band [-]."""

    on_data: ClassVar[bool] = False  # the fitted model's poles / step / H_qly, never the data's

    band: tuple[float, float] = (0.0, math.inf)

    key: ClassVar[str] = "passive"
    unit: ClassVar[str] = "-"
    sense: ClassVar[Sense] = "min"
    label: ClassVar[str] = "passivity cos(arg Z_p)"
    definition: ClassVar[str] = ("min cos(arg Z_p(jw)), Z_p = -H_qly/s, over w >= passive_above and "
                                 "<= passive_below [rad/s]; true means >= 0 (Re Z_p >= 0)")
    bounds: ClassVar[tuple[float, float]] = (0.0, 0.99)
    tolerance: ClassVar[tuple[float, float]] = (0.0, 1e-6)
    option_keys: ClassVar[tuple[str, ...]] = ("passive_above", "passive_below")
    true_level: ClassVar[float | None] = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        lo = check_level("passive_above", self.band[0], 0.0, 1e7, "rad/s")
        hi = self.band[1] if math.isinf(self.band[1]) else check_level("passive_below", self.band[1], 1e-2,
                                                                         1e7, "rad/s")
        if not lo < hi:
            from ..errors import ValidationError

            raise ValidationError(f"`requirements.passive_above` ({lo:g}) must be below "
                                  f"`requirements.passive_below` ({hi:g})")
        object.__setattr__(self, "band", (lo, hi))

    @classmethod
    def make(cls, level: float, options: Mapping[str, Any]) -> Passive:
        return cls(level, (options.get("passive_above", 0.0), options.get("passive_below", math.inf)))

    def options(self) -> dict[str, Any]:
        lo, hi = self.band
        out: dict[str, Any] = {"passive_above": lo} if lo > 0.0 else {}
        return {**out, **({"passive_below": hi} if hi < math.inf else {})}

    def structure(self) -> tuple[Any, ...]:
        return (self.key, self.band)

    @property
    def scale(self) -> Scale:
        return "offset"  # a cosine, level usually 0

    def nlp_level(self) -> float:
        # the level is usually 0: a relative back-off would vanish, so it is absolute (a cosine)
        return self.level + BACKOFF

    def exact(self, s: Scenario) -> float:
        return passivity(s.spec, s.design, s.load, self.band).index

    def control(self, c: ControlScenario) -> float:
        from ..loop.systems import map_response_function

        h = map_response_function(c.spec, "H_qly", c.design, c.load, c.diagrams)
        fast = map_response_function(c.spec, "H_qly", c.design, c.load, c.diagrams, modal=True)
        return -refined_max(lambda w: -port_cosine(h(w)), in_band(DENSE, *self.band),
                            locate=lambda w: -port_cosine(fast(w)))

    def sampled(self, b: GuessBatch, load: Any) -> np.ndarray:
        inside = (b.omega >= self.band[0]) & (b.omega <= self.band[1])
        return np.asarray(port_cosine(b.response("H_qly", load)[:, inside]).min(axis=1, initial=1.0))

    def rows(self, b: RowBuilder) -> None:
        level = b.level(self)
        lo, hi = self.band
        fixed = in_band(b.grid, lo, hi)
        default = np.tile(np.geomspace(max(lo, b.grid[0]), min(hi, b.grid[-1]), N_REFINE), (b.n_scenarios, 1))
        refine = b.sample(f"{self.key}:omega", default, upper=hi)
        for i in range(b.n_scenarios):
            w = ca.vertcat(ca.DM(fixed), refine[i, :].T).T
            re, im = b.map("H_qly").map(w.numel())(w, b.Kp, b.Kd, b.wc, b.loads[i], b.d_l)
            b.add(f"{self.key}[{i}]", -im / ca.sqrt(re * re + im * im) - level, 0.0, math.inf)

    def view(self, spec: Any, design: Any, loads: tuple[Any, ...]) -> tuple[GoalView, ...]:
        from ..loop.responses import response_function

        w = in_band(np.geomspace(1e-1, 1e6, 1400), *self.band)
        curves = tuple(Curve(load_label(ld), w, port_cosine(response_function(spec, "H_qly", design, ld)(w)))
                       for ld in loads)
        return (GoalView(f"goal_{self.key}", "interaction port: cos(arg Z_p), >= 0 where passive",
                         "frequency [rad/s]", "cos(arg Z_p) [-]", curves,
                         Curve("limit", w, np.full(w.size, self.level)), "min"),)

    def exchange(self, x: ExchangeContext) -> None:
        if self.key not in x.violated:
            return
        refine = np.array(x.samples[f"{self.key}:omega"], dtype=float)
        for i, load in enumerate(x.loads):
            where = passivity(x.spec, x.design, load, self.band).worst_omega
            if self.band[0] < where < self.band[1]:
                refine[i] = moved(refine[i], where, self.band[1])
        x.move(f"{self.key}:omega", refine)
