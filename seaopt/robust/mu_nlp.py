"""The robust-performance mu upper bound inside the tuning NLP (issue 7): fixed-structure PD + DOB.

The report's tuning NLP (:class:`seaopt.tuning.nlp.TuningNLP`, mode ``"rule"``: ``K_d = fit(K_p)``)
is extended (:class:`seaopt.tuning.nlp_extension.Extension`) by one log D-scale ``log d_k`` per sampled
frequency and the epigraph variable ``t = gamma^2``. At every sample, with
``A_k = diag(d_k, 1) M(j omega_k) diag(d_k, 1)^-1`` and ``G = A^H A = [[a, b], [b*, c]]``,

    sigma_max(A_k) <= gamma   <=>   t - a >= 0  and  (t - a)(t - c) - |b|^2 >= 0,

two smooth polynomial inequalities (the 2x2 positive-semidefiniteness of ``t I - G``;
the second with the first implies ``t - c >= 0``). ``M`` is
:func:`seaopt.robust.interconnection.rp_entries`, the same written-once formula the analysis uses,
here in CasADi :class:`~seaopt.loop.cx.Cx` arithmetic. For two blocks the scaled bound equals
mu, so the sampled problem minimises the sampled mu peak exactly.

The report's requirements, its objective (eq. 14) with its first-crossing variables and
their back-off (:func:`seaopt.tuning.solve.backed_off`) are the tuning NLP's own: nothing of the
report's formulation is written here. Two uses, one build each: ``"peak"`` replaces the
objective by ``t`` (the mu peak), ``"constrained"`` keeps eq. 14 and adds ``t <= level^2``
(``level`` is a parameter). The frequency samples are parameters too, with
:data:`N_REFINE` extra slots: after IPOPT the exact :func:`seaopt.robust.mu.mu_bounds` runs on a
dense grid, and if it finds a peak above the sampled ``gamma`` (a peak between samples),
that frequency goes into a slot and the NLP is re-solved without rebuilding.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import casadi as ca
import numpy as np

from ..goals.requirements import Requirements
from ..loop.controller import Design
from ..loop.cx import Cx
from ..loop.damping import DampingFit, fit_damping_rule
from ..loop.responses import LoopSpec, build_factors
from ..loop.responses_cx import cx_polyval
from ..problem import TuningProblem
from ..tuning.guess import GridPoint
from ..tuning.nlp import TuningNLP
from ..tuning.nlp_extension import Extension
from ..tuning.solve import Tuner, backed_off
from ..tuning.status import PROVEN_INFEASIBLE
from .interconnection import RobustSetup, own_reference, pd_dob_controller, rp_entries
from .mu import mu_bounds

__all__ = ["N_REFINE", "MuNLP", "MuSolve", "MuEpigraph", "dense_mu_peak", "analysis_grid",
           "without_requirements"]

#: extra frequency slots filled with missed peaks on refinement
N_REFINE = 8
#: box of the log D-scales [-]: d_k in [e^-30, e^30]
LOG_D_BOUND = 30.0
#: upper bound of t = gamma^2 [-] (mu_RP of any useful design is far below 1e3)
T_MAX = 1e6
#: weight of t in the "constrained" objective: a negligible pull that keeps the epigraph tight,
#: so sqrt(t) is the sampled peak rather than any value up to the level
T_PULL = 1e-6
#: IPOPT options of the mu NLP: the epigraph needs more iterations than the report's NLP, and the
#: monotone barrier the colleague's measurements (and the tests) were made with
IPOPT_OPTIONS: dict[str, Any] = {"tol": 1e-9, "max_iter": 1000, "mu_strategy": "monotone"}

Use = Literal["peak", "constrained"]


def without_requirements(problem: TuningProblem) -> TuningProblem:
    """``problem`` with every requirement switched off and the design load as its only load.

    Its tuning NLP keeps only what eq. 14 and the crossover variables need.
    """
    return dataclasses.replace(problem, requirements=Requirements.of(()),
                               loads=(problem.objective.design_load,))


def _ratio(s: Cx) -> Any:
    def ratio(num: Sequence[Any], den: Sequence[Any]) -> Cx:
        return cx_polyval(num, s) / cx_polyval(den, s)
    return ratio


@dataclass(frozen=True)
class MuEpigraph:
    """The D-scaled mu_RP epigraph as an extension of :class:`~seaopt.tuning.nlp.TuningNLP`.

    Called with the symbolic design ``(Kp, Kd, wc)`` (an
    :data:`~seaopt.tuning.nlp_extension.ExtensionBuilder`),
    it returns the :class:`~seaopt.tuning.nlp_extension.Extension` with variables ``[t, log d_1 .. log d_n]``,
    parameters ``[omega_1 .. omega_n, level]`` ([rad/s], [-]) and rows ``2 n`` PSD conditions
    (plus ``level^2 - t >= 0`` in the ``"constrained"`` use).

    Parameters
    ----------
    spec : LoopSpec
        The loop (nominal plant, filter, delay).
    setup : RobustSetup
        Uncertainty model, performance weight and ideal response.
    samples : int
        Frequency slots ``n`` (grid plus refinement slots).
    use : {"peak", "constrained"}
        Objective ``t``, or ``T_PULL * t`` added to eq. 14 with ``t <= level^2``.
    """

    spec: LoopSpec
    setup: RobustSetup
    samples: int
    use: Use

    def sample_function(self) -> ca.Function:
        """``(omega, Kp, Kd, wc, log_d, t) -> [t - a, (t - a)(t - c) - |b|^2]`` at one frequency."""
        st, spec = self.setup, self.spec
        w, Kp, Kd, wc, ld, t = (ca.SX.sym(n) for n in ("omega", "Kp", "Kd", "wc", "log_d", "t"))
        s = Cx(0.0 * w, w)
        ratio = _ratio(s)
        delay = Cx(ca.cos(w * spec.delay), -ca.sin(w * spec.delay)) if spec.delay > 0.0 else None
        f = build_factors(spec, ratio, Kp, Kd, wc, None, delay)
        if st.model == "lft":
            lft = st.lft
            g11, g21, g22 = (ratio(n, d) for n, d in (lft.m11, lft.m21, lft.m22))
            g12: Any = Cx(1.0 + 0.0 * w, 0.0 * w)
        else:
            g11 = Cx(0.0 * w, 0.0 * w)
            g12 = ratio(st.weight.num, st.weight.den)
            g21 = g22 = ratio(spec.nominal.torque_num, spec.nominal.den)
        if delay is not None:
            g21, g22 = g21 * delay, g22 * delay
        Wf = own_reference(f) if st.reference is None else self._reference(s)
        m11, m12, m21, m22 = rp_entries((g11, g12, g21, g22), *pd_dob_controller(f),
                                        ratio(st.perf.num, st.perf.den), Wf)
        d = ca.exp(ld)
        A11, A12, A21, A22 = Cx.lift(m11), Cx.lift(m12) * d, Cx.lift(m21) / d, Cx.lift(m22)
        a = A11.abs2() + A21.abs2()
        c = A12.abs2() + A22.abs2()
        b = Cx(A11.re, -A11.im) * A12 + Cx(A21.re, -A21.im) * A22
        psd = ca.vertcat(t - a, (t - a) * (t - c) - b.abs2())
        return ca.Function("mu_sample", [w, Kp, Kd, wc, ld, t], [psd])

    def _reference(self, s: Cx) -> Cx:
        """The reference design's nominal ``H_ry^n`` (no delay) at ``s``."""
        ref = self.setup.reference
        assert ref is not None
        return Cx.lift(own_reference(build_factors(self.spec, _ratio(s), ref.Kp, ref.Kd, ref.wc, None)))

    def __call__(self, Kp: ca.SX, Kd: ca.SX, wc: ca.SX) -> Extension:
        """The extension for the design ``(Kp, Kd, wc)`` (CasADi expressions of the NLP's variables)."""
        n = self.samples
        t, ld = ca.SX.sym("t"), ca.SX.sym("log_d", n)
        P_omega, P_level = ca.SX.sym("omega", n), ca.SX.sym("level")
        rows = ca.vec(self.sample_function().map(n)(P_omega.T, Kp, Kd, wc, ld.T, t))
        lbx = np.concatenate([[0.0], np.full(n, -LOG_D_BOUND)])
        ubx = np.concatenate([[T_MAX], np.full(n, LOG_D_BOUND)])
        x0 = np.concatenate([[1.0], np.zeros(n)])
        peak = self.use == "peak"
        return Extension(
            x=ca.vertcat(t, ld), lbx=lbx, ubx=ubx, x0=x0, p=ca.vertcat(P_omega, P_level),
            g=rows if peak else ca.vertcat(rows, P_level * P_level - t), lbg=0.0, ubg=math.inf,
            objective=t if peak else None, objective_term=None if peak else T_PULL * t,
        )


def analysis_grid(points: int = 1500) -> np.ndarray:
    """Dense verification grid 1e-3 ... 1e5 rad/s (the mu curves are flat below)."""
    return np.geomspace(1e-3, 1e5, points)


def dense_mu_peak(problem: TuningProblem, setup: RobustSetup, design: Design,
                  omega: np.ndarray | None = None) -> tuple[float, float, float]:
    """Exact ``(upper peak, lower peak, omega of the peak)`` of mu_RP on a dense grid, refined.

    The peak found on the grid is refined on a local grid of +-3 % around it, so a narrow
    peak between samples is not missed.
    """
    spec = problem.spec()
    w = analysis_grid() if omega is None else omega
    b = mu_bounds(setup.matrix(spec, design, w), [(1, 1), (1, 1)])
    k = int(np.argmax(b.upper))
    local = w[k] * np.geomspace(0.97, 1.03, 61)
    bl = mu_bounds(setup.matrix(spec, design, local), [(1, 1), (1, 1)])
    j = int(np.argmax(bl.upper))
    if bl.upper[j] > b.upper[k]:
        return float(bl.upper[j]), float(max(bl.lower[j], b.lower_peak)), float(local[j])
    return float(b.upper[k]), float(b.lower_peak), float(w[k])


@dataclass(frozen=True)
class MuSolve:
    """One IPOPT solve of the mu NLP (before the exact checks of :mod:`seaopt.robust.mu_study`).

    Attributes
    ----------
    design : Design
        ``K_p``, ``K_d = fit(K_p)``, ``omega_c``.
    gamma : float
        Sampled mu_RP peak (``sqrt(t)``) [-].
    mu_peak, mu_lower : float
        Exact D-scaled upper bound and lower bound of mu_RP on the dense grid [-].
    omega_peak : float
        Where the exact peak is [rad/s].
    objective : float
        The NLP's objective (``t``, or report eq. 14 [s/rad]).
    return_status : str
        IPOPT's status, verbatim.
    iterations, refinements : int
        IPOPT iterations of the last solve; grid refinements made.
    solve_s : float
        Wall time of all solves [s].
    """

    design: Design
    gamma: float
    mu_peak: float
    mu_lower: float
    omega_peak: float
    objective: float
    return_status: str
    iterations: int
    refinements: int
    solve_s: float

    @property
    def converged(self) -> bool:
        """IPOPT reported ``Solve_Succeeded``."""
        return self.return_status == "Solve_Succeeded"



class MuNLP:
    """The tuning NLP with the mu_RP epigraph: built once per (problem structure, setup, use).

    Levels and frequencies are parameters. The report's rows and objective are those of
    :class:`~seaopt.tuning.nlp.TuningNLP` (:attr:`nlp`); :class:`MuEpigraph` (:attr:`epigraph`)
    is the only formulation added here.

    Parameters
    ----------
    problem : TuningProblem
        Plant, filter, loads, requirements, bounds, objective; its grid gives the frequency range.
    setup : RobustSetup
        Uncertainty model, performance weight and ideal response.
    use : {"peak", "constrained"}
        Minimise the mu_RP peak, or report eq. 14 subject to ``mu_RP <= level``.
    fit : DampingFit, optional
        Damping-rule fit (default: fitted here over ``[0, max(20, Kp_max)]``, as
        :meth:`seaopt.tuning.solve.Tuner.fit` does).
    points : int
        Log-spaced frequency samples of mu from a decade below the problem's grid to its top
        (default 120).
    requirements : bool
        Also impose the report's requirements of ``problem`` at every load, exactly as
        :func:`seaopt.tuning.solve.tune` does; ``False`` builds the tuning NLP of
        :func:`without_requirements`. The exact check runs afterwards either way.

    Attributes
    ----------
    nlp : TuningNLP
        The built, extended tuning NLP.
    base : TuningProblem
        The problem it was built for (``problem``, or without its requirements).
    """

    def __init__(self, problem: TuningProblem, setup: RobustSetup, use: Use = "peak",
                 fit: DampingFit | None = None, points: int = 120, requirements: bool = True) -> None:
        if use not in ("peak", "constrained"):
            raise ValueError(f"use must be 'peak' or 'constrained', got {use!r}")
        self.problem, self.setup, self.use = problem, setup, use
        self.requirements = requirements
        self.spec = problem.spec()
        hi = max(20.0, problem.bounds.Kp[1])
        self.fit = fit or fit_damping_rule(self.spec.nominal, 0.0, hi, problem.damping_fit_degree,
                                           problem.damping_ratio)
        g = problem.grid
        # the mu curves are flat below the problem's grid (tested), so start a decade lower
        self.omega = np.geomspace(g.omega_min / 10.0, g.omega_max, points)
        self.base = problem if requirements else without_requirements(problem)
        self._backed = backed_off(self.base)
        self.epigraph = MuEpigraph(self.spec, setup, self.omega.size + N_REFINE, use)
        t0 = time.perf_counter()
        # IPOPT alone, with the options above: the mu study's results were established with them
        self.nlp = TuningNLP(self.base, "rule", self.fit, ipopt_options=IPOPT_OPTIONS,
                             extension=self.epigraph, plugin="ipopt")
        self.build_s = time.perf_counter() - t0

    def sample_function(self) -> ca.Function:
        """``(omega, Kp, Kd, wc, log_d, t) -> [t - a, (t - a)(t - c) - |b|^2]`` (:class:`MuEpigraph`)."""
        return self.epigraph.sample_function()

    def x0(self, design: Design, log_d: np.ndarray) -> np.ndarray:
        """Decision vector at ``design`` with D-scales ``log_d`` on :attr:`omega`.

        The report's crossover variables start at the design's exact crossings
        (:meth:`seaopt.tuning.solve.Tuner.start`), ``t`` at 1 and the refinement slots' D-scales
        at the last one.
        """
        ld = np.concatenate([log_d, np.full(N_REFINE, float(log_d[-1]))])
        point = GridPoint(Kp=design.Kp, Kd=design.Kd, wc=design.wc, objective=math.nan, violation=math.nan,
                          feasible=False)
        x = Tuner().start(self.nlp, self.base, point)
        x[self.nlp.extra_x] = np.concatenate([[1.0], ld])
        return x

    def solve(self, design: Design, log_d: np.ndarray, *, level: float = 1.0,
              max_refinements: int = 3) -> MuSolve:
        """Solve from ``design`` with D-scales ``log_d`` on :attr:`omega`; refine missed peaks.

        ``level`` bounds mu_RP in the ``"constrained"`` use [-] (unused by ``"peak"``).
        """
        x0 = self.x0(design, log_d)
        first = self.nlp.extra_x.start  # t, then the log D-scales
        slots = np.full(N_REFINE, self.omega[-1])
        used, elapsed, refinements = 0, 0.0, 0
        while True:
            raw = self.nlp.solve(x0, self._backed, extra_p=np.concatenate([self.omega, slots, [level]]),
                                 stated=self.base)
            elapsed += raw.solve_s
            x = raw.x
            d = Design(Kp=raw.Kp, Kd=max(raw.Kd, 0.0), wc=raw.wc)
            gamma = math.sqrt(max(float(x[first]), 0.0))
            peak, lower, w_peak = dense_mu_peak(self.problem, self.setup, d)
            missed = peak > gamma * (1.0 + 1e-4) + 1e-9
            if (not missed or used >= N_REFINE or refinements >= max_refinements
                    or raw.return_status == PROVEN_INFEASIBLE):
                break
            # a peak between samples: put its frequency into a free slot and re-solve from here
            slots[used] = w_peak
            nearest = int(np.argmin(np.abs(np.log(self.omega / w_peak))))
            x[first + 1 + self.omega.size + used] = x[first + 1 + nearest]
            used += 1
            refinements += 1
            x0 = x
        return MuSolve(design=d, gamma=gamma, mu_peak=peak, mu_lower=lower, omega_peak=w_peak,
                       objective=raw.objective, return_status=raw.return_status,
                       iterations=raw.iterations, refinements=refinements, solve_s=elapsed)

    def start(self, designs: Sequence[Design]) -> tuple[Design, np.ndarray]:
        """The design of ``designs`` with the lowest exact sampled mu_RP peak, and its log D-scales."""
        best: tuple[float, Design, np.ndarray] | None = None
        for dsg in designs:
            bnd = mu_bounds(self.setup.matrix(self.spec, dsg, self.omega), [(1, 1), (1, 1)])
            if best is None or bnd.peak < best[0]:
                best = (bnd.peak, dsg, np.log(bnd.d[:, 0]))
        assert best is not None
        return best[1], np.clip(best[2], -LOG_D_BOUND, LOG_D_BOUND)

    def grid_start(self, shape: tuple[int, int] = (8, 8)) -> tuple[Design, np.ndarray]:
        """Start from a ``Kp x log(omega_c)`` grid over the bounds (the report's Algorithm 1 idea)."""
        b = self.problem.bounds
        kps = np.linspace(b.Kp[0], b.Kp[1], shape[0])
        wcs = np.geomspace(max(b.wc[0], 1e-2 * b.wc[1]), b.wc[1], shape[1])
        designs = [Design(Kp=float(k), Kd=max(float(self.fit(k)), 0.0), wc=float(w))
                   for k in kps for w in wcs]
        return self.start(designs)
