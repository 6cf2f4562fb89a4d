"""The python-control route: the independent evaluator of every goal's cross-check.

Each value here is recomputed from the block-diagram systems of
:mod:`seaopt.loop.systems` with python-control's own routines, never from the closed
forms of :mod:`seaopt.loop.responses`:

- margins: ``stability_margins(L, returnall=True)`` (every crossover as a polynomial
  root); the delay margin is the least lag over the gain crossovers divided by the frequency;
- H-infinity norms: the maximum of a refined scan, certified by one Hamiltonian test, else
  also ``norm(sys, "inf", method="scipy")`` and the larger of the two (:func:`hinf_norm`;
  slycot's linfnorm is not trusted);
- DC values: Richardson extrapolation of ``Re H(j eps)`` (``dcgain`` needs a nonsingular
  ``A``, which the free load's origin mode denies);
- first crossings: the first sign change on the scan, root-found on the response.

Scans locate on :func:`seaopt.loop.statespace.modal_response` (the eigenvectors of ``A``, ten times
faster than a solve per point) and refine and report on the solves of
:func:`seaopt.loop.statespace.state_space_response`; a crossing the modal scan places is kept only
when the solves confirm its sign change.

The block diagrams are wired once per plant and load and closed per design
(:mod:`seaopt.loop.diagram`); a :class:`ControlScenario` takes the store that keeps them.

With a loop delay the block diagram carries a Pade approximation of it
(:data:`seaopt.loop.systems.PADE_ORDER`); its error stays below 1e-7 (relative) up to
``omega T = 5``.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from ..loop.controller import Design
from ..loop.model import Load
from ..loop.responses import LoopSpec
from ..loop.sampled import first_crossings

if TYPE_CHECKING:  # python-control (and with it scipy.signal and matplotlib) loads where it is used
    import control as ct

    from ..loop.diagram import Diagrams

__all__ = ["ControlScenario", "RANGE", "DENSE", "EPS_DC", "first_dense_crossing", "hinf_norm", "peak_of",
           "refined_max", "map_peak"]

RANGE = (1e-3, 1e7)
#: the python-control route's scan: 400 points per decade (a ratio of 1.0058 between neighbours).
#: Every value taken on it is refined between the neighbours of its grid point (a bounded search
#: or Brent's method on the response itself), so the spacing limits only how narrow a peak or a
#: dip below a level can be and still be seen; one missed makes the two routes disagree (the
#: check fails), it never makes them agree
DENSE = np.geomspace(*RANGE, 4001)
#: points per chunk (one decade) when only the first crossing on DENSE is wanted
DENSE_CHUNK = 400
#: frequency [rad/s] of the DC estimate: Re H(j eps) = H(0) + O(eps^2) for a real-rational H,
#: and Richardson's (4 Re H(j eps) - Re H(2 j eps)) / 3 = H(0) + O(eps^4)
EPS_DC = 1e-5


def _in_range(w: np.ndarray) -> np.ndarray:
    # python-control's polynomial route also reports the exact cancellation at s = 0 of a free
    # load as a "crossover" near 1e-14 rad/s; seaopt searches [1e-3, 1e7] rad/s, so compare there
    return (w >= RANGE[0]) & (w <= RANGE[1])


def first_dense_crossing(mag: Callable[[np.ndarray], np.ndarray], level: float,
                         locate: Callable[[np.ndarray], np.ndarray] | None = None) -> float:
    """First crossing of ``mag = level`` on :data:`DENSE`, root-found between its grid points.

    The first sign change on the grid is refined by Brent's method on ``mag`` itself: log-log
    interpolation alone is off by up to ~1e-6 (relative) where ``|H|`` bends near the crossing,
    as much as the cross-check's tolerance. ``locate`` (a fast approximation of ``mag``, e.g. by
    :func:`seaopt.loop.statespace.modal_response`) scans the whole grid at once; the sign change it
    finds is kept only when ``mag`` confirms it, else (and without ``locate``) ``mag`` itself is
    scanned in chunks from the grid's low end, stopping at the first sign change.
    """
    if locate is not None:
        found = float(first_crossings(DENSE, locate(DENSE), level))
        k = int(np.searchsorted(DENSE, found)) if math.isfinite(found) else 0
        if 0 < k < DENSE.size:
            bracket = _bracket(mag, level, DENSE[k - 1], DENSE[k])
            if bracket is not None:
                return bracket
    for start in range(0, DENSE.size - 1, DENSE_CHUNK):
        stop = min(start + DENSE_CHUNK + 1, DENSE.size)  # one point of overlap with the next chunk
        w = DENSE[start:stop]
        found = float(first_crossings(w, mag(w), level))
        if math.isnan(found):
            continue
        k = int(np.searchsorted(w, found))
        bracket = _bracket(mag, level, w[max(k - 1, 0)], w[min(k, w.size - 1)])
        return found if bracket is None else bracket
    return math.nan


def _bracket(mag: Callable[[np.ndarray], np.ndarray], level: float, a: float, b: float) -> float | None:
    """The root of ``mag = level`` in ``[a, b]`` [rad/s] by Brent's method, or ``None`` if no sign change."""
    from scipy.optimize import brentq

    def excess(x: float) -> float:
        return float(np.log(mag(np.array([math.exp(x)]))[0] / level))

    if not (a < b and excess(math.log(a)) * excess(math.log(b)) < 0.0):
        return None
    return math.exp(brentq(excess, math.log(a), math.log(b), xtol=1e-14, rtol=1e-14))


#: relative margin above the refined scan's maximum at which the Hamiltonian test certifies it
HINF_CERTIFY_RTOL = 1e-6
#: an eigenvalue of the Hamiltonian counts as on the imaginary axis within this (relative) distance
IMAGINARY_RTOL = 1e-8


def hinf_norm(sys: ct.StateSpace, out: str, inp: str) -> float:
    """H-infinity norm of one channel: the refined scan's maximum, certified or raised.

    The scan's maximum ``g`` (:data:`DENSE`, refined) is a lower bound. For ``gamma > |D|`` and
    ``A`` without imaginary-axis eigenvalues, ``||G||_inf >= gamma`` exactly when the Hamiltonian
    matrix of ``G`` at ``gamma`` has an eigenvalue on the imaginary axis (the test python-control's
    ``norm(method="scipy")`` bisects on). One test at ``gamma = g (1 + 1e-6)`` finding none shows
    ``g <= ||G||_inf < gamma``, and ``g`` is returned; otherwise (a peak the scan missed, or a mode
    on the axis) python-control's bisection runs and the larger of the two is returned.
    """
    import control as ct

    from ..loop.systems import channel_response, modal_response

    siso = sys[sys.output_labels.index(out), sys.input_labels.index(inp)]
    grid = refined_max(lambda w: np.abs(channel_response(sys, out, inp, w)), DENSE,
                       locate=lambda w: np.abs(modal_response(sys, 1j * w, (out, inp))))
    if _below(siso, grid * (1.0 + HINF_CERTIFY_RTOL)):
        return grid
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        value = float(ct.norm(siso, "inf", method="scipy"))
    return max(value, grid)


def _below(siso: ct.StateSpace, gamma: float) -> bool:
    """``||siso||_inf < gamma`` shown by the Hamiltonian test (``False``: not shown)."""
    A, B, C, D = (np.asarray(M, dtype=float) for M in (siso.A, siso.B, siso.C, siso.D))
    if not A.size or not math.isfinite(gamma) or gamma <= abs(float(D[0, 0])):
        return False
    modes = np.linalg.eigvals(A)
    if np.any(np.abs(modes.real) <= IMAGINARY_RTOL * max(1.0, float(np.max(np.abs(modes))))):
        return False  # a mode on the axis: the test does not apply
    r = gamma * gamma - float(D[0, 0]) ** 2
    Ad = A + (B @ D.T @ C) / r
    H = np.block([[Ad, (B @ B.T) / r], [-C.T @ (np.eye(1) + (D @ D.T) / r) @ C, -Ad.T]])
    lam = np.linalg.eigvals(H)
    return not bool(np.any(np.abs(lam.real) <= IMAGINARY_RTOL * np.maximum(1.0, np.abs(lam))))


class ControlScenario:
    """One design at one load through python-control; systems and margins built once, on demand.

    Parameters
    ----------
    spec : LoopSpec
        The loop.
    design : Design
        The design.
    load : Load
        The scenario.
    shared : dict
        Values that do not depend on the load (e.g. the nominal loop's norms), shared by the
        scenarios of one design.
    diagrams : Diagrams, optional
        The open block diagrams kept between designs (:mod:`seaopt.loop.diagram`); default: a new
        store for this scenario.
    """

    def __init__(self, spec: LoopSpec, design: Design, load: Load, shared: dict[str, Any],
                 diagrams: Diagrams | None = None) -> None:
        self.spec, self.design, self.load, self.shared = spec, design, load, shared
        self._diagrams = diagrams
        self._cache: dict[str, Any] = {}

    @property
    def diagrams(self) -> Diagrams:
        """Where this scenario's open block diagrams are kept."""
        if self._diagrams is None:
            from ..loop.diagram import Diagrams

            self._diagrams = Diagrams()
        return self._diagrams

    def cached(self, key: str, make: Callable[[], Any], shared: bool = False) -> Any:
        """``make()``, computed once per scenario and then recalled by ``key``.

        Goals use it for what they build from python-control (e.g. a step response) so that
        several goals of one scenario share it.

        Parameters
        ----------
        key : str
            Names the value; one key, one value (prefix it with what it is, e.g. ``"step:H_ry"``).
        make : callable
            Builds the value on first use.
        shared : bool
            Store it with the values shared by every scenario of the design (for values that
            do not depend on the load), not with this scenario's own.

        Returns
        -------
        object
            The stored value.
        """
        store = self.shared if shared else self._cache
        if key not in store:
            store[key] = make()
        return store[key]

    def closed_loop(self) -> ct.StateSpace:
        """The loaded closed loop, inputs ``(r, d, n, n_dot)``, outputs ``(y, u)``."""
        from ..loop.systems import closed_loop

        return self.cached("closed_loop",
                           lambda: closed_loop(self.spec, self.design, self.load, self.diagrams))

    def margins(self) -> tuple[float, float, float]:
        """Min PM [deg], min DM [s] and the gain margin [dB] closest to 0 dB of ``L``."""
        return self.cached("margins", self._margins)

    def _margins(self) -> tuple[float, float, float]:
        import control as ct

        from ..loop.measured_systems import loop_gain

        L = loop_gain(self.spec, self.design, self.load, self.diagrams)  # measured plant: an FRD of the data
        with np.errstate(all="ignore"):  # its polynomial route can overflow for high orders: then the
            margins = ct.stability_margins(L, returnall=True)  # values disagree and the check says so
        gm, pm, _, wpc, wgc, _ = (np.atleast_1d(v) for v in margins)
        keep = _in_range(wgc)
        pm, wgc = pm[keep], wgc[keep]
        gm = gm[_in_range(wpc)] if gm.size == wpc.size else gm
        pm_min = float(np.min(np.abs(pm))) if pm.size else math.inf
        # python-control's pm is the phase above -180 deg; the lag a delay must add is pm mod 360
        dm = float(np.min(np.radians(np.mod(pm, 360.0)) / wgc)) if pm.size else math.inf
        gm_db = 20.0 * np.log10(gm)  # python-control reports the factor 1 / |L| at each phase crossover
        gm_best = float(gm_db[np.argmin(np.abs(gm_db))]) if gm_db.size else math.inf
        return pm_min, dm, gm_best

    def dc(self, out: str = "y", inp: str = "r") -> float:
        """DC value of a closed-loop channel by Richardson extrapolation of ``Re H(j eps)``."""
        from ..loop.systems import channel_response

        def make() -> float:
            re = channel_response(self.closed_loop(), out, inp, np.array([EPS_DC, 2.0 * EPS_DC])).real
            return float((4.0 * re[0] - re[1]) / 3.0)  # Richardson: the O(eps^2) term cancels
        return self.cached(f"dc:{out}/{inp}", make)

    def hinf(self, out: str, inp: str, nominal: bool = False) -> float:
        """``||H_{inp -> out}||_inf`` of the loaded (or, ``nominal``, the nominal) closed loop."""
        from ..loop.systems import closed_loop

        if nominal:
            return self.cached(
                f"hinf:nominal:{out}/{inp}",
                lambda: hinf_norm(closed_loop(self.spec, self.design, None, self.diagrams), out, inp),
                shared=True)
        if self.spec.measured is not None:
            name = {("y", "r"): "H_ry", ("y", "d"): "H_dy", ("u", "r"): "H_ru"}[(out, inp)]
            return self.cached(f"hinf:{out}/{inp}", lambda: map_peak(self.spec, self.design, self.load, name,
                                                                       self.diagrams))
        return self.cached(f"hinf:{out}/{inp}", lambda: hinf_norm(self.closed_loop(), out, inp))

    def bandwidth(self) -> float:
        """First frequency where ``|H_ry|`` falls to ``|H_ry(0)| / sqrt(2)`` [rad/s]."""
        return self.cached("bandwidth", self._bandwidth)

    def _bandwidth(self) -> float:
        from ..loop.measured_systems import map_function
        from ..loop.systems import channel_response, modal_response

        dc = self.dc()
        level = abs(dc) / math.sqrt(2.0)
        if abs(dc) <= 1e-9:
            return math.nan
        if self.spec.measured is not None:
            h = map_function(self.spec, "H_ry", self.design, self.load, self.diagrams)
            return first_dense_crossing(lambda w: np.abs(h(w)), level)
        cl = self.closed_loop()
        return first_dense_crossing(lambda w: np.abs(channel_response(cl, "y", "r", w)), level,
                                    locate=lambda w: np.abs(modal_response(cl, 1j * w, ("y", "r"))))


def refined_max(f: Callable[[np.ndarray], np.ndarray], grid: np.ndarray,
                locate: Callable[[np.ndarray], np.ndarray] | None = None) -> float:
    """``max f`` on ``grid`` [rad/s], refined by a bounded search between the maximum's neighbours.

    ``locate`` (a fast approximation of ``f``, e.g. by :func:`seaopt.loop.statespace.modal_response`)
    picks the grid point; ``f`` is then evaluated there and in the search only.
    """
    from scipy.optimize import minimize_scalar

    values = np.asarray(f(grid) if locate is None else locate(grid), dtype=float)
    i = int(np.argmax(values))
    best = float(values[i]) if locate is None else float(np.asarray(f(grid[i : i + 1]))[0])
    if 0 < i < grid.size - 1:
        res = minimize_scalar(lambda x: -float(np.asarray(f(np.array([math.exp(x)])))[0]),
                              bounds=(math.log(grid[i - 1]), math.log(grid[i + 1])), method="bounded",
                              options={"xatol": 1e-12})
        best = max(best, float(-res.fun))
    return best


def peak_of(h: Callable[[np.ndarray], np.ndarray], dc: float, grid: np.ndarray = DENSE,
            locate: Callable[[np.ndarray], np.ndarray] | None = None) -> float:
    """``sup |h(jw)|`` over ``w >= 0``: the maximum on ``grid`` (:data:`DENSE`), refined.

    ``dc`` is the value at ``w = 0`` (the supremum includes it; pass 0 for a band above DC).
    ``locate``: a fast approximation of ``h`` that picks the grid point (:func:`refined_max`).
    """
    scan = None if locate is None else (lambda w: np.abs(locate(w)))
    return max(refined_max(lambda w: np.abs(h(w)), grid, scan), abs(dc))


def map_peak(spec: LoopSpec, design: Design, load: Load | None, name: str,
             diagrams: Diagrams | None = None) -> float:
    """``sup |H|`` of one map through the block-diagram systems (DC by Richardson extrapolation).

    On a measured plant the maps that see it are closed around the data (:mod:`seaopt.loop.measured_systems`).
    ``diagrams``: where the open block diagrams are kept (:mod:`seaopt.loop.diagram`).
    """
    from ..loop.measured_systems import map_function

    h = map_function(spec, name, design, load, diagrams)
    re = h(np.array([EPS_DC, 2.0 * EPS_DC])).real
    return peak_of(h, float((4.0 * re[0] - re[1]) / 3.0),
                   locate=map_function(spec, name, design, load, diagrams, modal=True))
