"""Independent cross-check of the exact metrics through python-control.

Each metric of :mod:`seaopt.loop.metrics` is recomputed from the block-diagram
systems of :mod:`seaopt.loop.systems` with python-control's own routines:

============================  =================================================
metric                        python-control route
============================  =================================================
phase / delay / gain margin   ``stability_margins(L, returnall=True)`` (all
                              crossovers as polynomial roots); DM = min lag / w
bandwidth, DC gain            first gain crossover of ``sqrt(2) H_ry / H_ry(0)`` by
                              ``stability_margins``; ``H_ry(0)`` by Richardson
                              extrapolation of ``Re H_ry(j eps)``, eps = 1e-5
                              (``dcgain`` needs a nonsingular ``A``, which the
                              free load's origin mode denies)
transparency crossover        dense log grid (20 points per 1 %) of the
                              block-diagram response, interpolated
nominal effort, peaks         ``norm(sys, "inf", method="scipy")`` and the
                              maximum over the same dense grid (formulation.md
                              section 7: slycot's linfnorm is not trusted)
stability                     eigenvalues of the interconnection's A matrix
                              (with a loop delay: of the loop with an order-8
                              Pade block; only the verdict is compared)
============================  =================================================

With a loop delay the block diagram carries a Pade approximation of it
(:data:`seaopt.loop.systems.PADE_ORDER`) while seaopt's own metrics use the exact
factor; the Pade error stays below 1e-7 (relative) up to ``omega T = 5``.

A metric agrees when ``|seaopt - control| <= rtol * max(|seaopt|, |control|) +
atol``; the tolerances below are what the independent routes can resolve.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import control as ct
import numpy as np

from .loop.controller import Design
from .loop.metrics import ScenarioMetrics
from .loop.model import Load
from .loop.responses import LoopSpec
from .loop.systems import (
    channel_response,
    closed_loop,
    closed_loop_poles,
    loop_gain_system,
    map_response_function,
)

__all__ = ["Comparison", "CrossCheck", "cross_check", "TOLERANCES"]

#: metric -> (rtol, atol) of agreement between the two routes
TOLERANCES: dict[str, tuple[float, float]] = {
    "phase_margin_deg": (1e-6, 1e-6),
    "delay_margin_s": (1e-6, 1e-12),
    "gain_margin_db": (1e-6, 1e-6),
    "dc_gain": (1e-9, 1e-11),
    "bandwidth": (1e-6, 0.0),
    "w0db": (1e-5, 0.0),
    # scipy's Hamiltonian bisection stops at a relative tolerance of 1e-6 (~1e-5 dB)
    "effort_nominal_db": (0.0, 2e-5),
    "spectral_abscissa": (1e-6, 1e-6),
    "stable": (0.0, 0.0),
}

RANGE = (1e-3, 1e7)
DENSE = np.geomspace(*RANGE, 20001)
#: points per chunk when only the first crossing on DENSE is wanted
DENSE_CHUNK = 2000
#: frequency [rad/s] of the DC estimate: Re H(j eps) = H(0) + O(eps^2) for a real-rational H,
#: and Richardson's (4 Re H(j eps) - Re H(2 j eps)) / 3 = H(0) + O(eps^4)
EPS_DC = 1e-5


@dataclass(frozen=True)
class Comparison:
    """One metric computed two ways."""

    metric: str
    I_l: float
    seaopt: float
    control: float
    discrepancy: float
    tolerance: float
    agrees: bool


@dataclass(frozen=True)
class CrossCheck:
    """Verdict of the python-control cross-check over every scenario.

    Attributes
    ----------
    agrees : bool
        Every comparison is within tolerance.
    max_discrepancy : float
        Largest ``discrepancy / tolerance`` ratio (<= 1 when all agree).
    comparisons : tuple of Comparison
        Every metric of every scenario.
    """

    agrees: bool
    max_discrepancy: float
    comparisons: tuple[Comparison, ...]

    @property
    def disagreements(self) -> tuple[Comparison, ...]:
        """The comparisons outside tolerance."""
        return tuple(c for c in self.comparisons if not c.agrees)


def _compare(metric: str, I_l: float, ours: float, theirs: float) -> Comparison:
    rtol, atol = TOLERANCES[metric]
    if math.isinf(ours) or math.isinf(theirs) or math.isnan(ours) or math.isnan(theirs):
        same = (ours == theirs) or (math.isnan(ours) and math.isnan(theirs))
        return Comparison(metric, I_l, ours, theirs, 0.0 if same else math.inf, atol, same)
    tol = rtol * max(abs(ours), abs(theirs)) + atol
    gap = abs(ours - theirs)
    return Comparison(metric, I_l, ours, theirs, gap, tol, gap <= tol)


def _in_range(w: np.ndarray) -> np.ndarray:
    # python-control's polynomial route also reports the exact cancellation at s = 0 of a free
    # load as a "crossover" near 1e-14 rad/s; seaopt searches [1e-3, 1e7] rad/s, so compare there
    return (w >= RANGE[0]) & (w <= RANGE[1])


def _margins(L: ct.StateSpace) -> tuple[float, float, float]:
    """Min PM [deg], min DM [s] and the gain margin [dB] closest to 0 dB of ``L``."""
    gm, pm, _, wpc, wgc, _ = (np.atleast_1d(v) for v in ct.stability_margins(L, returnall=True))
    keep = _in_range(wgc)
    pm, wgc = pm[keep], wgc[keep]
    gm = gm[_in_range(wpc)] if gm.size == wpc.size else gm
    pm_min = float(np.min(np.abs(pm))) if pm.size else math.inf
    # python-control's pm is the phase above -180 deg; the lag a delay must add is pm mod 360
    dm = float(np.min(np.radians(np.mod(pm, 360.0)) / wgc)) if pm.size else math.inf
    gm_db = 20.0 * np.log10(gm)  # python-control reports the factor 1 / |L| at each phase crossover
    gm_best = float(gm_db[np.argmin(np.abs(gm_db))]) if gm_db.size else math.inf
    return pm_min, dm, gm_best


def _first_crossing_of(sys: ct.StateSpace, level: float) -> float:
    """Smallest ``w`` in range with ``|sys(jw)| = level``, as a gain crossover of ``sys / level``."""
    _, _, _, _, wgc, _ = (np.atleast_1d(v) for v in ct.stability_margins(sys * (1.0 / level), returnall=True))
    wgc = wgc[_in_range(wgc)]
    return float(np.min(wgc)) if wgc.size else math.nan


def _first_dense_crossing(mag: Callable[[np.ndarray], np.ndarray], level: float) -> float:
    """First crossing of ``mag = level`` on :data:`DENSE`, interpolated in log-log.

    :data:`DENSE` is evaluated in chunks from its low end and the scan stops at the first
    sign change: the result is that of the whole grid, at a fraction of its cost.
    """
    lw = np.log(DENSE)
    for start in range(0, DENSE.size - 1, DENSE_CHUNK):
        stop = min(start + DENSE_CHUNK + 1, DENSE.size)  # one point of overlap with the next chunk
        g = np.log(mag(DENSE[start:stop])) - math.log(level)
        idx = np.flatnonzero(np.sign(g[:-1]) != np.sign(g[1:]))
        if idx.size:
            i = idx[0]
            a, b = lw[start + i], lw[start + i + 1]
            return math.exp(a - g[i] * (b - a) / (g[i + 1] - g[i]))
    return math.nan


def _hinf(sys: ct.StateSpace, out: str, inp: str) -> float:
    """H-infinity norm by scipy's route and the dense grid; the larger (both are lower bounds)."""
    siso = sys[sys.output_labels.index(out), sys.input_labels.index(inp)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        value = float(ct.norm(siso, "inf", method="scipy"))
    grid = float(np.max(np.abs(channel_response(sys, out, inp, DENSE))))
    return max(value, grid)


def _scenario(
    spec: LoopSpec, design: Design, load: Load, m: ScenarioMetrics, effort: float, w0: float
) -> list[Comparison]:
    """Every metric of one scenario through python-control.

    ``effort`` (the nominal effort [dB]) and ``w0`` (the transparency crossover [rad/s]) do not
    depend on the load, so :func:`cross_check` computes them once for all scenarios.
    """
    I_l = load.I_l
    out = []
    pm, dm, gm = _margins(loop_gain_system(spec, design, load))
    out += [_compare("phase_margin_deg", I_l, m.phase_margin_deg, pm),
            _compare("delay_margin_s", I_l, m.delay_margin_s, dm),
            _compare("gain_margin_db", I_l, m.gain_margin_db, gm)]
    # dcgain/bandwidth of python-control need a nonsingular A, which the free load's origin mode
    # denies whenever minreal keeps it (it does when d_gl > 0); use the limit and margins instead
    cl = closed_loop(spec, design, load)
    re = channel_response(cl, "y", "r", np.array([EPS_DC, 2.0 * EPS_DC])).real
    dc = float((4.0 * re[0] - re[1]) / 3.0)  # Richardson: the O(eps^2) term cancels
    out.append(_compare("dc_gain", I_l, m.dc_gain, dc))
    level = abs(dc) / math.sqrt(2.0)
    if abs(dc) <= 1e-9:
        bw = math.nan
    elif spec.delay > 0.0:  # the polynomial margin route is ill-conditioned with the Pade block
        bw = _first_dense_crossing(lambda w: np.abs(channel_response(cl, "y", "r", w)), level)
    else:
        bw = _first_crossing_of(cl[0, 0], level)
    out.append(_compare("bandwidth", I_l, m.bandwidth, bw))
    out.append(_compare("w0db", I_l, m.w0db, w0))
    out.append(_compare("effort_nominal_db", I_l, m.effort_nominal_db, effort))
    poles = closed_loop_poles(spec, design, load)
    scale = max(float(np.max(np.abs(poles))), 1.0)
    rest = poles[np.abs(poles) > 1e-9 * scale]
    n_origin = poles.size - rest.size
    abscissa = float(np.max(rest.real))
    stable = abscissa < 0.0 and n_origin == (1 if load.d_l == 0.0 and spec.filt.active else 0)
    if spec.delay == 0.0:  # with a delay seaopt reports the delay-free poles; Pade adds its own
        out.append(_compare("spectral_abscissa", I_l, m.stability.spectral_abscissa, abscissa))
    out.append(_compare("stable", I_l, float(m.stable), float(stable)))
    return out


def cross_check(
    spec: LoopSpec, design: Design, loads: tuple[Load, ...], metrics: tuple[ScenarioMetrics, ...]
) -> CrossCheck:
    """Recompute ``metrics`` (one per load) through python-control and compare.

    Examples
    --------
    >>> from seaopt.loop.model import TABLE1, Load, lumped_actuator
    >>> from seaopt.loop.controller import BUTTERWORTH2
    >>> from seaopt.loop.metrics import scenario_metrics
    >>> from seaopt.references import PREVIOUS_DESIGN
    >>> act = lumped_actuator(TABLE1)
    >>> spec = LoopSpec(act, act, BUTTERWORTH2)
    >>> loads = (Load(I_l=0.04),)
    >>> m = tuple(scenario_metrics(spec, PREVIOUS_DESIGN, ld) for ld in loads)
    >>> cross_check(spec, PREVIOUS_DESIGN, loads, m).agrees
    True
    """
    comps: list[Comparison] = []
    # the nominal loop has no load, and H_qly is the load-locked actuator's: one computation each
    # serves every scenario
    effort = 20.0 * math.log10(_hinf(closed_loop(spec, design, None), "u", "r"))
    qly = map_response_function(spec, "H_qly", design, loads[0])  # any load: H_qly ignores it
    w0 = _first_dense_crossing(lambda w: np.abs(qly(w)), 1.0)
    for load, m in zip(loads, metrics, strict=True):
        comps += _scenario(spec, design, load, m, effort, w0)
    ratio = max(
        (c.discrepancy / c.tolerance if c.tolerance > 0 else (0.0 if c.agrees else math.inf)) for c in comps
    )
    return CrossCheck(agrees=all(c.agrees for c in comps), max_discrepancy=ratio, comparisons=tuple(comps))
