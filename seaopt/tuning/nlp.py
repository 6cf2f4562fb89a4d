"""The tuning problem as a CasADi nonlinear program, assembled goal by goal.

The NLP has named blocks (:class:`~seaopt.goals.context.RowBuilder`): decision variables
``Kp``, ``log_wc`` (in mode ``"free"`` also ``Kd`` and the damping cubic's factors), the
objective's first crossings ``log_omega_b``, ``log_omega_0`` and whatever the goals add
(e.g. ``log_omega_g``, the last gain crossover per scenario); parameters ``I_l`` (the loads),
``I_design``, ``weight``, one ``level:<key>`` per goal and the movable samples; rows named by
their owner. Every requirement is a smooth function of the design on frequency grids; no grid
index is ever selected and no branch depends on a value.

Objective (report eq. 14) at the design load
    ``omega_b`` and ``omega_0`` (in log scale) with ``|H_ry(j omega_b)|^2 = |H_ry(0)|^2 / 2``
    and ``|H_ry(j omega_b sigma)|^2 >= |H_ry(0)|^2 / 2`` on a band ``sigma`` in ``[1e-3, 0.99]``
    scaled by the variable itself, so ``omega_b`` is the *first* crossing (likewise ``|H_qly|
    <= 1`` below ``omega_0``). ``H_ry(0)`` is the exact symbolic DC limit. The band's ratios are
    movable samples (:mod:`seaopt.tuning.exchange`).
Goals
    each adds its own rows, variables, parameters and bound rules
    (:meth:`seaopt.goals.base.Goal.rows`); their forms are stated in their modules
    (:mod:`seaopt.goals.margins`, :mod:`~seaopt.goals.bandwidth`, :mod:`~seaopt.goals.effort`,
    :mod:`~seaopt.goals.peaks`).
Damping
    ``Kd = fit(Kp)`` (mode ``"rule"``: the report's polynomial fit), or ``Kd`` free with the
    nominal PD loop's cubic factored as ``(s^2 + 2 zeta w_n s + w_n^2)(s + p)`` by coefficient
    matching (three equalities, exact) and ``zeta >= zeta_min`` or ``zeta = zeta_min``.
Stability
    is never claimed from samples: the exact check computes the poles.
Extensions
    another formulation (e.g. :mod:`seaopt.robust.mu_nlp`) appends its own variables,
    parameters, rows and objective through :class:`~seaopt.tuning.nlp_extension.Extension`.

Plant variants
    (``problem.uncertainty.variants``) repeat every goal's rows on each variant's loop at every
    load (:meth:`~seaopt.goals.context.RowBuilder.for_plant`: the same design, loads and levels,
    names prefixed ``plant<i>/``); the objective stays the nominal plant's.

The NLP is built once per *structure* (mode, number of scenarios, free or viscous load, the
goals' structure, grid size, loop delay, the plant variants). Loads, the design load, goal
levels, the weight and the sample positions are CasADi parameters and the bounds are solver
arguments, so changing any of them re-solves without rebuilding.
"""

from __future__ import annotations

import functools
import math
import time
from typing import Any

import casadi as ca
import numpy as np

from ..goals.context import Block, RowBuilder, StartContext
from ..goals.sampling import BAND_MARGIN, Samples
from ..loop.damping import DampingFit
from ..loop.responses import LoopSpec
from ..problem import TuningProblem
from .backends import Plugin, Solvers
from .backends import ipopt_options as ipopt_options_of
from .damping_rows import add_free_damping
from .nlp_extension import Extension, ExtensionBuilder
from .samples import default_samples, full_samples, start_samples
from .stability_rows import add_stability_rows
from .status import PROVEN_INFEASIBLE
from .structure import Mode, NLPStructure, RawSolve

__all__ = ["Mode", "NLPStructure", "TuningNLP", "RawSolve", "PROVEN_INFEASIBLE"]

class TuningNLP:
    """A built CasADi tuning problem that re-solves with new parameters.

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
    plugin : {"sqpmethod", "ipopt"}
        ``"sqpmethod"``: CasADi's SQP with qpOASES, and IPOPT where it does not converge
        (:mod:`seaopt.tuning.backends`); ``"ipopt"``: IPOPT alone.
    plugin_options : dict, optional
        Options of the SQP (default :data:`~seaopt.tuning.backends.SQP_OPTIONS`).
    fallback : bool
        Whether IPOPT repeats a solve the SQP did not converge on.
    extension : ExtensionBuilder, optional
        Called once with the symbolic design ``(Kp, Kd, wc)``; its
        :class:`~seaopt.tuning.nlp_extension.Extension` is appended to this NLP (variables after
        the goals', rows after the goals'). A :class:`~seaopt.tuning.solve.Tuner` builds and caches
        plain NLPs only: build an extended NLP directly, as :class:`seaopt.robust.mu_nlp.MuNLP` does.

    Attributes
    ----------
    builder : RowBuilder
        The named variable, parameter and row blocks (``builder.variables`` etc.).
    plant_states : list of dict
        The per-goal state of each plant variant's builder (:meth:`RowBuilder.for_plant`).
    functions : dict of str to casadi.Function
        ``f(x, p)``, ``g(x, p)``, ``grad_f(x, p)`` and ``jac_g(x, p)`` for other solvers (made on
        first use, outside :attr:`build_s`).
    solvers : Solvers
        The CasADi solvers a solve runs.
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
        plugin: Plugin = "sqpmethod",
        plugin_options: dict[str, Any] | None = None,
        extension: ExtensionBuilder | None = None,
        fallback: bool = True,
    ) -> None:
        if mode == "rule" and fit is None:
            raise ValueError("mode 'rule' needs the damping fit")
        self.structure = NLPStructure.of(problem, mode, damping)
        self.spec: LoopSpec = problem.spec()
        self.fit = fit
        self.plant = problem.plant
        self.plugin = plugin
        self._plugin_options = plugin_options
        self._fallback = fallback
        t0 = time.perf_counter()
        self.extension: Extension | None = None
        self._build(problem, ipopt_options or {}, extension)
        self._build_s = time.perf_counter() - t0 - self.solvers.build_s

    @functools.cached_property
    def functions(self) -> dict[str, ca.Function]:
        """``f``, ``g``, ``grad_f`` and ``jac_g`` of ``(x, p)`` for other solvers (made on first use)."""
        x, p, f, g = (self._nlp[k] for k in ("x", "p", "f", "g"))
        return {
            "f": ca.Function("f", [x, p], [f]),
            "g": ca.Function("g", [x, p], [g]),
            "grad_f": ca.Function("grad_f", [x, p], [ca.gradient(f, x)]),
            "jac_g": ca.Function("jac_g", [x, p], [ca.jacobian(g, x)]),
        }

    @property
    def build_s(self) -> float:
        """Time spent building this NLP [s]: its functions and every solver built so far."""
        return self._build_s + self.solvers.build_s

    # ----------------------------------------------------------------- building
    def _build(self, problem: TuningProblem, ipopt_options: dict[str, Any],
               extension: ExtensionBuilder | None) -> None:
        st = self.structure
        b = self._design_variables(problem)
        f = self._objective(b)
        for goal in problem.requirements:
            b.current = goal
            goal.rows(b)
        b.current = None
        add_stability_rows(b)
        self.plant_states: list[dict[str, Any]] = []
        for i, spec in enumerate(problem.variant_specs(), start=1):
            sub = b.for_plant(spec, i)
            self._plant_rows(sub, problem)
            self.plant_states.append(sub.state)
        if problem.requirements.soft:  # systune's form: the worst normalised soft goal, hard goals as rows
            f = b.soft_bound()
        b.layout()
        self.builder = b
        x = ca.vertcat(*(blk.expr for blk in b.variables))
        p = ca.vertcat(*(ca.vec(blk.expr) for blk in b.parameters))
        g = [blk.expr for blk in b.rows]
        lbg = [blk.lo for blk in b.rows]
        ubg = [blk.hi for blk in b.rows]
        self.extra_x = slice(x.numel(), x.numel())
        if extension is not None:  # appended last, so the goals' layout and row slices stay put
            ext = self.extension = extension(b.Kp, b.Kd, b.wc)
            self.extra_x = slice(x.numel(), x.numel() + ext.x.numel())
            x, p = ca.vertcat(x, ext.x), ca.vertcat(p, ext.p)
            g.append(ext.g)
            lbg.append(ext.lbg)
            ubg.append(ext.ubg)
            f = f if ext.objective is None else ext.objective
            f = f if ext.objective_term is None else f + ext.objective_term
        # one expression graph with its common subexpressions merged (the scenarios and goals
        # share responses): a quarter fewer instructions in the Hessian, the same values
        fg = ca.cse(ca.vertcat(f, *g))
        self._nlp = nlp = {"x": x, "p": p, "f": fg[0], "g": fg[1:]}
        self.solvers = Solvers(nlp, self.plugin, ipopt_options_of(st.mode, ipopt_options),
                               self._plugin_options, self._fallback)
        self._lbg = np.concatenate(lbg) if lbg else np.zeros(0)
        self._ubg = np.concatenate(ubg) if ubg else np.zeros(0)
        self._kd = ca.Function("Kd", [x], [b.Kd])

    @staticmethod
    def _plant_rows(b: RowBuilder, problem: TuningProblem) -> None:
        """Every goal's rows on a plant variant (a goal of the nominal loop alone has none there)."""
        for goal in problem.requirements:
            if goal.per_scenario:
                b.current = goal
                goal.rows(b)
        b.current = None
        add_stability_rows(b)

    def _design_variables(self, problem: TuningProblem) -> RowBuilder:
        """``K_p``, ``log w_c`` (and in mode "free" ``K_d`` with the damping cubic's factors)."""
        st = self.structure
        Kp = ca.SX.sym("Kp")
        lwc = ca.SX.sym("log_wc")
        if st.mode == "rule":
            assert self.fit is not None
            Kd: Any = self.fit(Kp)
        else:
            Kd = ca.SX.sym("Kd")
        grid = np.geomspace(st.grid[0], st.grid[1], st.grid[2])
        b = RowBuilder(self.spec, st.n_scenarios, st.d_l, grid, Kp, Kd, ca.exp(lwc), self.fit)
        b.variables.append(_block("Kp", Kp, lambda s: np.array([s.design.Kp])))
        b.variables.append(_block("log_wc", lwc, lambda s: np.array([math.log(s.design.wc)])))
        if st.mode == "free":
            add_free_damping(b, self.spec)
        return b

    def _objective(self, b: RowBuilder) -> ca.SX:
        """Report eq. 14 at the design load, with the first crossings as variables."""
        lwb = b.variable("log_omega_b", 1, math.log(1e-2), math.log(1e7),
                         start=lambda s: np.log([_finite(s.design_point.bandwidth)]))
        lw0 = b.variable("log_omega_0", 1, math.log(1e-2), math.log(1e7),
                         start=lambda s: np.log([_finite(s.design_point.w0db)]))
        design, weight = b.parameter("I_design", 1), b.parameter("weight", 1)
        first = b.sample("objective:band", b.bands[0], upper=1.0)
        wb, w0 = ca.exp(lwb), ca.exp(lw0)
        half_dc2 = 0.5 * b.dc("H_ry", design) ** 2
        b.add("objective:bandwidth", b.mag2("H_ry", wb, design) / half_dc2 - 1.0, 0.0, 0.0)
        b.add("objective:bandwidth_band", b.mag2("H_ry", wb * first, design) / half_dc2 - 1.0,
              BAND_MARGIN, math.inf)
        b.add("objective:transparency", b.mag2("H_qly", w0, design) - 1.0, 0.0, 0.0)
        b.add("objective:transparency_band", b.mag2("H_qly", w0 * b.bands[0], design) - 1.0, -math.inf, 0.0)
        return weight / wb + (1.0 - weight) / w0

    # ------------------------------------------------------------------ parameters and bounds
    def _check_structure(self, problem: TuningProblem) -> None:
        if NLPStructure.of(problem, self.structure.mode, self.structure.damping) != self.structure:
            raise ValueError("problem has a different structure; build a new TuningNLP for it")

    def parameters(self, problem: TuningProblem, samples: Samples | None = None,
                   extra_p: np.ndarray | None = None) -> np.ndarray:
        """Parameter vector of ``problem`` (its loads, levels and weight) for this structure.

        ``samples``: positions of the movable samples (default: :meth:`default_samples`,
        i.e. no refinement). ``extra_p``: values of the extension's parameters (required
        when it has any).
        """
        self._check_structure(problem)
        s = self.full_samples(samples)
        values: dict[str, Any] = {
            "I_l": [ld.I_l for ld in problem.loads],
            "I_design": [problem.objective.design_load.I_l],
            "weight": [problem.objective.weight],
            **{f"level:{g.key}": [g.level] for g in problem.requirements},
            **s.values,
        }
        parts = [np.asarray(values[blk.name], dtype=float).ravel(order="F")
                 for blk in self.builder.parameters]
        return np.concatenate([*parts, self._extra_p(extra_p)])

    def default_samples(self) -> Samples:
        """The movable samples of an unrefined NLP, by name."""
        return default_samples(self.builder.parameters)

    def start_samples(self, context: StartContext) -> Samples | None:
        """The samples with a start rule at a start design (``None``: no sample has one)."""
        return start_samples(self.builder.parameters, context)

    def full_samples(self, samples: Samples | None) -> Samples:
        """``samples`` with the defaults filled in, checked against this NLP's shapes."""
        return full_samples(self.builder.parameters, samples)

    def _extra_p(self, extra_p: np.ndarray | None) -> np.ndarray:
        n = 0 if self.extension is None else self.extension.p.numel()
        if extra_p is None and n == 0:
            return np.zeros(0)
        values = np.asarray([] if extra_p is None else extra_p, dtype=float).ravel()
        if values.size != n:
            raise ValueError(f"`extra_p` must have {n} entries (the extension's), got {values.size}")
        return values

    def bounds(self, problem: TuningProblem) -> tuple[np.ndarray, np.ndarray]:
        """Box bounds of the decision vector from ``problem.bounds`` and the goals' bound rules."""
        b, blocks = problem.bounds, self.builder
        lo = np.concatenate([blk.lo for blk in blocks.variables])
        hi = np.concatenate([blk.hi for blk in blocks.variables])
        wc_lo = max(b.wc[0], 1e-3 * b.wc[1])  # wc = 0 is no DOB at all; keep the log finite
        box = {"Kp": b.Kp, "log_wc": (math.log(wc_lo), math.log(b.wc[1]))}
        if self.structure.mode == "free":
            zeta_hi = problem.damping_ratio if self.structure.damping == "equal" else 10.0
            box["Kd"] = b.Kd
            lo[blocks.x_index("damping_cubic")] = [1e-3, problem.damping_ratio, 1e-3]
            hi[blocks.x_index("damping_cubic")] = [1e7, zeta_hi, 1e9]
        for name, (a, c) in box.items():
            lo[blocks.x_index(name)], hi[blocks.x_index(name)] = a, c
        for rule in blocks.bound_rules:
            rule(problem, lo, hi)
        if self.extension is not None:
            return np.concatenate([lo, self.extension.lbx]), np.concatenate([hi, self.extension.ubx])
        return lo, hi

    def constraint_bounds(self, problem: TuningProblem) -> tuple[np.ndarray, np.ndarray]:
        """``(lbg, ubg)`` for ``problem`` after the goals' row rules (e.g. rows freed at the design load)."""
        lbg = self._lbg.copy()
        for rule in self.builder.row_rules:
            rule(problem, lbg)
        return lbg, self._ubg.copy()

    def certificate(self, problem: TuningProblem) -> str | None:
        """Why an exact bound proves ``problem`` infeasible before any solve, or ``None``."""
        for rule in self.builder.certificates:
            reason = rule(problem)
            if reason is not None:
                return reason
        return None

    # ------------------------------------------------------------------ solving
    def start(self, context: StartContext, extra_x0: np.ndarray | None = None) -> np.ndarray:
        """Decision vector at a design whose exact metrics are known (every block's start rule).

        ``extra_x0`` starts the extension's variables (default: its :attr:`Extension.x0`).
        """
        x = np.concatenate([np.asarray(blk.start(context), dtype=float).ravel()  # type: ignore[misc]
                            for blk in self.builder.variables])
        if self.extension is None:
            if extra_x0 is not None and np.size(extra_x0):
                raise ValueError("`extra_x0` given, but this NLP has no extension")
            return x
        ext = self.extension
        x0 = ext.x0 if extra_x0 is None else np.asarray(extra_x0, dtype=float).ravel()
        if x0.size != ext.x.numel():
            raise ValueError(f"`extra_x0` must have {ext.x.numel()} entries, got {x0.size}")
        return np.concatenate([x, x0])

    def solve(self, x0: np.ndarray, problem: TuningProblem, samples: Samples | None = None,
              extra_p: np.ndarray | None = None, stated: TuningProblem | None = None) -> RawSolve:
        """Solve from ``x0`` with the parameters and bounds of ``problem`` (no rebuild).

        ``x0`` includes the extension's variables (:meth:`start`); ``samples`` places the
        movable samples and ``extra_p`` holds the values of the extension's parameters
        (see :meth:`parameters`). The levels are used as given: pass
        :func:`seaopt.tuning.solve.backed_off` of the stated problem, and the stated one as
        ``stated``: the certificates decide on its levels (a backed-off level can step past
        the limit a proof compares with; default: ``problem``).
        """
        t0, build_s = time.perf_counter(), self.solvers.build_s
        lbx, ubx = self.bounds(problem)
        x0 = np.clip(x0, lbx, ubx)
        reason = self.certificate(problem if stated is None else stated)
        if reason is not None:
            return self._raw(x0, math.nan, PROVEN_INFEASIBLE, False, 0, time.perf_counter() - t0, math.inf,
                             {}, reason)
        p = self.parameters(problem, samples, extra_p)
        lbg = self.constraint_bounds(problem)[0]
        solved = self.solvers.solve(x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=self._ubg)
        sol, stats = solved.solution, solved.stats
        elapsed = time.perf_counter() - t0 - (self.solvers.build_s - build_s)  # IPOPT's build on first use
        x = np.asarray(sol["x"]).ravel()
        gval = np.asarray(sol["g"]).ravel()
        viol = float(max(0.0, np.max(lbg - gval, initial=0.0), np.max(gval - self._ubg, initial=0.0)))
        viol = max(viol, float(np.max(np.maximum(lbx - x, x - ubx), initial=0.0)))
        multipliers = self.builder.multipliers(np.asarray(sol["lam_g"]), np.asarray(sol["lam_x"]))
        # IPOPT relaxes bounds by ~1e-8 internally (and does not project failed solves back)
        x = np.clip(x, lbx, ubx)
        return self._raw(x, float(sol["f"][0]), str(stats.get("return_status", "unknown")),
                         bool(stats.get("success", False)), int(stats.get("iter_count", -1)), elapsed, viol,
                         multipliers, None, solved.solver)

    def _raw(self, x: np.ndarray, objective: float, status: str, success: bool, iterations: int,
             elapsed: float, viol: float, multipliers: dict[str, float], certificate: str | None,
             solver: str = "exact bound") -> RawSolve:
        at = self.builder.x_index
        return RawSolve(
            x=x, Kp=float(x[at("Kp")][0]), Kd=float(self._kd(x)), wc=float(math.exp(x[at("log_wc")][0])),
            objective=objective, return_status=status, success=success, iterations=iterations,
            solve_s=elapsed, omega_b=float(math.exp(x[at("log_omega_b")][0])),
            omega_0=float(math.exp(x[at("log_omega_0")][0])), max_violation=viol, multipliers=multipliers,
            certificate=certificate, solver=solver,
        )


def _block(name: str, expr: ca.SX, start: Any) -> Block:
    n = expr.numel()
    return Block(name, expr, np.full(n, -math.inf), np.full(n, math.inf), start=start)


def _finite(w: float) -> float:
    return w if math.isfinite(w) and w > 0.0 else 10.0
