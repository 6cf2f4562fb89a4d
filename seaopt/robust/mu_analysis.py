"""mu-analysis of one PD + DOB design against the exact scenario view (issue 7).

For a design three views of the load range are compared (:func:`analyse_design`, :class:`DesignMu`):

- *mu* (complex): RS mu ``= |M11|`` (one complex scalar: exact) and the RP mu upper and
  lower bounds of :func:`seaopt.robust.mu.mu_bounds`, for the model of the setup (default
  ``"lft"``) and, for comparison, the multiplicative cover;
- *disk worst case*: the exact worst weighted tracking deviation over the complex
  uncertainty set (:func:`seaopt.robust.interconnection.worst_case_gain`), i.e. what the cover admits;
- *scenario* (exact): the worst weighted deviation ``|W_e (H_ry(I_l) - W_f)|`` over sampled
  loads, and closed-loop stability from the poles, over the range and over a wide sweep;
- *real parameter* (exact, continuous in ``I_l``): with one real scalar the stability
  boundary is where ``M11(j omega)`` is real (:func:`real_parametric_range`).

For stability, the inertia range complex mu guarantees (``|Delta| < 1 / mu_RS``, per model) is set
against the exact real-parameter range and the range the poles say is stable. The study over several
designs, with the mu-NLP designs and the comparison table, is :mod:`seaopt.robust.mu_study`; any LTI
controller (e.g. a D-K design) is analysed the same way by :mod:`seaopt.robust.mu_lti`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..json_form import json_number
from ..loop.controller import NO_DOB, Design
from ..loop.metrics import stability
from ..loop.model import Load
from ..loop.responses import LoopSpec, frequency_response
from ..problem import TuningProblem
from .interconnection import RobustSetup, nominal_factors, own_reference, worst_case_gain
from .mu import mu_bounds
from .mu_nlp import analysis_grid
from .uncertainty import relative_error

__all__ = ["DesignMu", "analyse_design", "real_parametric_range", "N_SCENARIO_LOADS", "SWEEP"]

#: loads of the scenario view inside the range, and of the wide stability sweep
N_SCENARIO_LOADS = 41
SWEEP = np.geomspace(1e-4, 1e4, 161)


@dataclass(frozen=True)
class DesignMu:
    """mu and scenario views of one design (frequencies in rad/s, all ratios [-]).

    Attributes
    ----------
    name : str
        Label.
    design : Design
        Gains (``filter`` says whether the DOB is on).
    dob : bool
        The DOB is active (False for PD only).
    omega : numpy.ndarray
        Analysis grid.
    rs, rp_upper, rp_lower : numpy.ndarray
        RS mu and RP mu bounds per frequency (setup's model).
    rs_mult, rp_mult : numpy.ndarray
        The same with the multiplicative cover.
    disk_worst : numpy.ndarray
        Worst weighted deviation over the complex set (setup's model), inf if not RS.
    scenario_perf : numpy.ndarray
        ``(n_loads, n_omega)`` weighted deviation of sampled loads.
    loads : numpy.ndarray
        Their inertias [kg m^2].
    stable_loads : tuple of bool
        Pole-based stability of every sampled load.
    sweep_stable : numpy.ndarray
        Stability over :data:`SWEEP` inertias.
    guaranteed_lft, guaranteed_mult : tuple of (float, float)
        Inertia interval [kg m^2] the RS mu guarantees with each model (nan: none).
    small_gain : tuple of (float, float)
        Inertias passing the per-load small-gain test ``|delta T_n| < 1`` [kg m^2].
    real_range : tuple of (float, float)
        Exact stable inertia interval from the real-parameter test (:func:`real_parametric_range`).
    """

    name: str
    design: Design
    dob: bool
    omega: np.ndarray = field(repr=False)
    rs: np.ndarray = field(repr=False)
    rp_upper: np.ndarray = field(repr=False)
    rp_lower: np.ndarray = field(repr=False)
    rs_mult: np.ndarray = field(repr=False)
    rp_mult: np.ndarray = field(repr=False)
    disk_worst: np.ndarray = field(repr=False)
    scenario_perf: np.ndarray = field(repr=False)
    loads: np.ndarray = field(repr=False)
    stable_loads: tuple[bool, ...]
    sweep_stable: np.ndarray = field(repr=False)
    guaranteed_lft: tuple[float, float]
    guaranteed_mult: tuple[float, float]
    small_gain: tuple[float, float]
    real_range: tuple[float, float]

    @property
    def rs_peak(self) -> float:
        """Peak RS mu (setup's model)."""
        return float(np.max(self.rs))

    @property
    def rp_peak(self) -> float:
        """Peak RP mu upper bound (setup's model)."""
        return float(np.max(self.rp_upper))

    @property
    def rp_lower_peak(self) -> float:
        """Peak RP mu lower bound."""
        return float(np.max(self.rp_lower))

    @property
    def scenario_peak(self) -> float:
        """Worst weighted deviation over the sampled loads."""
        return float(np.max(self.scenario_perf))

    @property
    def disk_peak(self) -> float:
        """Worst weighted deviation over the complex uncertainty set."""
        return float(np.max(self.disk_worst))

    @property
    def stable_range(self) -> tuple[float, float]:
        """Largest interval of :data:`SWEEP` containing the range's loads where the poles say stable."""
        ok = self.sweep_stable
        inside = np.flatnonzero((SWEEP >= self.loads[0]) & (SWEEP <= self.loads[-1]))
        if not ok[inside].all() or not all(self.stable_loads):
            return (math.nan, math.nan)
        lo, hi = inside[0], inside[-1]
        while lo > 0 and ok[lo - 1]:
            lo -= 1
        while hi < SWEEP.size - 1 and ok[hi + 1]:
            hi += 1
        return (float(SWEEP[lo]), float(SWEEP[hi]) if hi < SWEEP.size - 1 else math.inf)

    def summary(self) -> dict[str, Any]:
        """Headline numbers, JSON-ready."""
        sc = self.scenario_peak
        return {
            "name": self.name, "design": self.design.as_dict(), "dob": self.dob,
            "mu_rs_peak": json_number(self.rs_peak), "mu_rp_upper_peak": json_number(self.rp_peak),
            "mu_rp_lower_peak": json_number(self.rp_lower_peak),
            "mu_rs_peak_multiplicative": json_number(float(np.max(self.rs_mult))),
            "mu_rp_peak_multiplicative": json_number(float(np.max(self.rp_mult))),
            "disk_worst_peak": json_number(self.disk_peak), "scenario_worst_peak": json_number(sc),
            "all_sampled_loads_stable": all(self.stable_loads),
            "conservatism_mu_over_scenario": json_number(self.rp_peak / sc if sc > 0 else math.inf),
            "conservatism_disk_over_scenario": json_number(self.disk_peak / sc if sc > 0 else math.inf),
            "guaranteed_inertia_lft": [json_number(v) for v in self.guaranteed_lft],
            "guaranteed_inertia_multiplicative": [json_number(v) for v in self.guaranteed_mult],
            "small_gain_inertia": [json_number(v) for v in self.small_gain],
            "real_parametric_inertia": [json_number(v) for v in self.real_range],
            "stable_inertia_range": [json_number(v) for v in self.stable_range],
        }


def _guaranteed_lft(setup: RobustSetup, mu_rs: float) -> tuple[float, float]:
    """Inertias with ``|delta_r| < 1 / mu_RS``: ``1 / I_l in kappa0 -+ kappa1 / mu`` [kg m^2]."""
    k0, k1 = setup.lft.kappa0, setup.lft.kappa1
    r = k1 / mu_rs if mu_rs > 0 else math.inf
    return (1.0 / (k0 + r), 1.0 / (k0 - r) if k0 > r else math.inf)


def _interval(ok: np.ndarray, centre: float) -> tuple[float, float]:
    """The run of true entries of ``ok`` over :data:`SWEEP` that contains ``centre`` [kg m^2].

    ``(nan, nan)`` if ``centre`` fails; ``inf`` as upper end when the run reaches the sweep's end.
    """
    k = int(np.argmin(np.abs(np.log(SWEEP / centre))))
    if not ok[k]:
        return (math.nan, math.nan)
    lo, hi = k, k
    while lo > 0 and ok[lo - 1]:
        lo -= 1
    while hi < SWEEP.size - 1 and ok[hi + 1]:
        hi += 1
    return (float(SWEEP[lo]), float(SWEEP[hi]) if hi < SWEEP.size - 1 else math.inf)


def _guaranteed_mult(spec: LoopSpec, setup: RobustSetup, omega: np.ndarray,
                     rs_mult: np.ndarray) -> tuple[tuple[float, float], tuple[float, float]]:
    """Inertias the multiplicative view guarantees: by the scaled cover, and per load (small gain).

    Cover: ``|delta(I_l)| < |W| / mu_RS`` at every frequency (empty when ``mu_RS >= 1``, since
    ``|delta(0)| = |W(0)| = 1``). Per load: ``|delta(I_l) T_n| < 1`` everywhere, the tightest
    unstructured test, which needs no cover at all. Both are judged on the analysis grid
    (>= 1e-3 rad/s): towards DC both degenerate to ``|delta T_n| -> 1``, the origin mode of
    a free load that docs/formulation.md section 3 treats as marginal, not unstable.
    """
    delta = np.abs(relative_error(spec.nominal, SWEEP, omega, setup.range.d_l))
    W = np.abs(setup.weight.response(omega))
    mu = float(np.max(rs_mult))
    cover = np.all(delta * mu < W[None] * (1.0 - 1e-12), axis=1)
    small_gain = np.all(delta * (rs_mult / W)[None] < 1.0, axis=1)
    centre = math.sqrt(setup.range.lo * setup.range.hi)
    return _interval(cover, centre), _interval(small_gain, centre)


def real_parametric_range(problem: TuningProblem, setup: RobustSetup, design: Design, *,
                          dob: bool = True, omega: np.ndarray | None = None) -> tuple[float, float]:
    """Exact stable inertia interval [kg m^2] around the LFT's centre, from real-parameter mu.

    With one *real* scalar ``delta_r`` a pole crosses the imaginary axis only where
    ``1 - N11(j omega) delta_r = 0`` with ``N11 = M11`` real, so the closed loop stays stable
    for ``delta_r`` in ``(1 / min_{Re<0} N11, 1 / max_{Re>0} N11)`` over the real-axis crossings
    of ``N11(j omega)`` (``omega > 0``; located by sign changes of ``Im N11`` on the grid and
    refined with Brent's method). Mapped through ``1 / I_l = kappa0 + kappa1 delta_r``.
    ``(nan, nan)`` when the LFT's centre load itself is unstable (poles).
    """
    from scipy.optimize import brentq

    spec = problem.spec() if dob else dataclasses.replace(problem.spec(), filt=NO_DOB)
    lft = setup.lft
    centre = Load(I_l=float(lft.inertia_of(np.array([0.0]))[0]), d_l=setup.range.d_l)
    if not stability(spec, design, centre).stable:
        return (math.nan, math.nan)
    w = np.geomspace(1e-3, 1e6, 4000) if omega is None else np.asarray(omega, dtype=float)

    def n11(x: np.ndarray) -> np.ndarray:
        return setup.matrix(spec, design, np.atleast_1d(x), "lft")[:, 0, 0]

    values = n11(w)
    sign = np.sign(values.imag)
    roots = [brentq(lambda x: float(n11(np.array([x]))[0].imag), w[k], w[k + 1], xtol=1e-14 * w[k])
             for k in np.flatnonzero(sign[:-1] * sign[1:] < 0)]
    re = np.array([float(n11(np.array([r]))[0].real) for r in roots])
    d_hi = 1.0 / np.max(re[re > 0.0]) if np.any(re > 0.0) else math.inf
    d_lo = 1.0 / np.min(re[re < 0.0]) if np.any(re < 0.0) else -math.inf
    k_hi = lft.kappa0 + lft.kappa1 * d_hi  # largest 1/I_l: the lightest stable load
    k_lo = lft.kappa0 + lft.kappa1 * d_lo
    return (1.0 / k_hi if math.isfinite(k_hi) else 0.0, 1.0 / k_lo if k_lo > 0.0 else math.inf)


def analyse_design(problem: TuningProblem, setup: RobustSetup, name: str, design: Design, *,
                   dob: bool = True, omega: np.ndarray | None = None) -> DesignMu:
    """Every view of one PD + DOB design (``dob=False``: the same gains with the DOB off)."""
    spec = problem.spec() if dob else dataclasses.replace(problem.spec(), filt=NO_DOB)
    w = analysis_grid(600) if omega is None else omega
    M = setup.matrix(spec, design, w)
    Mm = setup.matrix(spec, design, w, "multiplicative")
    b, bm = mu_bounds(M, [(1, 1), (1, 1)]), mu_bounds(Mm, [(1, 1), (1, 1)])
    loads = setup.range.inertias(N_SCENARIO_LOADS)
    ref = own_reference(nominal_factors(spec, design, w)) if setup.reference is None else \
        frequency_response(dataclasses.replace(problem.spec(), delay=0.0), "H_ry", setup.reference, w, None)
    We = setup.perf.response(w)
    d_l = setup.range.d_l
    perf = np.array([np.abs(We * (frequency_response(spec, "H_ry", design, w, Load(I_l=float(i), d_l=d_l))
                                  - ref)) for i in loads])
    stable = tuple(stability(spec, design, Load(I_l=float(i), d_l=d_l)).stable for i in loads)
    sweep = np.array([stability(spec, design, Load(I_l=float(i), d_l=d_l)).stable for i in SWEEP])
    rs = np.abs(M[:, 0, 0])
    gm = _guaranteed_mult(spec, setup, w, np.abs(Mm[:, 0, 0]))
    return DesignMu(
        name=name, design=design, dob=dob, omega=w, rs=rs, rp_upper=b.upper, rp_lower=b.lower,
        rs_mult=np.abs(Mm[:, 0, 0]), rp_mult=bm.upper,
        disk_worst=worst_case_gain(M[:, 0, 0], M[:, 0, 1], M[:, 1, 0], M[:, 1, 1]),
        scenario_perf=perf, loads=loads, stable_loads=stable, sweep_stable=sweep,
        guaranteed_lft=_guaranteed_lft(setup, float(np.max(rs))),
        guaranteed_mult=gm[0], small_gain=gm[1],
        real_range=real_parametric_range(problem, setup, design, dob=dob),
    )
