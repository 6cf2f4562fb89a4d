"""The tuning problem as a CasADi nonlinear program (formulation.md section 5).

Every requirement becomes smooth inequalities sampled on frequency grids; no
grid index is ever selected and no branch depends on a value:

Bandwidth and transparency crossover of the objective
    are decision variables ``omega_b`` and ``omega_0`` (in log scale) with
    ``|H_ry(j omega_b)|^2 = |H_ry(0)|^2 / 2`` and ``|H_ry(j omega_b sigma)|^2 >=
    |H_ry(0)|^2 / 2`` on a grid ``sigma`` in ``[1e-3, 0.99]`` scaled by the variable
    itself, so ``omega_b`` is the *first* crossing at every sample (likewise
    ``|H_qly| <= 1`` below ``omega_0``). ``H_ry(0)`` is the exact symbolic DC limit.
    Exact at the solution up to crossings between band samples; the band's ratios
    ``sigma`` are parameters (:class:`~seaopt.tuning.samples.Samples`), so the exact check can move some
    of them onto a dip it found between samples and the NLP re-solves without a
    rebuild (:mod:`seaopt.tuning.exchange`). Band rows require ``BAND_MARGIN`` above half
    power, so a dip the samples hold at the boundary is strictly above it.
Minimum bandwidth
    ``|H_ry(j w)|^2 >= |H_ry(0)|^2 / 2`` for ``w`` on a grid of ``(0, omega_min]``
    scaled by the requirement level (so the level is a parameter), one band of
    parametric ratios per scenario. Exact at the samples: ``omega_b >= omega_min``
    holds unless ``|H_ry|`` dips between samples.
Phase and delay margin
    one variable per scenario, the *last* gain crossover ``omega_g``:
    ``|L(j omega_g)|^2 = 1`` and ``|L(j omega_g sigma)|^2 <= 1`` for ``sigma`` in
    ``(1, 100]``; at it ``Re L >= -cos(PM_min)`` (the angular distance of a point of
    the unit circle from -1) and ``pi + atan2(Im L, Re L) >= omega_g DM_min`` (the
    lag a pure delay must add). Exact at that crossover. Lower crossovers are
    not constrained here (for the report's problems their margins are large); the
    exact check after the solve covers every crossover and rejects a design whose
    lower crossover violates a margin.
    For the design load the minimum bandwidth is simply the bound
    ``omega_b >= omega_min`` on the objective's first-crossing variable.
H-infinity bounds (effort, peaks)
    ``|H(j w_k)|^2 <= 10^(level/10)`` on the problem's grid, plus the
    high-frequency limit ``(lambda + K_p)^2`` of the nominal effort. Sampled: a
    peak between samples is caught by the exact check and the grid is refined.
    Exception: in mode ``"rule"`` without a loop delay the nominal effort depends on
    ``K_p`` alone (:mod:`seaopt.tuning.effort`), so where it is monotone along the rule it
    becomes the exact box bound ``K_p <= K_p^max(level)`` and needs no samples.
Damping
    ``Kd = fit(Kp)`` (mode ``"rule"``: the report's polynomial fit), or ``Kd`` free
    with the nominal PD loop's cubic factored as ``(s^2 + 2 zeta w_n s + w_n^2)(s + p)``
    by coefficient matching (three equalities, exact) and ``zeta >= zeta_min``
    or ``zeta = zeta_min``.
Stability
    is never claimed from samples: the exact check computes the poles.

Extensions
    another formulation (e.g. :mod:`seaopt.robust.mu_nlp`) appends its own variables,
    parameters, rows and objective through :class:`~seaopt.tuning.nlp_extension.Extension` instead of copying
    the rows above: one definition of the report's requirements, several users.

The NLP is built once per *structure* (mode, number of scenarios, free or
viscous load, active requirements, grid sizes). Load inertias, the design
load, requirement levels and the objective weight are CasADi parameters and
the bounds are solver arguments, so changing any of them re-solves without
rebuilding.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Literal

import casadi as ca
import numpy as np

from ..loop.damping import DampingFit
from ..loop.poly import polyadd, polymul
from ..loop.responses import LoopSpec, casadi_dc_value, casadi_map
from ..problem import TuningProblem
from .effort import EffortRule
from .nlp_extension import Extension, ExtensionBuilder
from .samples import BAND_MARGIN, N_REFINE, Samples, bands

__all__ = ["Mode", "NLPStructure", "TuningNLP", "RawSolve", "EFFORT_INFEASIBLE"]

Mode = Literal["rule", "free"]

#: return status of a solve the exact effort bound shows infeasible before IPOPT runs
EFFORT_INFEASIBLE = "Effort_Bound_Infeasible"


@dataclass(frozen=True)
class NLPStructure:
    """What fixes the shape of the NLP; everything else is a parameter."""

    mode: Mode
    n_scenarios: int
    d_l: float
    requirements: tuple[str, ...]
    effort_map: str
    grid: tuple[float, float, int]
    damping: Literal["at_least", "equal"]
    delay: float = 0.0  # baked into the sampled maps as the exact factor e^{-j omega T}

    @staticmethod
    def of(problem: TuningProblem, mode: Mode, damping: str = "at_least") -> NLPStructure:
        """Structure of ``problem`` in ``mode``."""
        g = problem.grid
        return NLPStructure(
            mode=mode,
            n_scenarios=len(problem.loads),
            d_l=problem.loads[0].d_l,
            requirements=tuple(problem.requirements.active()),
            effort_map=problem.requirements.effort_map,
            grid=(g.omega_min, g.omega_max, g.points),
            damping=damping,  # type: ignore[arg-type]
            delay=problem.loop_delay_s,
        )


@dataclass(frozen=True)
class RawSolve:
    """What IPOPT returned for one solve (before any exact check)."""

    x: np.ndarray
    Kp: float
    Kd: float
    wc: float
    objective: float
    return_status: str
    success: bool
    iterations: int
    solve_s: float
    omega_b: float
    omega_0: float
    max_violation: float


class TuningNLP:
    """A built CasADi/IPOPT tuning problem that re-solves with new parameters.

    Parameters
    ----------
    problem : TuningProblem
        Problem whose structure (and plant) the NLP is built for.
    mode : {"rule", "free"}
        ``Kd`` from the damping-rule fit, or a decision variable.
    fit : DampingFit, optional
        The damping-rule fit (required in mode ``"rule"``).
    damping : {"at_least", "equal"}
        In mode ``"free"``: ``zeta >= zeta_min`` or ``zeta = zeta_min``.
    ipopt_options : dict, optional
        Extra IPOPT options (e.g. ``{"hessian_approximation": "limited-memory"}``).
    plugin : str
        CasADi NLP solver plugin (``"ipopt"``; ``"sqpmethod"`` for benchmarks).
    plugin_options : dict, optional
        Options of a plugin other than IPOPT.
    extension : ExtensionBuilder, optional
        Called once with the symbolic design ``(Kp, Kd, wc)``; its
        :class:`~seaopt.tuning.nlp_extension.Extension` is
        appended to this NLP (variables after the report's, rows after the report's). A
        :class:`~seaopt.tuning.solve.Tuner` builds and caches plain NLPs only (its cache key holds
        no extension): build an extended NLP directly, as :class:`seaopt.robust.mu_nlp.MuNLP` does.

    Attributes
    ----------
    functions : dict of str to casadi.Function
        ``f(x, p)``, ``g(x, p)``, ``grad_f(x, p)`` and ``jac_g(x, p)`` for other solvers.
    extension : Extension or None
        The built extension.
    extra_x : slice
        Where the extension's variables are in the decision vector (empty without one).
    """

    def __init__(
        self,
        problem: TuningProblem,
        mode: Mode = "rule",
        fit: DampingFit | None = None,
        damping: str = "at_least",
        ipopt_options: dict[str, Any] | None = None,
        plugin: str = "ipopt",
        plugin_options: dict[str, Any] | None = None,
        extension: ExtensionBuilder | None = None,
    ) -> None:
        if mode == "rule" and fit is None:
            raise ValueError("mode 'rule' needs the damping fit")
        self.structure = NLPStructure.of(problem, mode, damping)
        self.spec: LoopSpec = problem.spec()
        self.fit = fit
        self.plant = problem.plant
        self.plugin = plugin
        self._plugin_options = dict(plugin_options or {})
        t0 = time.perf_counter()
        st = self.structure
        self.effort_rule: EffortRule | None = None
        # the nominal effort is free of w_c only without a loop delay (with one, the delayed
        # nominal plant no longer cancels the DOB: D = Sq + P_n e^{-sT} (Q/P_n + C))
        if (fit is not None and "effort_max_db" in st.requirements and st.effort_map == "nominal"
                and st.delay == 0.0):
            rule = EffortRule(self.spec, fit, fit.lo, fit.hi)
            self.effort_rule = rule if rule.monotone else None
        self._kp_max: dict[float, float] = {}
        self.extension: Extension | None = None
        self._build(ipopt_options or {}, extension)
        self.build_s = time.perf_counter() - t0
        self.solves = 0

    # ----------------------------------------------------------------- building
    def _build(self, ipopt_options: dict[str, Any], builder: ExtensionBuilder | None) -> None:
        st = self.structure
        n_s = st.n_scenarios
        Kp, lwc = ca.SX.sym("Kp"), ca.SX.sym("log_wc")
        wc = ca.exp(lwc)
        lwg = ca.SX.sym("log_omega_g", n_s)
        lwb, lw0 = ca.SX.sym("log_omega_b"), ca.SX.sym("log_omega_0")
        extra: list[ca.SX] = []
        g: list[ca.SX] = []
        lbg: list[np.ndarray] = []
        ubg: list[np.ndarray] = []

        def add(expr: ca.SX, lo: float, hi: float) -> None:
            expr = ca.vec(expr)
            g.append(expr)
            lbg.append(np.full(expr.numel(), lo))
            ubg.append(np.full(expr.numel(), hi))

        if st.mode == "rule":
            assert self.fit is not None
            Kd = self.fit(Kp)
        else:
            Kd, wn, zeta, pole = (ca.SX.sym(n) for n in ("Kd", "omega_n", "zeta", "p"))
            extra = [Kd, wn, zeta, pole]
            for residual in self._damping_residuals(Kp, Kd, wn, zeta, pole):
                add(residual, 0.0, 0.0)
        # parameters: loads, design load, weight, requirement levels
        P_loads = ca.SX.sym("I_l", n_s)
        P_design = ca.SX.sym("I_design")
        P_weight = ca.SX.sym("weight")
        names = st.requirements
        P_levels = ca.SX.sym("levels", len(names))
        level = {n: P_levels[i] for i, n in enumerate(names)}

        d_l = st.d_l
        maps = {n: casadi_map(self.spec, n) for n in ("H_ry", "H_qly", "L", "H_ru", "H_dy", "H_ny")}
        nominal_ru = casadi_map(self.spec, "H_ru", nominal=True)
        dc_ry = casadi_dc_value(self.spec, "H_ry", d_l=d_l)

        def mag2(fn: ca.Function, omega: Any, I_l: Any) -> ca.SX:
            w = ca.vec(omega).T
            re, im = fn.map(w.numel())(w, Kp, Kd, wc, I_l, d_l)
            return re * re + im * im

        def value(fn: ca.Function, omega: Any, I_l: Any) -> tuple[ca.SX, ca.SX]:
            re, im = fn(omega, Kp, Kd, wc, I_l, d_l)
            return re, im

        band_below, band_above, band_requirement = bands(st.grid[2])
        self._bands = (band_below, band_requirement)
        P_first = ca.SX.sym("band_first", band_below.size)
        n_min = n_s if "bandwidth_min" in level else 0
        P_minimum = ca.SX.sym("band_minimum", band_requirement.size, n_min)
        self._bandwidth_rows: list[slice] = []
        # objective: omega_b at the design load, omega_0 of H_qly
        wb, w0 = ca.exp(lwb), ca.exp(lw0)
        half_dc2 = 0.5 * dc_ry(Kp, Kd, wc, P_design) ** 2
        add(mag2(maps["H_ry"], wb, P_design) / half_dc2 - 1.0, 0.0, 0.0)
        add(mag2(maps["H_ry"], wb * P_first, P_design) / half_dc2 - 1.0, BAND_MARGIN, math.inf)
        add(mag2(maps["H_qly"], w0, P_design) - 1.0, 0.0, 0.0)
        add(mag2(maps["H_qly"], w0 * band_below, P_design) - 1.0, -math.inf, 0.0)
        f = P_weight / wb + (1.0 - P_weight) / w0

        grid = np.geomspace(st.grid[0], st.grid[1], st.grid[2])
        for i in range(n_s):
            I_l = P_loads[i]
            wg = ca.exp(lwg[i])
            add(mag2(maps["L"], wg, I_l) - 1.0, 0.0, 0.0)
            add(mag2(maps["L"], wg * band_above, I_l) - 1.0, -math.inf, 0.0)
            re, im = value(maps["L"], wg, I_l)
            if "phase_margin_deg" in level:
                add(re + ca.cos(level["phase_margin_deg"] * math.pi / 180.0), 0.0, math.inf)
            if "delay_margin_s" in level:
                add(math.pi + ca.atan2(im, re) - wg * level["delay_margin_s"], 0.0, math.inf)
            if "bandwidth_min" in level:  # rows freed by solve() where the load is the design load
                half = 0.5 * dc_ry(Kp, Kd, wc, I_l) ** 2
                band = level["bandwidth_min"] * P_minimum[:, i]
                start = sum(e.numel() for e in g)
                add(mag2(maps["H_ry"], band, I_l) / half - 1.0, BAND_MARGIN, math.inf)
                self._bandwidth_rows.append(slice(start, start + band.numel()))
            for key, name in (("peak_ry_max_db", "H_ry"), ("peak_dy_max_db", "H_dy"),
                              ("peak_ny_max_db", "H_ny")):
                if key in level:
                    add(mag2(maps[name], grid, I_l) / 10.0 ** (level[key] / 10.0) - 1.0, -math.inf, 0.0)
            if "effort_max_db" in level and st.effort_map == "loaded":
                add(mag2(maps["H_ru"], grid, I_l) / 10.0 ** (level["effort_max_db"] / 10.0) - 1.0,
                    -math.inf, 0.0)
        P_refine = ca.SX.sym("omega_refine", N_REFINE)
        if "effort_max_db" in level and st.effort_map == "nominal" and self.effort_rule is None:
            bound = 10.0 ** (level["effort_max_db"] / 10.0)
            add(mag2(nominal_ru, grid, 1.0) / bound - 1.0, -math.inf, 0.0)
            # samples the tuner places around the exact peak when the check finds it between grid points
            add(mag2(nominal_ru, P_refine, 1.0) / bound - 1.0, -math.inf, 0.0)
            add((self.spec.lam + Kp) ** 2 / bound - 1.0, -math.inf, 0.0)  # |H_ru^n(j inf)|

        x = ca.vertcat(Kp, lwc, lwg, lwb, lw0, *extra)
        p = ca.vertcat(P_loads, P_design, P_weight, P_levels, P_refine, P_first, ca.vec(P_minimum))
        self.extra_x = slice(x.numel(), x.numel())
        if builder is not None:  # appended last, so the report's layout and row slices stay put
            ext = self.extension = builder(Kp, Kd, wc)
            self.extra_x = slice(x.numel(), x.numel() + ext.x.numel())
            x, p = ca.vertcat(x, ext.x), ca.vertcat(p, ext.p)
            g.append(ext.g)
            lbg.append(ext.lbg)
            ubg.append(ext.ubg)
            f = f if ext.objective is None else ext.objective
            f = f if ext.objective_term is None else f + ext.objective_term
        self._n_x = x.numel()
        self._n_s = n_s
        self._levels = names
        nlp = {"x": x, "p": p, "f": f, "g": ca.vertcat(*g)}
        self.functions = {
            "f": ca.Function("f", [x, p], [f]),
            "g": ca.Function("g", [x, p], [nlp["g"]]),
            "grad_f": ca.Function("grad_f", [x, p], [ca.gradient(f, x)]),
            "jac_g": ca.Function("jac_g", [x, p], [ca.jacobian(nlp["g"], x)]),
        }
        if self.plugin == "ipopt":
            opts: dict[str, Any] = {
                "ipopt.print_level": 0,
                "print_time": False,
                "ipopt.sb": "yes",
                "ipopt.tol": 1e-10,
                "ipopt.max_iter": 500,
                # adaptive barrier updates: 8 instead of 22 iterations on the paper problem and the
                # same optima on the whole catalogue; in mode "free" it stopped at a worse KKT point
                # of the paper problem (objective 0.03032 vs 0.02999), so that mode stays monotone
                "ipopt.mu_strategy": "adaptive" if st.mode == "rule" else "monotone",
                **{k if k.startswith("ipopt.") else f"ipopt.{k}": v for k, v in ipopt_options.items()},
            }
        else:  # e.g. CasADi's sqpmethod with a QP solver shipped in the wheel
            opts = {"print_time": False, **self._plugin_options}
        self.solver = ca.nlpsol("seaopt", self.plugin, nlp, opts)
        self._lbg = np.concatenate(lbg)
        self._ubg = np.concatenate(ubg)
        self._kd = ca.Function("Kd", [x], [Kd])

    def _damping_residuals(self, Kp: ca.SX, Kd: ca.SX, wn: ca.SX, zeta: ca.SX, pole: ca.SX) -> list[ca.SX]:
        nom = self.spec.nominal
        chi = polyadd(list(nom.den), polymul(list(nom.torque_num), [Kd, Kp]))
        lead = chi[0]
        target = polymul([1.0, 2.0 * zeta * wn, wn * wn], [1.0, pole])
        # relative residuals of the monic cubic's coefficients
        return [(chi[k] / lead - target[k]) / (abs(float(nom.den[k] / nom.den[0])) + 1.0)
                for k in range(1, 4)]

    # ------------------------------------------------------------------ solving
    def parameters(self, problem: TuningProblem, samples: Samples | None = None,
                   extra_p: np.ndarray | None = None) -> np.ndarray:
        """Parameter vector of ``problem`` (its loads, levels and weight) for this structure.

        ``samples``: positions of the parametric samples (default: :meth:`default_samples`,
        i.e. no refinement). ``extra_p``: values of the extension's parameters (required
        when it has any).
        """
        if NLPStructure.of(problem, self.structure.mode, self.structure.damping) != self.structure:
            raise ValueError("problem has a different structure; build a new TuningNLP for it")
        active = problem.requirements.active()
        levels = [active[n] for n in self._levels]
        s = self.full_samples(samples)
        assert s.effort is not None and s.first is not None and s.minimum is not None  # filled in
        minimum = s.minimum if "bandwidth_min" in self._levels else s.minimum[:0]
        return np.concatenate([
            [ld.I_l for ld in problem.loads],
            [problem.objective.design_load.I_l, problem.objective.weight],
            levels,
            s.effort,
            s.first,
            minimum.ravel(),  # row-major (scenario, sample) = CasADi's column-major (sample, scenario)
            self._extra_p(extra_p),
        ])

    def default_samples(self) -> Samples:
        """The samples of an unrefined NLP (the bands of :func:`bands`, effort samples over the grid)."""
        first, minimum = self._bands
        return Samples(
            effort=np.geomspace(self.structure.grid[0], self.structure.grid[1], N_REFINE),
            first=first.copy(),
            minimum=np.tile(minimum, (self._n_s, 1)),
        )

    def full_samples(self, samples: Samples | None) -> Samples:
        """``samples`` with the defaults filled in, checked against this NLP's shapes."""
        default = self.default_samples()
        if samples is None:
            return default
        out = {}
        for name, upper in (("effort", math.inf), ("first", 1.0), ("minimum", 1.0)):
            given, base = getattr(samples, name), getattr(default, name)
            value = base if given is None else np.asarray(given, dtype=float)
            if value.shape != base.shape:
                raise ValueError(f"`samples.{name}` must have shape {base.shape}, got {value.shape}")
            if not np.all((value > 0.0) & (value <= upper)):
                raise ValueError(f"`samples.{name}` must lie in (0, {upper:g}], got {value}")
            out[name] = value
        return Samples(**out)

    def _extra_p(self, extra_p: np.ndarray | None) -> np.ndarray:
        n = 0 if self.extension is None else self.extension.p.numel()
        if extra_p is None and n == 0:
            return np.zeros(0)
        values = np.asarray([] if extra_p is None else extra_p, dtype=float).ravel()
        if values.size != n:
            raise ValueError(f"`extra_p` must have {n} entries (the extension's), got {values.size}")
        return values

    def bounds(self, problem: TuningProblem) -> tuple[np.ndarray, np.ndarray]:
        """Box bounds of the decision vector from ``problem.bounds``."""
        b = problem.bounds
        wc_lo = max(b.wc[0], 1e-3 * b.wc[1])  # wc = 0 is no DOB at all; keep the log finite
        lo = [b.Kp[0], math.log(wc_lo)] + [math.log(1e-2)] * self._n_s + [math.log(1e-2)] * 2
        hi = [b.Kp[1], math.log(b.wc[1])] + [math.log(1e7)] * self._n_s + [math.log(1e7)] * 2
        active = problem.requirements.active()
        if self.effort_rule is not None:
            lo_kp, hi_kp = lo[0], min(hi[0], self.kp_max(active["effort_max_db"]))
            hi[0] = max(hi_kp, lo_kp)  # an empty interval is reported by solve(), not by IPOPT
        if "bandwidth_min" in active and problem.objective.design_load in problem.loads:
            lo[2 + self._n_s] = max(lo[2 + self._n_s], math.log(active["bandwidth_min"]))
        if self.structure.mode == "free":
            zeta_lo = problem.damping_ratio
            zeta_hi = problem.damping_ratio if self.structure.damping == "equal" else 10.0
            lo += [b.Kd[0], 1e-3, zeta_lo, 1e-3]
            hi += [b.Kd[1], 1e7, zeta_hi, 1e9]
        if self.extension is not None:
            return np.concatenate([lo, self.extension.lbx]), np.concatenate([hi, self.extension.ubx])
        return np.asarray(lo), np.asarray(hi)

    def constraint_bounds(self, problem: TuningProblem) -> tuple[np.ndarray, np.ndarray]:
        """``(lbg, ubg)`` for ``problem``.

        The minimum-bandwidth band of a scenario whose load is the design load is
        freed (``lbg = -inf``): there the bound ``omega_b >= omega_min`` of
        :meth:`bounds` states the requirement on the objective's own first crossing.
        """
        lbg = self._lbg.copy()
        design = problem.objective.design_load
        for ld, rows in zip(problem.loads, self._bandwidth_rows, strict=False):
            if ld == design:
                lbg[rows] = -math.inf
        return lbg, self._ubg.copy()

    def kp_max(self, level_db: float) -> float:
        """Largest ``K_p`` whose exact nominal effort is within ``level_db`` (cached per level)."""
        if self.effort_rule is None:
            raise ValueError("the nominal effort is sampled in this NLP, not a bound on K_p")
        if level_db not in self._kp_max:
            self._kp_max[level_db] = self.effort_rule.kp_max(level_db)
        return self._kp_max[level_db]

    def effort_infeasible(self, problem: TuningProblem) -> bool:
        """Whether no ``K_p`` in ``problem``'s bounds meets the exact nominal-effort bound."""
        level = problem.requirements.active().get("effort_max_db")
        if self.effort_rule is None or level is None:
            return False
        return self.kp_max(level) < problem.bounds.Kp[0]

    def start(
        self, Kp: float, Kd: float, wc: float, omega_g: list[float], omega_b: float, omega_0: float,
        cubic: tuple[float, float, float] | None = None, extra_x0: np.ndarray | None = None,
    ) -> np.ndarray:
        """Decision vector at a design whose crossovers are known (from the exact metrics).

        ``extra_x0`` starts the extension's variables (default: its :attr:`Extension.x0`).
        """
        x = [Kp, math.log(wc)] + [math.log(w) for w in omega_g] + [math.log(omega_b), math.log(omega_0)]
        if self.structure.mode == "free":
            assert cubic is not None
            x += [Kd, *cubic]
        if self.extension is None:
            if extra_x0 is not None and np.size(extra_x0):
                raise ValueError("`extra_x0` given, but this NLP has no extension")
            return np.asarray(x, dtype=float)
        ext = self.extension
        x0 = ext.x0 if extra_x0 is None else np.asarray(extra_x0, dtype=float).ravel()
        if x0.size != ext.x.numel():
            raise ValueError(f"`extra_x0` must have {ext.x.numel()} entries, got {x0.size}")
        return np.concatenate([x, x0])

    def solve(self, x0: np.ndarray, problem: TuningProblem, samples: Samples | None = None,
              extra_p: np.ndarray | None = None) -> RawSolve:
        """Solve from ``x0`` with the parameters and bounds of ``problem`` (no rebuild).

        ``x0`` includes the extension's variables (:meth:`start`); ``samples`` places the
        parametric samples and ``extra_p`` holds the values of the extension's parameters
        (see :meth:`parameters`).
        """
        t0 = time.perf_counter()
        lbx, ubx = self.bounds(problem)
        x0 = np.clip(x0, lbx, ubx)
        if self.effort_infeasible(problem):
            return self._effort_infeasible(x0, time.perf_counter() - t0)
        p = self.parameters(problem, samples, extra_p)
        lbg = self.constraint_bounds(problem)[0]
        sol = self.solver(x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=self._ubg)
        elapsed = time.perf_counter() - t0
        self.solves += 1
        stats = self.solver.stats()
        x = np.asarray(sol["x"]).ravel()
        gval = np.asarray(sol["g"]).ravel()
        viol = float(max(0.0, np.max(lbg - gval, initial=0.0), np.max(gval - self._ubg, initial=0.0)))
        viol = max(viol, float(np.max(np.maximum(lbx - x, x - ubx), initial=0.0)))
        # IPOPT relaxes bounds by ~1e-8 internally (and does not project failed solves back)
        x = np.clip(x, lbx, ubx)
        n_s = self._n_s
        return RawSolve(
            x=x,
            Kp=float(x[0]),
            Kd=float(self._kd(x)),
            wc=float(math.exp(x[1])),
            objective=float(sol["f"]),
            return_status=str(stats.get("return_status", "unknown")),  # sqpmethod reports this too
            success=bool(stats.get("success", False)),
            iterations=int(stats.get("iter_count", -1)),
            solve_s=elapsed,
            omega_b=float(math.exp(x[2 + n_s])),
            omega_0=float(math.exp(x[3 + n_s])),
            max_violation=viol,
        )

    def _effort_infeasible(self, x0: np.ndarray, elapsed: float) -> RawSolve:
        """No solve: the effort bound excludes every ``K_p``; ``x0`` has ``K_p`` at its lower bound."""
        self.solves += 1
        n_s = self._n_s
        return RawSolve(
            x=x0, Kp=float(x0[0]), Kd=float(self._kd(x0)), wc=float(math.exp(x0[1])), objective=math.nan,
            return_status=EFFORT_INFEASIBLE, success=False, iterations=0, solve_s=elapsed,
            omega_b=float(math.exp(x0[2 + n_s])), omega_0=float(math.exp(x0[3 + n_s])),
            max_violation=math.inf,
        )
