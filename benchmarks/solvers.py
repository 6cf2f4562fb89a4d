"""Compare NLP solvers on the benchmark catalogue: time, iterations, evaluations, exact quality.

Usage::

    python benchmarks/solvers.py [--quick] [--repeats 5] [--budget 30] [--brute 40] [--seed 0]
                                 [--problems paper paper_robust ...] [--out benchmarks/results]

Solvers (every one starts from seaopt's 10 x 10 gridded guess, and every returned design is
judged by the exact evaluator ``seaopt.evaluate(..., check=False)`` on the original problem):

a  ipopt-exact     seaopt's TuningNLP with IPOPT alone (exact CasADi Hessian; seaopt's solver
                   before the SQP of (h))
b  ipopt-lbfgs     the same NLP, IPOPT with ``hessian_approximation = limited-memory``
c  sqpmethod-qrqp  the same NLP, CasADi's sqpmethod with the qrqp QP solver
d  scipy-slsqp     scipy SLSQP on the same decision vector, bounds and constraint rows, fed with
                   the CasADi f / grad_f / g / jac_g of (a)
e  scipy-trust-constr  the same for trust-constr (sparse Jacobian, BFGS Hessians)
f  slsqp-fd-numpy  "what a hand-written script does": SLSQP over ``[Kp, wc]`` with the exact numpy
                   metrics of ``seaopt.evaluate`` as objective and requirement slacks, gradients by
                   SLSQP's own finite differences
g  brute-force     an N x N grid over the bounds (Kd from the damping fit), exact evaluator: the
                   optimality reference (run once, not repeated)
h  sqpmethod-qpoases  seaopt's solver: CasADi's sqpmethod with qpOASES (exact Hessian), here without
                   the IPOPT fallback that seaopt adds where it does not converge

Times are wall-clock medians over the repeats; each (solver, problem) cell stops repeating early
once its accumulated time exceeds ``--budget`` seconds (the count ``n`` is reported). Build time
(NLP construction) is reported apart from solve time; (d) and (e) use the functions built with (a).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import statistics
import sys
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from _common import finished, host, jsonable, machine, md_table  # benchmarks/_common.py, beside this script
from scipy import optimize, sparse

from seaopt import evaluate
from seaopt.problem import Grid, TuningProblem, load_problem
from seaopt.tuning.guess import grid_bounds, grid_guess
from seaopt.tuning.nlp import TuningNLP
from seaopt.tuning.solve import Tuner, backed_off
from seaopt.tuning.status import IPOPT_STATUS

HERE = Path(__file__).resolve().parent
PROBLEMS = HERE.parent / "problems"
DEFAULT_OUT = HERE / "results"

SQP_OPTIONS: dict[str, Any] = {
    "qpsol": "qrqp",
    "qpsol_options": {"print_iter": False, "print_header": False, "print_info": False},
    "print_iteration": False, "print_header": False, "print_status": False, "max_iter": 200,
}

SOLVERS = ("ipopt-exact", "ipopt-lbfgs", "sqpmethod-qrqp", "scipy-slsqp", "scipy-trust-constr",
           "slsqp-fd-numpy", "brute-force", "sqpmethod-qpoases")
LETTER = dict(zip(SOLVERS, "abcdefgh", strict=True))
REFERENCE = "ipopt-exact"


# ----------------------------------------------------------------------------- helpers
def fmt(x: float, spec: str = ".4g") -> str:
    """A number for a table ("-" for nan)."""
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)


def problem_files(names: list[str] | None, quick: bool) -> list[Path]:
    """paper.toml, paper_robust.toml and the catalogue (or only the named ones)."""
    files = [PROBLEMS / "paper.toml", PROBLEMS / "paper_robust.toml",
             *sorted((PROBLEMS / "catalogue").glob("*.toml"))]
    if quick and not names:
        return files[:1]
    if names:
        by_stem = {f.stem: f for f in files}
        unknown = [n for n in names if n not in by_stem]
        if unknown:
            raise SystemExit(f"unknown problems: {', '.join(unknown)}; known: {', '.join(by_stem)}")
        return [by_stem[n] for n in names]
    return files


# ----------------------------------------------------------------------------- one solve
@dataclass
class Outcome:
    """What one solver run returned (before the exact check)."""

    Kp: float
    Kd: float
    wc: float
    converged: bool
    status: str
    nit: int
    nfev: int
    njev: int
    wall_s: float


@dataclass
class Context:
    """Everything the solvers of one problem share."""

    problem: TuningProblem
    backed: TuningProblem
    fit: Any
    guess: Any
    x0: np.ndarray
    nlps: dict[str, TuningNLP] = field(default_factory=dict)


def _casadi_outcome(nlp: TuningNLP, ctx: Context) -> Outcome:
    t0 = time.perf_counter()
    raw = nlp.solve(ctx.x0, ctx.backed)
    wall = time.perf_counter() - t0
    st = nlp.solvers.stats(nlp.plugin)
    nfev = int(st.get("n_call_nlp_f", 0) + st.get("n_call_nlp_fg", 0))
    njev = int(st.get("n_call_nlp_jac_g", 0) + st.get("n_call_nlp_jac_fg", 0))
    if nlp.plugin == "ipopt":
        converged = IPOPT_STATUS.get(raw.return_status) == "solved"
    else:
        converged = raw.success
    return Outcome(raw.Kp, raw.Kd, raw.wc, converged, raw.return_status, raw.iterations, nfev, njev, wall)


class _CasadiNLP:
    """f, grad_f, g, jac_g of the built NLP as numpy callables (g and jac_g cached per x)."""

    def __init__(self, nlp: TuningNLP, ctx: Context) -> None:
        self.fn = nlp.functions
        self.p = nlp.parameters(ctx.backed)
        self.lbx, self.ubx = nlp.bounds(ctx.backed)
        self.lbg, self.ubg = nlp.constraint_bounds(ctx.backed)
        self._g: tuple[bytes, np.ndarray] | None = None
        self._j: tuple[bytes, Any] | None = None

    def f(self, x: np.ndarray) -> float:
        return float(self.fn["f"](x, self.p))

    def grad_f(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(self.fn["grad_f"](x, self.p), dtype=float).ravel()

    def g(self, x: np.ndarray) -> np.ndarray:
        key = np.asarray(x, dtype=float).tobytes()
        if self._g is None or self._g[0] != key:
            self._g = (key, np.asarray(self.fn["g"](x, self.p), dtype=float).ravel())
        return self._g[1]

    def jac_g_sparse(self, x: np.ndarray) -> sparse.csr_matrix:
        key = np.asarray(x, dtype=float).tobytes()
        if self._j is None or self._j[0] != key:
            self._j = (key, sparse.csr_matrix(self.fn["jac_g"](x, self.p).sparse()))
        return self._j[1]


def _slsqp(nlp: TuningNLP, ctx: Context) -> Outcome:
    t0 = time.perf_counter()
    c = _CasadiNLP(nlp, ctx)
    eq = c.lbg == c.ubg
    lo = ~eq & np.isfinite(c.lbg)
    hi = ~eq & np.isfinite(c.ubg)

    def ineq(x: np.ndarray) -> np.ndarray:
        v = c.g(x)
        return np.concatenate([v[lo] - c.lbg[lo], c.ubg[hi] - v[hi]])

    def ineq_jac(x: np.ndarray) -> np.ndarray:
        j = c.jac_g_sparse(x)
        return np.vstack([j[lo].toarray(), -j[hi].toarray()])

    cons = [{"type": "eq", "fun": lambda x: c.g(x)[eq] - c.lbg[eq],
             "jac": lambda x: c.jac_g_sparse(x)[eq].toarray()},
            {"type": "ineq", "fun": ineq, "jac": ineq_jac}]
    x0 = np.clip(ctx.x0, c.lbx, c.ubx)
    with warnings.catch_warnings():
        # SLSQP may step a hair outside the bounds and clips with this warning; the result is clipped
        warnings.filterwarnings("ignore", message="Values in x were outside bounds", category=RuntimeWarning)
        r = optimize.minimize(c.f, x0, jac=c.grad_f, method="SLSQP", bounds=optimize.Bounds(c.lbx, c.ubx),
                              constraints=cons, options={"maxiter": 500, "ftol": 1e-10})
    wall = time.perf_counter() - t0
    x = np.clip(r.x, c.lbx, c.ubx)
    Kp = float(x[0])
    return Outcome(Kp, float(ctx.fit(Kp)), math.exp(x[1]), bool(r.success), str(r.message), int(r.nit),
                   int(r.nfev), int(r.njev), wall)


def _trust_constr(nlp: TuningNLP, ctx: Context) -> Outcome:
    t0 = time.perf_counter()
    c = _CasadiNLP(nlp, ctx)
    # a sparse Jacobian matters: with a dense one trust-constr QR-factorises the dense augmented
    # matrix every iteration (about 40x slower on paper.toml)
    con = optimize.NonlinearConstraint(c.g, c.lbg, c.ubg, jac=c.jac_g_sparse, hess=optimize.BFGS())
    x0 = np.clip(ctx.x0, c.lbx, c.ubx)
    with warnings.catch_warnings():
        # the BFGS updates skip a step with this warning when an iterate repeats (rejected step)
        warnings.filterwarnings("ignore", message="delta_grad == 0.0", category=UserWarning)
        r = optimize.minimize(c.f, x0, jac=c.grad_f, hess=optimize.BFGS(), method="trust-constr",
                              bounds=optimize.Bounds(c.lbx, c.ubx), constraints=[con],
                              options={"maxiter": 1000})
    wall = time.perf_counter() - t0
    x = np.clip(r.x, c.lbx, c.ubx)
    Kp = float(x[0])
    return Outcome(Kp, float(ctx.fit(Kp)), math.exp(x[1]), r.status in (1, 2), str(r.message), int(r.nit),
                   int(r.nfev), int(r.njev), wall)


def _slsqp_fd(ctx: Context) -> Outcome:
    """SLSQP with finite differences over the exact numpy evaluator, decision vector [Kp, wc]."""
    t0 = time.perf_counter()
    p, fit = ctx.problem, ctx.fit
    cache: dict[tuple[float, float], Any] = {}

    def ev(z: np.ndarray) -> Any:
        key = (float(z[0]), float(z[1]))
        if key not in cache:  # SLSQP asks for objective and constraints at the same points
            kp = min(max(key[0], p.bounds.Kp[0]), p.bounds.Kp[1])
            cache[key] = evaluate(p, Kp=kp, Kd=max(float(fit(kp)), 0.0), wc=max(key[1], 1e-9), check=False)
        return cache[key]

    def objective(z: np.ndarray) -> float:
        o = ev(z).objective
        return o if math.isfinite(o) else 1.0  # no crossing: a large value, as a script would do

    def slacks(z: np.ndarray) -> np.ndarray:
        return np.array([-1.0 if math.isnan(r.slack) else r.slack / max(abs(r.limit), 1e-12)
                         for r in ev(z).requirements if r.name != "stable"])

    b = p.bounds
    bounds = [b.Kp, (max(b.wc[0], 1e-3 * b.wc[1]), b.wc[1])]
    z0 = np.array([ctx.guess.best.Kp, ctx.guess.best.wc])
    with warnings.catch_warnings():
        # SLSQP may step a hair outside the bounds and clips with this warning; ev() clips too
        warnings.filterwarnings("ignore", message="Values in x were outside bounds", category=RuntimeWarning)
        r = optimize.minimize(objective, z0, method="SLSQP", bounds=bounds,
                              constraints=[{"type": "ineq", "fun": slacks}], options={"maxiter": 200})
    wall = time.perf_counter() - t0
    kp = float(np.clip(r.x[0], *b.Kp))
    wc = float(np.clip(r.x[1], *bounds[1]))
    return Outcome(kp, float(fit(kp)), wc, bool(r.success), str(r.message), int(r.nit), len(cache),
                   int(r.njev), wall)


def _brute_force(ctx: Context, n: int) -> Outcome:
    """Best exact-feasible point of an n x n grid (exact, with early rejection).

    Stage 1 evaluates every grid point at the design load only (the objective is exact there);
    stage 2 evaluates the points in order of objective on every load until the first feasible
    one. Points that violate a requirement at the design load are rejected in stage 1 when the
    design load is one of the problem's loads. The result is the exact grid optimum.
    """
    t0 = time.perf_counter()
    p, fit = ctx.problem, ctx.fit
    kp, wc = grid_bounds(p, (n, n))
    dl = p.objective.design_load
    one = dataclasses.replace(p, loads=(dl,))
    prune = dl in p.loads
    candidates = []
    calls = 0
    for a in kp:
        kd = max(float(fit(a)), 0.0)
        for w in wc:
            e = evaluate(one, Kp=float(a), Kd=kd, wc=float(w), check=False)
            calls += 1
            if math.isfinite(e.objective) and (e.feasible or not prune):
                candidates.append((e.objective, float(a), kd, float(w)))
    candidates.sort()
    best = None
    for _, a, kd, w in candidates:
        calls += 1
        if evaluate(p, Kp=a, Kd=kd, wc=w, check=False).feasible:
            best = (a, kd, w)
            break
    wall = time.perf_counter() - t0
    if best is None:
        return Outcome(math.nan, math.nan, math.nan, False, "no feasible grid point", n * n, calls, 0, wall)
    return Outcome(best[0], best[1], best[2], True, f"best of {n}x{n}", n * n, calls, 0, wall)


# ----------------------------------------------------------------------------- one problem
def build(ctx: Context, build_repeats: int) -> dict[str, list[float]]:
    """Build the CasADi NLPs (a, b, c, h); returns their build times [s]."""
    kinds: dict[str, dict[str, Any]] = {
        "ipopt-exact": {"plugin": "ipopt"},
        "ipopt-lbfgs": {"plugin": "ipopt", "ipopt_options": {"hessian_approximation": "limited-memory"}},
        "sqpmethod-qrqp": {"plugin": "sqpmethod", "plugin_options": SQP_OPTIONS, "fallback": False},
        "sqpmethod-qpoases": {"plugin": "sqpmethod", "fallback": False},
    }
    times: dict[str, list[float]] = {}
    for name, kw in kinds.items():
        times[name] = []
        for _ in range(build_repeats):
            t0 = time.perf_counter()
            ctx.nlps[name] = TuningNLP(ctx.problem, "rule", ctx.fit, **kw)
            times[name].append(time.perf_counter() - t0)
    return times


def runner(name: str, ctx: Context, brute: int) -> Callable[[], Outcome]:
    """The zero-argument run of solver ``name`` on ``ctx``."""
    if name in ("ipopt-exact", "ipopt-lbfgs", "sqpmethod-qrqp", "sqpmethod-qpoases"):
        return lambda: _casadi_outcome(ctx.nlps[name], ctx)
    if name == "scipy-slsqp":
        return lambda: _slsqp(ctx.nlps[REFERENCE], ctx)
    if name == "scipy-trust-constr":
        return lambda: _trust_constr(ctx.nlps[REFERENCE], ctx)
    if name == "slsqp-fd-numpy":
        return lambda: _slsqp_fd(ctx)
    return lambda: _brute_force(ctx, brute)


def bench_problem(
    path: Path, tuner: Tuner, args: argparse.Namespace, rng: np.random.Generator
) -> dict[str, Any]:
    """Every solver on one problem: timings, iterations, evaluations, exact verdicts."""
    problem = load_problem(path)
    if args.grid_points:
        g = problem.grid
        problem = dataclasses.replace(problem, grid=Grid(omega_min=g.omega_min, omega_max=g.omega_max,
                                                         points=args.grid_points))
    fit = tuner.fit(problem)
    t0 = time.perf_counter()
    guess = grid_guess(problem, fit, (10, 10))
    guess_s = time.perf_counter() - t0
    backed = backed_off(problem)
    ctx = Context(problem, backed, fit, guess, np.zeros(0))
    builds = build(ctx, args.build_repeats)
    ctx.x0 = tuner.start(ctx.nlps[REFERENCE], problem, guess.best)
    runs: dict[str, list[Outcome]] = {s: [] for s in SOLVERS}
    for _ in range(args.repeats):
        for i in rng.permutation(len(SOLVERS)):  # no solver always runs first or after a slow one
            name = SOLVERS[i]
            done = runs[name]
            if done and (name == "brute-force" or sum(o.wall_s for o in done) > args.budget):
                continue
            done.append(runner(name, ctx, args.brute)())
    rows = []
    for name in SOLVERS:
        outs = runs[name]
        last = outs[-1]
        if math.isfinite(last.Kp):
            ev = evaluate(problem, Kp=last.Kp, Kd=max(last.Kd, 0.0), wc=last.wc, check=False)
            feasible, violated, objective = ev.feasible, list(ev.violated), ev.objective
        else:
            feasible, violated, objective = False, ["(no design)"], math.nan
        walls = [o.wall_s for o in outs]
        build_s = builds.get(name) or (builds[REFERENCE] if name.startswith("scipy") else [math.nan])
        rows.append({
            "problem": problem.name, "solver": name, "n_loads": len(problem.loads),
            "build_s": statistics.median(build_s), "build_shared": name.startswith("scipy"),
            "solve_s_median": statistics.median(walls), "solve_s_min": min(walls), "solve_s_max": max(walls),
            "repeats": len(walls), "converged": last.converged, "status": last.status, "nit": last.nit,
            "nfev": last.nfev, "njev": last.njev, "Kp": last.Kp, "Kd": last.Kd, "wc": last.wc,
            "objective": objective, "feasible": feasible, "violated": violated,
            "success": bool(last.converged and feasible),
            "deterministic": len({(o.Kp, o.wc) for o in outs}) == 1,
        })
    best = min((r["objective"] for r in rows if r["feasible"]), default=math.nan)
    ref = next(r for r in rows if r["solver"] == REFERENCE)["solve_s_median"]
    for r in rows:
        r["best_known"] = best
        r["gap"] = (r["objective"] - best) / best if math.isfinite(r["objective"]) else math.nan
        r["ratio_to_a"] = r["solve_s_median"] / ref
    return {"problem": problem.name, "file": str(path.relative_to(PROBLEMS.parent)), "guess_s": guess_s,
            "best_known": best, "rows": rows}


# ----------------------------------------------------------------------------- report
def aggregate(problems: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per solver over every problem."""
    out = []
    for name in SOLVERS:
        rows = [r for p in problems for r in p["rows"] if r["solver"] == name]
        feas_gaps = [r["gap"] for r in rows if r["feasible"] and math.isfinite(r["gap"])]
        out.append({
            "solver": name, "letter": LETTER[name], "problems": len(rows),
            "success_rate": sum(r["success"] for r in rows) / len(rows),
            "feasible_rate": sum(r["feasible"] for r in rows) / len(rows),
            "median_build_s": statistics.median(r["build_s"] for r in rows),
            "median_solve_s": statistics.median(r["solve_s_median"] for r in rows),
            "median_ratio_to_a": statistics.median(r["ratio_to_a"] for r in rows),
            "median_nit": statistics.median(r["nit"] for r in rows),
            "median_nfev": statistics.median(r["nfev"] for r in rows),
            "median_gap": statistics.median(feas_gaps) if feas_gaps else math.nan,
            "max_gap": max(feas_gaps) if feas_gaps else math.nan,
            "failures": [f"{r['problem']} ({'; '.join(r['violated']) or r['status']})"
                         for r in rows if not r["success"]],
        })
    return out


def markdown(summary: list[dict[str, Any]], problems: list[dict[str, Any]], meta: dict[str, Any]) -> str:
    """Both tables with a short header."""
    m, a = meta["machine"], meta["args"]
    head = [
        "## Solvers (`benchmarks/solvers.py`)", "",
        f"{len(problems)} problems, up to {a['repeats']} repeats per cell (budget {a['budget']} s per cell, "
        f"solver order shuffled per repeat, seed {a['seed']}), brute force {a['brute']} x {a['brute']}, "
        f"grid points {a['grid_points'] or 'as in the files'}; "
        f"{host(m)}; "
        f"total {meta['total_s']:.0f} s; seaopt {m['seaopt_git']}.",
        "success = the solver says converged AND the returned design is exactly feasible; gap = "
        "(objective - best known) / best known over exactly feasible designs; ratio = median solve time "
        "/ that of (a) on the same problem, same run.", "",
    ]
    agg = md_table(
        ["solver", "success", "exact-feasible", "median build [s]", "median solve [ms]", "ratio to (a)",
         "median iterations", "median evaluations", "median gap", "max gap", "failures"],
        [[f"({s['letter']}) {s['solver']}", f"{s['success_rate']:.0%}", f"{s['feasible_rate']:.0%}",
          fmt(s["median_build_s"], ".2f"), fmt(1e3 * s["median_solve_s"], ".4g"),
          fmt(s["median_ratio_to_a"], ".3g"), fmt(s["median_nit"], "g"), fmt(s["median_nfev"], "g"),
          fmt(s["median_gap"], ".2e"), fmt(s["max_gap"], ".2e"),
          ", ".join(s["failures"]) or "-"] for s in summary])
    per = md_table(
        ["problem", "solver", "build [s]", "solve [ms] median (min-max)", "n", "iter", "f evals",
         "objective [s/rad]", "exact-feasible", "gap", "solver status"],
        [[r["problem"], f"({LETTER[r['solver']]})",
          fmt(r["build_s"], ".2f") + ("*" if r["build_shared"] else ""),
          f"{1e3 * r['solve_s_median']:.4g} ({1e3 * r['solve_s_min']:.4g}-{1e3 * r['solve_s_max']:.4g})",
          r["repeats"], r["nit"], r["nfev"], fmt(r["objective"], ".6g"),
          "yes" if r["feasible"] else "no: " + ", ".join(r["violated"]), fmt(r["gap"], ".2e"),
          r["status"][:40]] for p in problems for r in p["rows"]])
    return "\n".join(head + [agg, "", "Per problem (* = the functions built for (a)):", "", per, ""])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true",
                        help="paper.toml only, grid of 50 points, 1 repeat, 8 x 8 brute force")
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the solver order, shuffled in each repeat (solvers are deterministic)")
    parser.add_argument("--repeats", type=int, default=5, help="timed repeats per solver and problem")
    parser.add_argument("--budget", type=float, default=30.0,
                        help="stop repeating a (solver, problem) cell after this many seconds")
    parser.add_argument("--build-repeats", type=int, default=1, help="builds timed per NLP")
    parser.add_argument("--brute", type=int, default=40, help="brute-force grid is N x N")
    parser.add_argument("--problems", nargs="*", help="problem stems (default: all)")
    parser.add_argument("--grid-points", type=int, default=None,
                        help="override every problem's frequency-grid points (default: the files')")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output directory")
    args = parser.parse_args(argv)
    if args.quick:
        args.repeats, args.brute, args.grid_points = 1, 8, 50
    t_start = time.perf_counter()
    meta: dict[str, Any] = {"machine": machine(), "args": {k: str(v) if isinstance(v, Path) else v
                                                          for k, v in vars(args).items()}}
    tuner = Tuner()
    rng = np.random.default_rng(args.seed)
    problems = []
    for path in problem_files(args.problems, args.quick):
        problems.append(bench_problem(path, tuner, args, rng))
        print(f"  {path.stem}: done at {time.perf_counter() - t_start:.0f} s", file=sys.stderr)
    summary = aggregate(problems)
    meta["total_s"] = time.perf_counter() - t_start
    meta["machine"] = finished(meta["machine"])
    text = markdown(summary, problems, meta)
    print(text)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "solvers.md").write_text(text)
    data = {**meta, "summary": summary, "problems": problems}
    (args.out / "solvers.json").write_text(json.dumps(jsonable(data), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
