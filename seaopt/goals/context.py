"""What a goal's hooks are given: one context per evaluator.

:class:`Scenario` (exact metrics of one design at one load), :class:`RowBuilder` (the CasADi
NLP under construction, with named variables, parameters and rows), :class:`StartContext` (a
start design) and :class:`ExchangeContext` (a solve and its exact check). The gridded guess's
context, :class:`seaopt.goals.batch.GuessBatch`, and the python-control one,
:class:`seaopt.goals.control.ControlScenario`, live beside the routes they use.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from ..loop.controller import Design
from ..loop.metrics import LoopCrossings, ScenarioMetrics
from ..loop.model import Load
from ..loop.responses import LoopSpec
from ..loop.responses_cx import casadi_dc_value, casadi_map
from .sampling import Samples, bands

__all__ = ["Scenario", "RowBuilder", "Block", "ExchangeContext", "StartContext"]


@dataclass(frozen=True)
class Scenario:
    """One design at one load with its exact metrics (:func:`seaopt.loop.metrics.scenario_metrics`)."""

    spec: LoopSpec
    design: Design
    load: Load
    metrics: ScenarioMetrics


@dataclass(frozen=True)
class StartContext:
    """A start design with its exact crossings: per scenario and at the design load.

    The start rules read crossings (:class:`~seaopt.loop.metrics.LoopCrossings`); a soft goal's
    exact value at the start is read once, into ``soft``.
    """

    design: Design
    scenarios: tuple[LoopCrossings, ...]
    design_point: LoopCrossings
    #: the worst normalised value of the soft goals at the design (the start of ``t``)
    soft: float = 1.0
    #: the same design on each plant variant (``scenarios`` there are the variant's)
    variants: tuple[StartContext, ...] = ()
    #: the problem's levels by goal key (a start rule's reference, e.g. the settling time's)
    levels: Mapping[str, float] = field(default_factory=dict)


@dataclass
class Block:
    """A named block of decision variables, parameters or rows of the NLP (``index``: where it sits)."""

    name: str
    expr: ca.SX
    lo: np.ndarray
    hi: np.ndarray
    index: slice = field(default_factory=lambda: slice(0, 0))
    start: Callable[[StartContext], np.ndarray] | None = None
    default: np.ndarray | None = None
    upper: float = math.inf
    #: a variable's sample block: when the exchange moves it, the variable restarts at its log
    follows: str | None = None


#: designs ``(K_p, K_d [s], w_c [rad/s])`` at which :meth:`RowBuilder.fixed_dc` compares DC values
DC_PROBES = ((0.137, 3.1e-4, 2.3), (0.93, 0.0071, 41.0), (4.4, 0.023, 540.0), (17.0, 0.11, 3300.0),
             (63.0, 0.57, 1.9e4), (2.6, 2.9, 0.61))


class RowBuilder:
    """The CasADi NLP under construction: named variables, parameters and rows.

    Goals add to it through :meth:`variable`, :meth:`parameter`, :meth:`sample`,
    :meth:`level` and :meth:`add`; shared pieces (the last gain crossover of each
    scenario) are made once on first use. Bound rules (:meth:`on_bounds`) run at every
    solve, so levels and loads stay parameters.

    Parameters
    ----------
    spec : LoopSpec
        The loop.
    n_scenarios : int
        Number of loads.
    d_l : float
        Load viscous friction of every scenario [N m s/rad].
    grid : numpy.ndarray
        The problem's log grid [rad/s] for sampled bounds.
    Kp, Kd, wc : casadi.SX
        The symbolic design (``Kd`` is an expression of ``Kp`` in mode ``"rule"``).
    fit : callable or None
        The damping-rule fit ``K_p -> K_d`` in mode ``"rule"``.

    Attributes
    ----------
    plant : int
        0 for the nominal plant (the objective's), ``i`` for the ``i``-th plant variant
        (:meth:`for_plant`).
    prefix : str
        What this builder puts before every name it registers (``""``, or ``"plant<i>/"``).
    """

    def __init__(self, spec: LoopSpec, n_scenarios: int, d_l: float, grid: np.ndarray,
                 Kp: ca.SX, Kd: ca.SX, wc: ca.SX, fit: Callable[[Any], Any] | None) -> None:
        self.spec, self.n_scenarios, self.d_l, self.grid = spec, n_scenarios, d_l, grid
        self.Kp, self.Kd, self.wc, self.fit = Kp, Kd, wc, fit
        self.plant, self.prefix = 0, ""
        self.variables: list[Block] = []
        self.parameters: list[Block] = []
        self.rows: list[Block] = []
        self.bound_rules: list[Callable[[Any, np.ndarray, np.ndarray], None]] = []
        #: variable block -> goal key whose bound rule moves its bounds (for the multipliers)
        self.bound_owners: dict[str, str] = {}
        self.row_rules: list[Callable[[Any, np.ndarray], None]] = []
        self.certificates: list[Callable[[Any], str | None]] = []
        self.state: dict[str, Any] = {}
        self._root_state = self.state  # where the soft bound lives (the nominal builder's state)
        self._levels: dict[str, ca.SX] = {}
        #: the goal whose rows are being added (set by the NLP around each :meth:`Goal.rows`)
        self.current: Any = None
        self._maps: dict[tuple[str, bool], ca.Function] = {}
        self.bands = bands(grid.size)
        self.loads = self.parameter("I_l", n_scenarios)

    def for_plant(self, spec: LoopSpec, plant: int) -> RowBuilder:
        """A builder of the same NLP whose goals see the loop ``spec`` (plant variant ``plant``).

        It shares the design, the loads, the levels, the soft bound and every list of blocks and
        rules with this builder, prefixes every name it registers with ``"plant<i>/"`` and keeps its
        own maps and :attr:`state`. The nominal plant's bound rules and certificates stay the
        nominal plant's: a variant's :meth:`on_bounds` and :meth:`on_certificate` do nothing (the
        bounds tighten the objective's crossing or the nominal effort; a proof on a variant is not
        attempted).
        """
        sub = RowBuilder(spec, self.n_scenarios, self.d_l, self.grid, self.Kp, self.Kd, self.wc, self.fit)
        sub.plant, sub.prefix = plant, f"plant{plant}/"
        sub.variables, sub.parameters, sub.rows = self.variables, self.parameters, self.rows
        sub.bound_owners, sub.row_rules, sub._levels = self.bound_owners, self.row_rules, self._levels
        sub.loads, sub._root_state = self.loads, self._root_state  # its own ``I_l`` was never shared
        return sub

    # ------------------------------------------------------------------ registration
    def variable(self, name: str, n: int, lo: float, hi: float,
                 start: Callable[[StartContext], np.ndarray], follows: str | None = None) -> ca.SX:
        """A block of ``n`` decision variables in ``[lo, hi]``, started by ``start``.

        A variant's ``start`` is given the variant's context (:attr:`StartContext.variants`).
        ``follows``: a :meth:`sample` of ``n`` entries; a re-solve after an exchange that moved it
        starts these variables at the log of its entries (e.g. a log time the exchange put on an
        exact peak), instead of where the last solve left them.
        """
        x = ca.SX.sym(self.prefix + name, n)
        plant = self.plant
        begin = start if plant == 0 else (lambda s: start(s.variants[plant - 1]))
        self.variables.append(Block(self.prefix + name, x, np.full(n, lo), np.full(n, hi), start=begin,
                                    follows=None if follows is None else self.prefix + follows))
        return x

    def parameter(self, name: str, n: int | tuple[int, int]) -> ca.SX:
        """A parameter block (values from the problem at every solve)."""
        p = ca.SX.sym(self.prefix + name, *((n,) if isinstance(n, int) else n))
        self.parameters.append(Block(self.prefix + name, p, np.zeros(0), np.zeros(0)))
        return p

    def sample(self, name: str, default: np.ndarray, upper: float = math.inf,
               start: Callable[[StartContext], np.ndarray] | None = None) -> ca.SX:
        """Movable sample positions: a parameter with a default (:class:`~seaopt.goals.sampling.Samples`).

        ``start``: the sample's values at a start design (the first solve's, instead of the
        default; :meth:`seaopt.tuning.nlp.TuningNLP.start_samples`), of the default's shape.
        """
        default = np.asarray(default, dtype=float)
        name = self.prefix + name
        p = ca.SX.sym(name, *default.shape) if default.ndim == 2 else ca.SX.sym(name, default.size)
        plant = self.plant
        begin = start if start is None or plant == 0 else (lambda s: start(s.variants[plant - 1]))
        self.parameters.append(Block(name, p, np.zeros(0), np.zeros(0), start=begin, default=default,
                                     upper=upper))
        return p

    def level(self, goal: Any) -> ca.SX:
        """The backed-off level of ``goal`` as a parameter; for a soft goal relaxed by :meth:`soft_bound`.

        One parameter per goal, shared by every plant.
        """
        if goal.key not in self._levels:
            p = ca.SX.sym(f"level:{goal.key}", 1)
            self.parameters.append(Block(f"level:{goal.key}", p, np.zeros(0), np.zeros(0)))
            self._levels[goal.key] = p
        level = self._levels[goal.key]
        return goal.relaxed(level, self.soft_bound()) if goal.soft else level

    def soft_bound(self) -> ca.SX:
        """``t``, the bound on every soft goal's normalised value (the soft objective minimises it)."""
        root = self._root_state
        if "soft:t" not in root:
            root["soft:t"] = ca.SX.sym("soft:t", 1)
            self.variables.append(Block("soft:t", root["soft:t"], np.full(1, 1e-6), np.full(1, 1e6),
                                        start=lambda s: np.array([s.soft])))
        return root["soft:t"]

    def add(self, name: str, expr: ca.SX, lo: float, hi: float) -> slice:
        """Rows ``lo <= expr <= hi``; returns where they sit in ``g``."""
        expr = ca.vec(expr)
        start = sum(b.expr.numel() for b in self.rows)
        index = slice(start, start + expr.numel())
        self.rows.append(Block(self.prefix + name, expr, np.full(expr.numel(), lo), np.full(expr.numel(), hi),
                               index=index))
        return index

    def on_bounds(self, rule: Callable[[Any, np.ndarray, np.ndarray], None], owner: str,
                  variable: str) -> None:
        """``rule(problem, lbx, ubx)`` tightens the bounds of ``variable`` at every solve (in place).

        ``owner`` (a goal key) is credited with that variable's bound multiplier.
        """
        if self.plant or (self.current is not None and self.current.soft):
            return  # an exact bound of a soft goal would make it hard; a variant's: see for_plant
        self.bound_rules.append(rule)
        self.bound_owners[variable] = owner

    def on_rows(self, rule: Callable[[Any, np.ndarray], None]) -> None:
        """``rule(problem, lbg)`` changes row lower bounds at every solve (in place)."""
        self.row_rules.append(rule)

    def on_certificate(self, rule: Callable[[Any], str | None]) -> None:
        """``rule(problem)``: a message when an exact bound proves the problem infeasible, else None."""
        if self.plant or (self.current is not None and self.current.soft):
            return  # a soft goal cannot make the problem infeasible; a variant's: see for_plant
        self.certificates.append(rule)

    def multipliers(self, lam_g: np.ndarray, lam_x: np.ndarray) -> dict[str, float]:
        """The largest ``|lambda|`` of each row block, and of each owned bound as ``"<owner>:bound"``."""
        lam, lam_b = np.abs(np.ravel(lam_g)), np.abs(np.ravel(lam_x))
        out = {blk.name: float(np.max(lam[blk.index], initial=0.0)) for blk in self.rows}
        for variable, owner in self.bound_owners.items():
            out[f"{owner}:bound"] = float(np.max(lam_b[self.x_index(variable)], initial=0.0))
        return out

    def x_index(self, name: str) -> slice:
        """Where the variable block ``name`` sits in ``x`` (after :meth:`layout`)."""
        return next(b.index for b in self.variables if b.name == self.prefix + name)

    def layout(self) -> None:
        """Fix the positions of the variable and parameter blocks (in registration order)."""
        for blocks in (self.variables, self.parameters):
            at = 0
            for b in blocks:
                b.index = slice(at, at + b.expr.numel())
                at += b.expr.numel()

    # ------------------------------------------------------------------ the maps
    def map(self, name: str, nominal: bool = False) -> ca.Function:
        """The CasADi map ``(omega, Kp, Kd, wc, I_l, d_l) -> (re, im)``, built once."""
        if (name, nominal) not in self._maps:
            self._maps[(name, nominal)] = casadi_map(self.spec, name, nominal=nominal)
        return self._maps[(name, nominal)]

    def mag2(self, name: str, omega: Any, I_l: Any, nominal: bool = False) -> ca.SX:
        """``|H(j omega)|^2`` on a row of frequencies."""
        w = ca.vec(omega).T
        re, im = self.map(name, nominal).map(w.numel())(w, self.Kp, self.Kd, self.wc, I_l, self.d_l)
        return re * re + im * im

    def value(self, name: str, omega: Any, I_l: Any) -> tuple[ca.SX, ca.SX]:
        """``(Re H, Im H)`` at one frequency."""
        re, im = self.map(name)(omega, self.Kp, self.Kd, self.wc, I_l, self.d_l)
        return re, im

    def dc(self, name: str, I_l: Any) -> ca.SX:
        """Exact symbolic DC limit of a map."""
        key = f"dc:{name}"
        if key not in self.state:
            self.state[key] = casadi_dc_value(self.spec, name, d_l=self.d_l)
        return self.state[key](self.Kp, self.Kd, self.wc, I_l)

    def fixed_dc(self, name: str) -> Callable[[float], float | None]:
        """The DC limit of a map at a load inertia ``I_l`` when no design moves it, else ``None``.

        The DC value is a rational function of ``K_p, K_d, w_c``; it counts as fixed when it does
        not depend on them symbolically, or when it takes one value (to 1e-12, relative) at
        :data:`DC_PROBES` spread over the design ranges: a non-constant rational function of the
        low degree of these loops does not do that. A peak goal below such a value is infeasible
        whatever the design (a certificate).
        """
        self.dc(name, self.loads[0])  # builds the function once
        fn = self.state[f"dc:{name}"]

        known: dict[float, float | None] = {}  # certificates ask at every solve: once per inertia

        def value(inertia: float) -> float | None:
            if inertia not in known:
                values = np.array([float(fn(kp, kd, wc, inertia)) for kp, kd, wc in DC_PROBES])
                spread = float(np.max(values) - np.min(values))
                scale = max(float(np.max(np.abs(values))), 1e-300)
                fixed = bool(np.all(np.isfinite(values))) and spread <= 1e-12 * scale
                known[inertia] = float(values[0]) if fixed else None
            return known[inertia]

        return value

    # ------------------------------------------------------------------ shared pieces
    def last_gain_crossover(self) -> ca.SX:
        """``log omega_g`` per scenario: the last gain crossover, ``|L| <= 1`` on a band above it."""
        if "log_omega_g" not in self.state:
            lwg = self.variable("log_omega_g", self.n_scenarios, math.log(1e-2), math.log(1e7),
                                start=_last_crossovers)
            for i in range(self.n_scenarios):
                wg = ca.exp(lwg[i])
                self.add(f"gain_crossover[{i}]", self.mag2("L", wg, self.loads[i]) - 1.0, 0.0, 0.0)
                self.add(f"gain_crossover_band[{i}]", self.mag2("L", wg * self.bands[1], self.loads[i]) - 1.0,
                         -math.inf, 0.0)
            self.state["log_omega_g"] = lwg
        return self.state["log_omega_g"]


def _last_crossovers(s: StartContext) -> np.ndarray:
    return np.log([m.crossovers[-1].omega if m.crossovers else 1.0 for m in s.scenarios])


@dataclass
class ExchangeContext:
    """A solve and its exact check, for goals that move samples (:meth:`seaopt.goals.base.Goal.exchange`).

    Attributes
    ----------
    spec : LoopSpec
        The loop.
    design : Design
        The solved design.
    loads : tuple of Load
        The problem's loads, in order.
    design_load : Load
        The objective's load.
    scenarios : tuple of ScenarioMetrics
        Exact metrics per load.
    violated : tuple of str
        Keys of the goals the exact check rejects.
    samples : Samples
        The samples of the solve (every name filled in); goals replace entries.
    state : dict
        The NLP builder's per-goal state (e.g. whether a bound is exact).
    plant : int
        0: the nominal plant; ``i``: the ``i``-th variant (``spec`` and ``scenarios`` are its own,
        the objective's design load has no special rows there).
    """

    spec: LoopSpec
    design: Design
    loads: tuple[Load, ...]
    design_load: Load
    scenarios: tuple[ScenarioMetrics, ...]
    violated: tuple[str, ...]
    samples: Samples
    state: dict[str, Any]
    plant: int = 0

    def move(self, name: str, value: np.ndarray) -> None:
        """Replace the samples ``name``."""
        self.samples = self.samples.replace(name, value)
