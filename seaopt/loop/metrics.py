"""Exact metrics of one design in one load scenario (formulation.md section 4).

"Exact" means: crossings are bracketed on a dense log grid and then
root-found with Brent's method in ``log omega`` (never read off a grid
point), DC values are limits (:func:`seaopt.loop.responses.dc_value`), peaks are
refined by a bounded scalar search around the best grid point, and stability
comes from the roots of the closed-loop characteristic polynomial.

Grid caveat: two crossings within one grid cell (1.2 % in frequency by
default) leave no sign change on the grid; :func:`crossings` refines every
local minimum of ``|g|`` that has none and brackets the pair when one is
there. Only a function that crosses a level and back *twice* within two grid
cells could still escape; :mod:`seaopt.check` cross-checks every metric with
python-control, whose margin routine finds all crossings as polynomial roots,
and flags any disagreement.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .characteristic import characteristic_polynomial
from .controller import Design
from .model import Load
from .responses import LoopSpec, dc_value, grid_responses, response_function
from .sampled import db, expected_origin_poles

__all__ = [
    "MetricGrid",
    "Crossover",
    "Stability",
    "ScenarioMetrics",
    "crossings",
    "peak",
    "stability",
    "margins",
    "bandwidth",
    "transparency_crossover",
    "scenario_metrics",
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


Response = Callable[[np.ndarray], np.ndarray]


def crossings(g: Callable[[np.ndarray], np.ndarray], omega: np.ndarray,
              values: np.ndarray | None = None) -> list[float]:
    """Every sign change of the real function ``g`` on ``omega``, root-found in ``log omega``.

    Sign changes between neighbouring grid points are bracketed directly. A pair of
    crossings that fits between grid points (a shallow dip of ``|H|`` through a level,
    say) leaves no sign change on the grid, so every grid point where ``|g|`` has a
    local minimum without a sign change beside it, and where the parabola through it
    and its neighbours comes within half of its value of zero, is refined by a bounded
    search; if ``g`` changes sign there, both crossings are bracketed on either side
    of that extremum. Exact zeros on grid points count once. Returned in increasing order.
    ``values``: ``g(omega)`` when the caller has it already.
    """
    from scipy.optimize import minimize_scalar

    values = g(omega) if values is None else values
    logw = np.log(omega)

    def h(x: float) -> float:
        return float(g(np.array([math.exp(x)]))[0])

    out = [float(w) for w in omega[values == 0.0]]
    brackets = [(logw[i], logw[i + 1]) for i in np.flatnonzero(values[:-1] * values[1:] < 0.0)]
    mag, sign = np.abs(values), np.sign(values)
    hidden = ((mag[1:-1] < mag[:-2]) & (mag[1:-1] <= mag[2:])
              & (sign[:-2] == sign[1:-1]) & (sign[1:-1] == sign[2:]) & (sign[1:-1] != 0.0))
    for j in np.flatnonzero(hidden) + 1:
        s = float(sign[j])
        y0, y1, y2 = s * values[j - 1], s * values[j], s * values[j + 1]
        curv, slope = 0.5 * (y0 + y2) - y1, 0.5 * (y2 - y0)
        if not curv > 0.0 or y1 - slope * slope / (4.0 * curv) > 0.5 * y1:
            continue  # the parabola through the three samples stays well clear of zero
        res = minimize_scalar(lambda x, s=s: s * h(x), bounds=(logw[j - 1], logw[j + 1]), method="bounded",
                              options={"xatol": 1e-12})
        if res.fun < 0.0:  # g crosses zero and back between logw[j - 1] and logw[j + 1]
            brackets += [(logw[j - 1], float(res.x)), (float(res.x), logw[j + 1])]
    out += [_root(h, lo, hi) for lo, hi in brackets]
    return sorted(out)


def _root(h: Callable[[float], float], lo: float, hi: float) -> float:
    """The crossing in ``[lo, hi]`` (log frequency) as a frequency [rad/s].

    The bracket comes from vectorised values; a one-frequency call of the same map may round
    differently, so where it sees no sign change the crossing is within rounding of an end:
    the end with the smaller ``|h|`` is returned instead of letting Brent's method fail.
    """
    from scipy.optimize import brentq

    a, b = h(lo), h(hi)
    if a == 0.0 or b == 0.0 or (a > 0.0) == (b > 0.0):
        return math.exp(lo if abs(a) <= abs(b) else hi)
    return math.exp(brentq(h, lo, hi, xtol=1e-13, rtol=1e-13))


def peak(h: Response, omega: np.ndarray, dc: float, at_infinity: bool = False,
         values: np.ndarray | None = None) -> tuple[float, float]:
    """Supremum of ``|h(jw)|`` over ``w >= 0``: ``(value, omega_at_peak)``.

    The grid maximum is refined by a bounded search between its neighbours;
    the DC limit ``dc`` counts too (frequency 0), and with ``at_infinity`` (a
    continuous-time map; a sampled one is periodic) so does the value at
    :data:`OMEGA_INF` (returned as ``omega = inf``): a map that is largest at DC or
    approaches its supremum as ``w -> inf`` (the nominal effort tends to
    ``lambda + K_p`` from below) is not under-estimated. ``values``: ``h(omega)`` when the
    caller has it already.
    """
    from scipy.optimize import minimize_scalar

    mag = np.abs(h(omega) if values is None else values)
    i = int(np.argmax(mag))
    best, where = float(mag[i]), float(omega[i])
    if 0 < i < len(omega) - 1:
        res = minimize_scalar(
            lambda x: -float(np.abs(h(np.array([math.exp(x)])))[0]),
            bounds=(math.log(omega[i - 1]), math.log(omega[i + 1])),
            method="bounded",
            options={"xatol": 1e-12},
        )
        if -res.fun > best:
            best, where = float(-res.fun), math.exp(res.x)
    if abs(dc) >= best:
        best, where = abs(dc), 0.0
    at_inf = float(np.abs(h(np.array([OMEGA_INF])))[0]) if at_infinity else -math.inf
    if at_inf > best:
        return at_inf, math.inf
    return best, where


#: frequency [rad/s] standing for ``w -> inf`` in :func:`peak`: far above any mode of an actuator loop,
#: where a proper rational map is at its limit to ~1e-10 (relative) and float64 still holds its powers
OMEGA_INF = 1e12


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


def margins(
    L: Response, omega: np.ndarray, values: np.ndarray | None = None
) -> tuple[tuple[Crossover, ...], tuple[tuple[float, float], ...]]:
    """Gain crossovers (with PM and DM) and phase crossovers ``(omega, gm_db)`` of ``L``.

    ``values``: ``L(omega)`` when the caller has it already.
    """
    on_grid = L(omega) if values is None else values
    gains = crossings(lambda w: np.abs(L(w)) ** 2 - 1.0, omega, np.abs(on_grid) ** 2 - 1.0)
    cross = []
    for w in gains:
        theta = float(np.angle(L(np.array([w]))[0]))
        lag = (theta + math.pi) % (2.0 * math.pi)
        cross.append(Crossover(w, math.degrees(math.pi - abs(theta)), lag / w))
    phases = []
    for w in crossings(lambda w: L(w).imag, omega, on_grid.imag):
        value = L(np.array([w]))[0]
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
    found = crossings(lambda w: np.abs(H_ry(w)) ** 2 - level, omega,
                      None if values is None else np.abs(values) ** 2 - level)
    return found[0] if found else math.nan


def transparency_crossover(H_qly: Response, omega: np.ndarray, values: np.ndarray | None = None) -> float:
    """Smallest ``w > 0`` with ``|H_qly(jw)| = 1`` [rad/s]; nan if none.

    ``values``: ``H_qly(omega)`` when the caller has it already.
    """
    found = crossings(lambda w: np.abs(H_qly(w)) ** 2 - 1.0, omega,
                      None if values is None else np.abs(values) ** 2 - 1.0)
    return found[0] if found else math.nan


def objective_value(weight: float, omega_b: float, omega_0db: float) -> float:
    """Report eq. 14: ``w / omega_b + (1 - w) / omega_0dB`` [s/rad]."""
    return weight / omega_b + (1.0 - weight) / omega_0db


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
    spec: LoopSpec, design: Design, load: Load, weight: float = 0.5, grid: MetricGrid | None = None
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
    """
    omega = (grid or MetricGrid()).omega()
    names = ("H_ry", "H_dy", "H_ny", "H_ru", "H_qly", "L")
    resp = {n: _response(spec, n, design, load) for n in names}
    on = grid_responses(spec, names, design, omega, load)  # one evaluation of the factors for all
    dc = {n: dc_value(spec, n, design, load) for n in ("H_ry", "H_dy", "H_ny", "H_ru")}
    cross, phase_cross = margins(resp["L"], omega, on["L"])
    w_b = bandwidth(resp["H_ry"], dc["H_ry"], omega, on["H_ry"])
    w_0 = transparency_crossover(resp["H_qly"], omega, on["H_qly"])
    gm = min((g for _, g in phase_cross), key=abs, default=math.inf)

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
        effort_nominal_db=nominal_effort_db(spec, design, omega),
        effort_loaded_db=float(db(effort_loaded)),
        peak_ry_db=float(db(sup("H_ry"))),
        peak_dy_db=float(db(sup("H_dy"))),
        peak_ny_db=float(db(sup("H_ny"))),
        objective=objective_value(weight, w_b, w_0),
        crossovers=cross,
        phase_crossovers=phase_cross,
    )
