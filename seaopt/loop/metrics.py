"""Exact metrics of one design in one load scenario (formulation.md section 4).

"Exact" means: crossings are bracketed on a dense log grid and then
root-found with Brent's method in ``log omega`` (never read off a grid
point), DC values are limits (:func:`seaopt.loop.responses.dc_value`), peaks are
refined by a bounded scalar search around the best grid point, and stability
comes from the roots of the closed-loop characteristic polynomial.

Grid caveat: two crossings within one grid cell (1.2 % in frequency by
default) leave no sign change on the grid; :func:`seaopt.loop.refine.crossings` refines every
local minimum of ``|g|`` that has none and brackets the pair when one is
there. Only a function that crosses a level and back *twice* within two grid
cells could still escape; :mod:`seaopt.check` cross-checks every metric with
python-control, whose margin routine finds all crossings as polynomial roots,
and flags any disagreement.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .characteristic import characteristic_polynomial
from .controller import Design
from .model import Load
from .refine import Response, at, crossings, peak
from .responses import LoopSpec, dc_value, dc_values, grid_responses, response_function
from .sampled import db, expected_origin_poles

__all__ = [
    "MetricGrid",
    "Crossover",
    "Stability",
    "ScenarioMetrics",
    "stability",
    "margins",
    "power_excess",
    "bandwidth",
    "transparency_crossover",
    "scenario_metrics",
    "load_metrics",
    "LoopCrossings",
    "loop_crossings",
    "nominal_effort_db",
    "objective_value",
]


@dataclass(frozen=True, kw_only=True)
class MetricGrid:
    """Log grid used to bracket crossings and peaks.

    Parameters
    ----------
    omega_min, omega_max : float
        Range [rad/s]; wide enough that no crossing lies outside it.
    per_decade : int
        Points per decade (200 gives a 1.2 % step).
    """

    omega_min: float = 1e-3
    omega_max: float = 1e7
    per_decade: int = 200

    def omega(self) -> np.ndarray:
        """The grid [rad/s]."""
        decades = math.log10(self.omega_max / self.omega_min)
        return np.logspace(
            math.log10(self.omega_min), math.log10(self.omega_max), int(decades * self.per_decade) + 1
        )


@dataclass(frozen=True)
class Stability:
    """Closed-loop poles of one scenario and the verdict.

    Attributes
    ----------
    stable : bool
        Every pole other than an explained origin mode has ``Re < 0``.
    origin_mode : bool
        One pole sits exactly at ``s = 0``: the DOB integrator cancelling a
        free load's zero (formulation.md section 3); marginal, not unstable.
    poles : tuple of complex
        All closed-loop poles [rad/s].
    spectral_abscissa : float
        Largest real part over the poles other than the origin mode [rad/s].
    """

    stable: bool
    origin_mode: bool
    poles: tuple[complex, ...]
    spectral_abscissa: float


def stability(spec: LoopSpec, design: Design, load: Load | None) -> Stability:
    """Stability from the characteristic polynomial (plant with ``s`` cancelled).

    With a loop delay ``T > 0`` the loop is stable exactly when the delay-free loop
    is stable and its delay margin exceeds ``T``: as the delay grows from 0, closed-loop
    poles reach the imaginary axis first at a gain crossover, at ``T = DM`` (``L`` is
    strictly proper, so no neutral roots). The poles reported are the delay-free ones.
    """
    chi = characteristic_polynomial(spec, design, load)
    at_origin = int(np.flatnonzero(chi[::-1])[0])  # exact zeros: see responses.dc_value
    rest = np.roots(chi[: len(chi) - at_origin])
    # the origin mode is the DOB integrator cancelling the free load's zero: no DOB, no mode
    expected = expected_origin_poles(load, spec.filt.active)
    explained = at_origin == expected
    abscissa = float(np.max(rest.real)) if rest.size else -math.inf
    poles = tuple(complex(p) for p in np.concatenate([rest, np.zeros(at_origin)]))
    stable = bool(explained and abscissa < 0.0)
    if stable and spec.delay > 0.0:
        free = dataclasses.replace(spec, delay=0.0)
        cross, _ = margins(_response(free, "L", design, load), MetricGrid().omega())
        stable = min((c.dm_s for c in cross), default=math.inf) > spec.delay
    return Stability(
        stable=stable,
        origin_mode=at_origin == 1 and expected == 1,
        poles=poles,
        spectral_abscissa=abscissa,
    )


@dataclass(frozen=True)
class Crossover:
    """One gain crossover of the loop gain: frequency [rad/s], phase margin [deg], delay margin [s]."""

    omega: float
    pm_deg: float
    dm_s: float


def power_excess(h: Response, level: float) -> Response:
    """``|h|^2 - level`` of an array or of one frequency (``m * m``, the bits of numpy's ``** 2``).

    What :func:`seaopt.loop.refine.crossings` root-finds for a level crossing of ``|h|``.
    """
    def g(w: Any) -> Any:
        m = abs(h(w))
        return m * m - level
    return g


def margins(
    L: Response, omega: np.ndarray, values: np.ndarray | None = None
) -> tuple[tuple[Crossover, ...], tuple[tuple[float, float], ...]]:
    """Gain crossovers (with PM and DM) and phase crossovers ``(omega, gm_db)`` of ``L``.

    ``values``: ``L(omega)`` when the caller has it already.
    """
    on_grid = L(omega) if values is None else values
    gains = crossings(power_excess(L, 1.0), omega, np.abs(on_grid) ** 2 - 1.0)
    cross = []
    for w in gains:
        theta = float(np.angle(at(L, w)))
        lag = (theta + math.pi) % (2.0 * math.pi)
        cross.append(Crossover(w, math.degrees(math.pi - abs(theta)), lag / w))
    phases = []
    for w in crossings(lambda w: L(w).imag, omega, on_grid.imag):
        value = at(L, w)
        if value.real < 0.0:
            phases.append((w, -20.0 * math.log10(abs(value))))
    return tuple(cross), tuple(phases)


def bandwidth(H_ry: Response, dc: float, omega: np.ndarray, values: np.ndarray | None = None) -> float:
    """Smallest ``w > 0`` with ``|H_ry(jw)| = |H_ry(0)| / sqrt(2)`` [rad/s]; nan if none.

    ``values``: ``H_ry(omega)`` when the caller has it already.
    """
    if not math.isfinite(dc) or dc == 0.0:
        return math.nan
    level = 0.5 * dc * dc
    found = crossings(power_excess(H_ry, level), omega,
                      None if values is None else np.abs(values) ** 2 - level)
    return found[0] if found else math.nan


def transparency_crossover(H_qly: Response, omega: np.ndarray, values: np.ndarray | None = None) -> float:
    """Smallest ``w > 0`` with ``|H_qly(jw)| = 1`` [rad/s]; nan if none.

    ``values``: ``H_qly(omega)`` when the caller has it already.
    """
    found = crossings(power_excess(H_qly, 1.0), omega,
                      None if values is None else np.abs(values) ** 2 - 1.0)
    return found[0] if found else math.nan


def objective_value(weight: float, omega_b: float, omega_0db: float) -> float:
    """Report eq. 14: ``w / omega_b + (1 - w) / omega_0dB`` [s/rad]."""
    return weight / omega_b + (1.0 - weight) / omega_0db


@dataclass(frozen=True)
class LoopCrossings:
    """The crossings of one design at one load: what a start of the NLP reads (no peaks, no poles).

    The fields of :class:`ScenarioMetrics` of the same names, computed the same way.
    """

    I_l: float
    d_l: float
    dc_gain: float
    bandwidth: float
    w0db: float
    crossovers: tuple[Crossover, ...]
    phase_crossovers: tuple[tuple[float, float], ...]

    @classmethod
    def of(cls, m: ScenarioMetrics) -> LoopCrossings:
        """The crossings of full metrics ``m``."""
        return cls(m.I_l, m.d_l, m.dc_gain, m.bandwidth, m.w0db, m.crossovers, m.phase_crossovers)


def loop_crossings(spec: LoopSpec, design: Design, load: Load,
                   grid: MetricGrid | None = None) -> LoopCrossings:
    """:class:`LoopCrossings` of ``design`` at ``load``: half the work of :func:`scenario_metrics`."""
    omega = (grid or MetricGrid()).omega()
    names = ("H_ry", "H_qly", "L")
    resp = {n: _response(spec, n, design, load) for n in names}
    return _crossings(load, omega, resp, grid_responses(spec, names, design, omega, load),
                      dc_value(spec, "H_ry", design, load))


def _crossings(load: Load, omega: np.ndarray, resp: dict[str, Response], on: dict[str, np.ndarray],
               dc_ry: float) -> LoopCrossings:
    cross, phase_cross = margins(resp["L"], omega, on["L"])
    return LoopCrossings(
        I_l=load.I_l, d_l=load.d_l, dc_gain=dc_ry,
        bandwidth=bandwidth(resp["H_ry"], dc_ry, omega, on["H_ry"]),
        w0db=transparency_crossover(resp["H_qly"], omega, on["H_qly"]),
        crossovers=cross, phase_crossovers=phase_cross,
    )


@dataclass(frozen=True)
class ScenarioMetrics:
    """Exact metrics of one design in one load scenario.

    Frequencies in rad/s, margins in deg / s / dB, norms in dB. ``nan`` marks
    a metric that does not exist (e.g. no crossing in the grid range).
    """

    I_l: float
    d_l: float
    stability: Stability
    dc_gain: float
    bandwidth: float
    w0db: float
    phase_margin_deg: float
    delay_margin_s: float
    gain_margin_db: float
    effort_nominal_db: float
    effort_loaded_db: float
    peak_ry_db: float
    peak_dy_db: float
    peak_ny_db: float
    objective: float
    crossovers: tuple[Crossover, ...] = field(default=())
    phase_crossovers: tuple[tuple[float, float], ...] = field(default=())

    @property
    def stable(self) -> bool:
        """Closed-loop stable (see :class:`Stability`)."""
        return self.stability.stable


def _response(spec: LoopSpec, name: str, design: Design, load: Load | None) -> Response:
    return response_function(spec, name, design, load)


def nominal_effort_db(spec: LoopSpec, design: Design, omega: np.ndarray | None = None) -> float:
    """Exact nominal effort ``||H_ru^n||_inf`` [dB] (the nominal loop has no load and no DOB action).

    ``omega``: bracketing grid [rad/s] (default :class:`MetricGrid`).
    """
    omega = MetricGrid().omega() if omega is None else omega
    h = _response(spec, "H_ru", design, None)
    return float(db(peak(h, omega, dc_value(spec, "H_ru", design, None), at_infinity=True)[0]))


def scenario_metrics(
    spec: LoopSpec, design: Design, load: Load, weight: float = 0.5, grid: MetricGrid | None = None,
    effort_nominal_db: float | None = None,
) -> ScenarioMetrics:
    """All exact metrics of ``design`` at ``load``.

    Parameters
    ----------
    spec : LoopSpec
        Loop structure.
    design : Design
        Tunables.
    load : Load
        Scenario.
    weight : float
        Objective weight ``w`` of report eq. 14.
    grid : MetricGrid, optional
        Bracketing grid (default :class:`MetricGrid`).
    effort_nominal_db : float, optional
        :func:`nominal_effort_db` of ``design`` on ``grid`` when the caller has it (it does not
        depend on the load; :func:`load_metrics` computes it once for all loads).
    """
    omega = (grid or MetricGrid()).omega()
    names = ("H_ry", "H_dy", "H_ny", "H_ru", "H_qly", "L")
    resp = {n: _response(spec, n, design, load) for n in names}
    on = grid_responses(spec, names, design, omega, load)  # one evaluation of the factors for all
    dc = dc_values(spec, ("H_ry", "H_dy", "H_ny", "H_ru"), design, load)
    if effort_nominal_db is None:
        effort_nominal_db = nominal_effort_db(spec, design, omega)
    c = _crossings(load, omega, resp, on, dc["H_ry"])
    cross, w_b, w_0 = c.crossovers, c.bandwidth, c.w0db
    gm = min((g for _, g in c.phase_crossovers), key=abs, default=math.inf)

    def sup(name: str) -> float:
        return peak(resp[name], omega, dc[name], True, on[name])[0]

    effort_loaded = math.inf if math.isinf(dc["H_ru"]) else sup("H_ru")
    return ScenarioMetrics(
        I_l=load.I_l,
        d_l=load.d_l,
        stability=stability(spec, design, load),
        dc_gain=dc["H_ry"],
        bandwidth=w_b,
        w0db=w_0,
        phase_margin_deg=min((c.pm_deg for c in cross), default=math.inf),
        delay_margin_s=min((c.dm_s for c in cross), default=math.inf),
        gain_margin_db=gm,
        effort_nominal_db=effort_nominal_db,
        effort_loaded_db=float(db(effort_loaded)),
        peak_ry_db=float(db(sup("H_ry"))),
        peak_dy_db=float(db(sup("H_dy"))),
        peak_ny_db=float(db(sup("H_ny"))),
        objective=objective_value(weight, w_b, w_0),
        crossovers=cross,
        phase_crossovers=c.phase_crossovers,
    )


def load_metrics(spec: LoopSpec, design: Design, loads: Sequence[Load], weight: float = 0.5,
                 grid: MetricGrid | None = None) -> tuple[ScenarioMetrics, ...]:
    """:func:`scenario_metrics` of ``design`` at every load, in order (the nominal effort computed once)."""
    if not loads:
        return ()
    effort = nominal_effort_db(spec, design, (grid or MetricGrid()).omega())
    return tuple(scenario_metrics(spec, design, ld, weight, grid, effort) for ld in loads)
