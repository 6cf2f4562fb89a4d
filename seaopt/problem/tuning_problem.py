"""The frozen :class:`TuningProblem` and its parts (:class:`Bounds`, :class:`Objective`, :class:`Grid`).

Every field is checked where it is made: a value outside its range (docs/ranges.md) or a size over
its budget (:mod:`seaopt.problem.budgets`) is a :class:`~seaopt.errors.ValidationError` naming the field, a
wrong type a ``TypeError``. Problem files: :mod:`seaopt.problem`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ValidationError
from ..goals.requirements import Requirements
from ..loop.controller import KD_MAX, KP_MAX, WC_MAX, WC_MIN, QFilter, check_proper
from ..loop.measured import MeasuredPlant
from ..loop.model import Load, ParamRange, SEAParams, check_load_friction, lumped_actuator, short
from ..loop.responses import LoopSpec
from .budgets import (
    DAMPING_RATIO,
    GRID_OMEGA,
    INTEGERS,
    LOOP_DELAY,
    MAX_GRID_POINTS,
    MAX_LOAD_POINTS,
    MAX_LOADS,
    REFINEMENT,
    WEIGHT,
    estimate_text,
    integer_in,
    over_limit,
    shown,
)
from .uncertainty import Uncertainty

__all__ = ["Bounds", "Objective", "Grid", "TuningProblem", "OBJECTIVE_KINDS", "MARGINS"]


def _check_interval(name: str, pair: Any, lower: ParamRange, upper: ParamRange, why: str) -> None:
    if not isinstance(pair, (tuple, list)) or len(pair) != 2:
        raise ValidationError(f"`bounds.{name}` must be a pair (lower, upper), got {shown(pair)}")
    lo, hi = pair
    lower.check("bounds", f"{name}[0]", lo, why)
    upper.check("bounds", f"{name}[1]", hi, why)
    if not lo < hi:
        span = f"each {lower}" if lower == upper else f"lower {lower}, upper {upper}"
        raise ValidationError(f"`bounds.{name}` must have lower < upper ({span}), got [{lo!r}, {hi!r}]")


@dataclass(frozen=True, kw_only=True)
class Bounds:
    """Box bounds on the tunables, each inside its :class:`~seaopt.loop.controller.Design` range.

    Parameters
    ----------
    Kp : tuple of float
        ``(lower, upper)`` [-], ``0 <= lower < upper <= 1e3``.
    Kd : tuple of float
        ``(lower, upper)`` [s], ``0 <= lower < upper <= 10``.
    wc : tuple of float
        ``(lower, upper)`` [rad/s], ``0 <= lower < upper``, ``1 <= upper <= 1e6``: ``tune`` searches
        ``w_c`` in ``[max(lower, 1e-3 upper), upper]``, which must lie in ``design.wc``'s
        ``[1e-3, 1e6]``.
    """

    Kp: tuple[float, float] = (0.0, 20.0)
    Kd: tuple[float, float] = (0.0, 0.2)
    wc: tuple[float, float] = (0.0, 1500.0)

    def __post_init__(self) -> None:
        kp, kd = ParamRange(0.0, KP_MAX, "-"), ParamRange(0.0, KD_MAX, "s")
        _check_interval("Kp", self.Kp, kp, kp, "the range of design.Kp")
        _check_interval("Kd", self.Kd, kd, kd, "the range of design.Kd")
        _check_interval(
            "wc", self.wc, ParamRange(0.0, WC_MAX, "rad/s"), ParamRange(1e3 * WC_MIN, WC_MAX, "rad/s"),
            f"design.wc is in [{short(WC_MIN)}, {short(WC_MAX)}] rad/s and tune searches "
            "from max(lower, 1e-3 upper)",
        )


#: what ``tune`` may minimise (``objective.kind``)
OBJECTIVE_KINDS = ("report", "soft", "margin", "iae")
#: the goals ``kind = "margin"`` may maximise
MARGINS = ("phase_margin_deg", "delay_margin_s", "gain_margin_db", "disk_margin_min")


@dataclass(frozen=True, kw_only=True)
class Objective:
    """What ``tune`` minimises.

    ``kind = "report"``: report eq. 14 ``w / omega_b + (1 - w) / omega_0dB`` at ``design_load``;
    ``"soft"``: the worst normalised value of the soft goals (``soft = [...]`` in
    ``[requirements]``) subject to the hard ones, systune's form (the default when soft goals are
    given); ``"margin"``: maximise the goal ``margin`` names (it becomes the only soft goal, its
    level the reference); ``"iae"``: minimise the IAE of the reference step (``iae_max`` soft).

    Parameters
    ----------
    weight : float
        ``w`` [-], in [0, 1].
    design_load : Load
        The load the objective is evaluated at (a problem file requires one of its loads).
    kind : {"report", "soft", "margin", "iae"}
        See above.
    margin : str or None
        With ``kind = "margin"``: one of :data:`MARGINS`.
    """

    weight: float = 0.5
    design_load: Load = field(default_factory=lambda: Load(I_l=0.04))
    kind: str = "report"
    margin: str | None = None

    def __post_init__(self) -> None:
        WEIGHT.check("objective", "weight", self.weight)
        if not isinstance(self.design_load, Load):
            raise TypeError(f"`objective.design_load` must be a Load, got {type(self.design_load).__name__}")
        if self.kind not in OBJECTIVE_KINDS:
            raise ValidationError(f"`objective.kind` must be one of {', '.join(OBJECTIVE_KINDS)}, "
                                  f"got {shown(self.kind)}")
        if (self.kind == "margin") != (self.margin is not None) or (
                self.margin is not None and self.margin not in MARGINS):
            raise ValidationError(f"`objective.margin` must be one of {', '.join(MARGINS)} with "
                                  f"kind = 'margin' (and only then), got {shown(self.margin)}")

    def soft_keys(self) -> tuple[str, ...] | None:
        """The soft goals this kind makes (``None``: the problem's own)."""
        if self.kind == "margin":
            return (str(self.margin),)
        return ("iae_max",) if self.kind == "iae" else None


@dataclass(frozen=True, kw_only=True)
class Grid:
    """Log frequency grid of the optimiser's sampled requirements.

    Parameters
    ----------
    omega_min, omega_max : float
        Range [rad/s], ``omega_min < omega_max``, both in [1e-3, 1e7] (the exact metrics' range).
    points : int
        Number of points, in [10, 80000]: a problem file allows at most :data:`MAX_GRID_POINTS`
        (5000); the library accepts :data:`REFINEMENT` times that for ``tune``'s grid doublings.
    """

    omega_min: float = 1.0
    omega_max: float = 1e5
    points: int = 200

    def __post_init__(self) -> None:
        GRID_OMEGA.check("grid", "omega_min", self.omega_min)
        GRID_OMEGA.check("grid", "omega_max", self.omega_max)
        if not self.omega_min < self.omega_max:
            raise ValidationError(
                f"`grid` must have omega_min < omega_max, got {self.omega_min!r} >= {self.omega_max!r}"
            )
        hi = REFINEMENT * MAX_GRID_POINTS
        why = estimate_text(1, self.points) if over_limit(self.points, hi) else ""
        integer_in("grid", "points", self.points, 10, hi, why)



@dataclass(frozen=True, kw_only=True)
class TuningProblem:
    """Everything that defines a tuning problem (formulation.md section 5).

    Parameters
    ----------
    name : str
        Problem name.
    plant : SEAParams
        The lumped-gearbox plant (every field in its range, docs/ranges.md).
    loads : tuple of Load
        1 to :data:`MAX_LOADS` (200) different load scenarios; a positive ``d_l`` must keep each
        load's friction time constant ``(I_l + I_m) / d_l`` within 1000 s.
    filt : QFilter
        Shape of the DOB filter ``Q``.
    damping_ratio : float
        Damping of the rule ``K_d(K_p)`` [-], in (0, 1).
    damping_fit_degree : int
        Degree of the rule's polynomial fit, in [0, 20].
    loop_delay_s : float
        Loop delay [s], in [0, 0.1].
    requirements : Requirements
        The goals.
    bounds : Bounds
        Box bounds of the tunables.
    objective : Objective
        Weight and design load (which may lie outside ``loads`` here; a problem file requires it
        to be one of them).
    grid : Grid
        The optimiser's frequency grid; ``len(loads) * plants * grid.points`` at most
        ``REFINEMENT * MAX_LOAD_POINTS`` (a problem file: :data:`MAX_LOAD_POINTS`), with ``plants``
        the nominal one and the variants of ``uncertainty``.
    uncertainty : Uncertainty
        Plant variants tuned and checked beside the nominal plant, and a box to search.
    measured : MeasuredPlant or None
        Measured responses of the plant, one per load of ``loads`` (:mod:`seaopt.loop.measured`):
        the frequency-response goals see the data, ``plant`` stays the DOB's model and stands for
        the plant where data cannot (poles, DC values, step responses, ``H_qly``).

    Raises
    ------
    TypeError
        If a field has the wrong type.
    ValidationError
        If a value is out of range or a size over its budget.
    """

    name: str = "problem"
    plant: SEAParams
    loads: tuple[Load, ...]
    filt: QFilter = field(default_factory=QFilter)
    damping_ratio: float = 0.875
    damping_fit_degree: int = 8
    loop_delay_s: float = 0.0
    requirements: Requirements = field(default_factory=Requirements)
    bounds: Bounds = field(default_factory=Bounds)
    objective: Objective = field(default_factory=Objective)
    grid: Grid = field(default_factory=Grid)
    uncertainty: Uncertainty = field(default_factory=Uncertainty)
    measured: MeasuredPlant | None = None

    def __post_init__(self) -> None:
        self._check_types()
        self._check_measured()
        self._objective_goals()
        if not self.loads:
            raise ValidationError("`loads` must hold at least one load inertia")
        if len(self.loads) > MAX_LOADS:
            raise ValidationError(
                f"`loads` must hold at most {MAX_LOADS} load scenarios, got {len(self.loads)} "
                f"({estimate_text(len(self.loads), self.grid.points)})"
            )
        seen: set[Load] = set()
        for load in self.loads:
            if load in seen:  # the NLP would carry the same scenario twice
                raise ValidationError(f"`loads` must be different from each other, got {load} twice")
            seen.add(load)
            check_load_friction(self.plant, load)
            for i, variant in enumerate(self.uncertainty.variants):  # an override may change I_m
                check_load_friction(variant.plant, load, f"loads (with uncertainty.variant[{i}])")
        check_load_friction(self.plant, self.objective.design_load, "objective.design_load")
        plants = 1 + len(self.uncertainty.variants)
        size, hi = len(self.loads) * plants * self.grid.points, REFINEMENT * MAX_LOAD_POINTS
        if size > hi:
            raise ValidationError(
                f"`loads` x plants x `grid.points` must be at most {hi}, got {size} "
                f"({estimate_text(len(self.loads) * plants, self.grid.points)})"
            )
        self.uncertainty.check_plant(self.plant)
        ratio = self.damping_ratio
        number = not isinstance(ratio, bool) and isinstance(ratio, (*INTEGERS, float, np.floating))
        if not (number and 0.0 < ratio < 1.0):
            raise ValidationError(
                f"`controller.damping_ratio` must be a number {DAMPING_RATIO}, got {shown(ratio)}"
            )
        integer_in("controller", "damping_fit_degree", self.damping_fit_degree, 0, 20)
        check_proper(self.filt, lumped_actuator(self.plant))
        LOOP_DELAY.check("controller", "loop_delay_s", self.loop_delay_s)
        for goal in self.requirements:
            goal.validate(self.loads)

    def _objective_goals(self) -> None:
        """Make the objective's goals soft, and the objective soft where soft goals are given."""
        req, obj = self.requirements, self.objective
        keys = obj.soft_keys()
        if keys is not None:
            active = set(req.active())
            if not set(keys) <= active:
                raise ValidationError(f"`objective.kind` = {obj.kind!r} needs `requirements.{keys[0]}` "
                                      "(its level is the reference)")
            if req.soft and set(req.soft) != set(keys):
                raise ValidationError(f"`objective.kind` = {obj.kind!r} makes `{keys[0]}` the only soft "
                                      f"goal; `requirements.soft` names {', '.join(req.soft)}")
            object.__setattr__(self, "requirements", req.replace(soft=list(keys)))
        elif req.soft and obj.kind == "report":
            object.__setattr__(self, "objective", dataclasses.replace(obj, kind="soft"))
        elif obj.kind == "soft" and not req.soft:
            raise ValidationError("`objective.kind` = 'soft' needs soft goals: `requirements.soft` = [...]")

    def _check_types(self) -> None:
        # a wrong type would otherwise end in an AttributeError deep inside the checks below
        if isinstance(self.loads, list):
            object.__setattr__(self, "loads", tuple(self.loads))
        expected: dict[str, type] = {
            "name": str, "plant": SEAParams, "loads": tuple, "filt": QFilter, "requirements": Requirements,
            "bounds": Bounds, "objective": Objective, "grid": Grid, "uncertainty": Uncertainty,
        }
        for name, kind in expected.items():
            value = getattr(self, name)
            if not isinstance(value, kind):
                raise TypeError(
                    f"`TuningProblem.{name}` must be a {kind.__name__}, got {type(value).__name__}")
        for load in self.loads:
            if not isinstance(load, Load):
                raise TypeError(f"`TuningProblem.loads` must hold Load objects, got {type(load).__name__}")

    def _check_measured(self) -> None:
        m = self.measured
        if m is None:
            return
        if not isinstance(m, MeasuredPlant):
            raise TypeError(f"`TuningProblem.measured` must be a MeasuredPlant, got {type(m).__name__}")
        for load in self.loads:
            if m.index(load.I_l) is None or load.d_l != m.d_l:
                listed = ", ".join(f"{v:.6g}" for v in m.inertias)
                raise ValidationError(f"`loads`: every load needs a measured response in `plant.frf` "
                                      f"(measured I_l: {listed} kg m^2, d_l = {m.d_l:g}), got I_l = "
                                      f"{load.I_l:.6g}, d_l = {load.d_l:g}")
        matched = {m.index(load.I_l) for load in self.loads}
        unused = [v for i, v in enumerate(m.inertias) if i not in matched]
        if unused:
            raise ValidationError(f"`loads` must list every load of `plant.frf` (or be left out), "
                                  f"missing {unused[0]:.6g} kg m^2")

    def spec(self) -> LoopSpec:
        """Loop structure: the plant (measured, or the lumped model), the lumped model in the DOB."""
        act = lumped_actuator(self.plant)
        return LoopSpec(act, act, self.filt, self.loop_delay_s, self.measured)

    def variant_specs(self) -> tuple[LoopSpec, ...]:
        """The loop of every plant variant (the same controller and DOB model, another plant)."""
        nominal = self.spec()
        return tuple(v.spec(nominal) for v in self.uncertainty.variants)
