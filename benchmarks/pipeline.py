"""What the user gets: a verified design from ``Tuner.tune`` with the NLP built, by phase, against targets.

Usage::

    python benchmarks/pipeline.py [--quick] [--repeats 15] [--problems paper paper_robust] [--out DIR]

For each problem one ``Tuner`` builds the NLP and wires the cross-check's block diagrams in a first
``tune`` (reported as the build); then, in one run and interleaved per repeat:

- ``tune``      ``Tuner.tune(problem)``: gridded guess, the NLP solves with their exchanges, the exact
                metrics and the python-control cross-check; every phase timed inside the call;
- ``warm``      ``Tuner.tune(problem, warm=design)`` from the last design (the guess is skipped);
- ``solve``     one ``TuningNLP.solve`` from the guess's start (seaopt's solver, CasADi's SQP with
                qpOASES, with its Python call);
- ``ipopt``     the same solve with IPOPT alone (``plugin="ipopt"``, the solver before the SQP);
- ``baseline``  what a script written in an afternoon does: scipy SLSQP over ``[K_p, w_c]`` with
                finite differences, objective and goals sampled with vectorised numpy on the
                problem's frequency grid (``seaopt.tuning.guess.landscape`` of one design: no CasADi,
                no exact check, no cross-check), from the same grid start. Its design is then
                judged by the exact evaluator, outside its time.

Times are wall-clock medians (min-max) over the repeats. The targets are those of the performance
issue; a verdict "not met" comes with the profile that shows where the time goes.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
import warnings
from collections import defaultdict
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
from _common import finished, host, jsonable, machine, md_table  # benchmarks/_common.py, beside this script
from scipy import optimize

from seaopt import evaluate
from seaopt.check import transparency_crossover
from seaopt.goals.control import ControlScenario
from seaopt.problem import TuningProblem, load_problem
from seaopt.tuning import solve as solve_module
from seaopt.tuning.guess import grid_guess, landscape
from seaopt.tuning.nlp import TuningNLP
from seaopt.tuning.solve import Tuner, backed_off

HERE = Path(__file__).resolve().parent
PROBLEMS = HERE.parent / "problems"
DEFAULT_OUT = HERE / "results"

#: (problem stem, quantity) -> target [ms]; "ratio" targets are "at least this many times faster"
TARGETS: dict[tuple[str, str], float] = {
    ("paper", "tune"): 25.0, ("paper_robust", "tune"): 80.0,
    ("paper", "solve"): 3.0, ("paper_robust", "solve"): 10.0,
    ("paper", "cross_check"): 10.0,
    ("paper", "guess"): 5.0, ("paper_robust", "guess"): 5.0,
}
RATIO_TARGETS = {"baseline / tune": 2.0, "baseline / solve": 10.0}
PHASES = ("guess", "start", "solve", "exact", "cross_check")


class Phases:
    """Accumulated wall time per phase of the ``tune`` calls made inside :meth:`timing`."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = defaultdict(float)
        self.calls: dict[str, int] = defaultdict(int)

    def wrap(self, name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        def timed(*args: Any, **kwargs: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                self.seconds[name] += time.perf_counter() - t0
                self.calls[name] += 1
        return timed

    @contextmanager
    def timing(self) -> Iterator[Phases]:
        """Time the phases of ``seaopt.tuning.solve`` by wrapping what ``tune`` calls."""
        saved = {"grid_guess": solve_module.grid_guess, "evaluate": solve_module.evaluate,
                 "cross_check_plants": solve_module.cross_check_plants}
        start, nlp_solve = Tuner.context, TuningNLP.solve
        solve_module.grid_guess = self.wrap("guess", saved["grid_guess"])  # type: ignore[assignment]
        solve_module.evaluate = self.wrap("exact", saved["evaluate"])  # type: ignore[assignment]
        solve_module.cross_check_plants = self.wrap("cross_check", saved["cross_check_plants"])  # type: ignore[assignment]
        Tuner.context = self.wrap("start", start)  # type: ignore[method-assign]
        TuningNLP.solve = self.wrap("solve", nlp_solve)  # type: ignore[method-assign]
        try:
            yield self
        finally:
            for name, fn in saved.items():
                setattr(solve_module, name, fn)
            Tuner.context, TuningNLP.solve = start, nlp_solve  # type: ignore[method-assign]


def baseline(problem: TuningProblem, tuner: Tuner) -> tuple[float, float, float, int]:
    """SLSQP with finite differences on the sampled numpy metrics; ``(Kp, wc, seconds, evaluations)``."""
    t0 = time.perf_counter()
    kd_of, b = tuner.kd_of(problem), problem.bounds
    guess = grid_guess(problem, kd_of)
    cache: dict[tuple[float, float], Any] = {}

    def land(z: np.ndarray) -> Any:
        key = (float(np.clip(z[0], *b.Kp)), float(max(z[1], 1e-9)))
        if key not in cache:  # SLSQP asks for the objective and the constraints at the same points
            cache[key] = landscape(problem, kd_of, np.array([key[0]]), np.array([key[1]]))
        return cache[key]

    def objective(z: np.ndarray) -> float:
        o = float(land(z).objective.ravel()[0])
        return o if math.isfinite(o) else 1.0

    def slacks(z: np.ndarray) -> np.ndarray:
        return np.array([float(v.ravel()[0]) if math.isfinite(float(v.ravel()[0])) else -1.0
                         for v in land(z).slack.values()])

    wc_lo = max(b.wc[0], 1e-3 * b.wc[1])
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Values in x were outside bounds", category=RuntimeWarning)
        r = optimize.minimize(objective, np.array([guess.best.Kp, guess.best.wc]), method="SLSQP",
                              bounds=[b.Kp, (wc_lo, b.wc[1])], constraints=[{"type": "ineq", "fun": slacks}],
                              options={"maxiter": 200})
    seconds = time.perf_counter() - t0
    return float(np.clip(r.x[0], *b.Kp)), float(np.clip(r.x[1], wc_lo, b.wc[1])), seconds, len(cache)


def ipopt_per_iteration(n_x: int, n_g: int, repeats: int = 15) -> float:
    """IPOPT's own cost per iteration [ms] on a trivial NLP of the same size, with seaopt's options.

    ``n_x`` variables, ``n_g`` rows linear in them plus a small quadratic term: the callbacks cost
    next to nothing, so what remains is IPOPT and CasADi's per-iteration work.
    """
    x = ca.SX.sym("x", n_x)
    A = np.random.default_rng(0).normal(size=(n_g, n_x))
    nlp = {"x": x, "f": ca.sumsqr(x - 1.0), "g": ca.mtimes(A, x) + 0.01 * ca.sumsqr(x)}
    solver = ca.nlpsol("floor", "ipopt", nlp, {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                                                "ipopt.tol": 1e-10, "ipopt.mu_strategy": "adaptive"})
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        solver(x0=np.zeros(n_x), lbg=-10.0, ubg=1.0)
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times) / max(int(solver.stats()["iter_count"]), 1)


def cross_check_parts(problem: TuningProblem, tuner: Tuner, design: Any, repeats: int) -> dict[str, float]:
    """Median [ms] of each python-control piece the cross-check of ``design`` uses, at the first load.

    The closing is timed on the open diagram itself (the store keeps the last design's closed
    loops); the other pieces then run on the loops the store keeps closed for ``design``.
    """
    spec, load, kept = problem.spec(), problem.loads[0], tuner.diagrams()
    opened = kept.open("closed_loop", spec, load)
    parts: dict[str, Callable[[], Any]] = {
        "close one kept diagram (controller + LFT)": lambda: opened.closed(spec, design),
        "H-inf norm (norm + refined scan)": lambda: ControlScenario(spec, design, load, {}, kept).hinf(
            "u", "r", nominal=True),
        "margins (stability_margins)": lambda: ControlScenario(spec, design, load, {}, kept).margins(),
        "bandwidth": lambda: ControlScenario(spec, design, load, {}, kept).bandwidth(),
        "transparency crossing (scan)": lambda: transparency_crossover(spec, design, load, kept),
    }
    out = {}
    for name, fn in parts.items():
        fn()
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            fn()
            times.append(time.perf_counter() - t0)
        out[name] = 1e3 * statistics.median(times)
    return out


def _callbacks(stats: dict[str, Any]) -> dict[str, Any]:
    """Iterations and the wall time [ms] of each callback (and the SQP's QPs) of one solve."""
    times = {k.removeprefix("t_wall_"): 1e3 * float(v) for k, v in stats.items()
             if k.startswith("t_wall_") and float(v) > 0.0}
    return {"iterations": int(stats.get("iter_count", -1)), **times}


def _stats(xs: list[float]) -> dict[str, float]:
    return {"median_ms": 1e3 * statistics.median(xs), "min_ms": 1e3 * min(xs), "max_ms": 1e3 * max(xs)}


def bench(path: Path, repeats: int) -> dict[str, Any]:
    """Every measurement of one problem, interleaved per repeat."""
    problem = load_problem(path)
    tuner = Tuner()
    t0 = time.perf_counter()
    first = tuner.tune(problem)  # builds the NLP and wires the diagrams
    build_s = time.perf_counter() - t0
    nlp, _ = tuner.nlp(problem)
    x0 = tuner.start(nlp, problem, grid_guess(problem, tuner.kd_of(problem)).best)
    backed = backed_off(problem)
    ipopt = TuningNLP(problem, "rule", tuner.fit(problem), plugin="ipopt")
    runs: dict[str, list[float]] = defaultdict(list)
    per_tune: list[Phases] = []
    warm_phases = Phases()
    result = first
    for _ in range(repeats):
        per_tune.append(Phases())
        with per_tune[-1].timing():
            t = time.perf_counter()
            result = tuner.tune(problem)
            runs["tune"].append(time.perf_counter() - t)
        with warm_phases.timing():
            t = time.perf_counter()
            warm = tuner.tune(problem, warm=result.design)
            runs["warm"].append(time.perf_counter() - t)
        for key, solver in (("solve", nlp), ("ipopt", ipopt)):
            t = time.perf_counter()
            solver.solve(x0, backed, stated=problem)
            runs[key].append(time.perf_counter() - t)
        kp, wc, seconds, n_eval = baseline(problem, tuner)
        runs["baseline"].append(seconds)
    base_ev = evaluate(problem, Kp=kp, Kd=max(float(tuner.kd_of(problem)(kp)), 0.0), wc=wc, check=False)
    per_call = {k: 1e3 * statistics.median(ph.seconds[k] for ph in per_tune) for k in PHASES}
    raw = nlp.solve(x0, backed, stated=problem)  # the solve whose callbacks are reported
    plugin = "ipopt" if raw.solver == "ipopt" else "sqpmethod"
    function, stats = nlp.solvers.function(plugin), nlp.solvers.stats(plugin)
    n_x, n_g = function.nnz_in("x0"), function.nnz_in("lbg")
    ipopt.solve(x0, backed, stated=problem)
    ipopt_stats = ipopt.solvers.stats("ipopt")
    return {
        "problem": path.stem, "build_s": build_s, "status": result.status, "warm_status": warm.status,
        "design": result.design.as_dict(), "objective": result.objective,
        "same_design_warm": abs(warm.objective - result.objective) <= 1e-9 * abs(result.objective),
        "times": {k: _stats(v) for k, v in runs.items()},
        "phases_ms": per_call, "other_ms": 1e3 * statistics.median(runs["tune"]) - sum(per_call.values()),
        "solves_per_tune": statistics.median(ph.calls["solve"] for ph in per_tune),
        "guesses_per_warm_tune": warm_phases.calls["guess"] / repeats,
        "solver": {"name": raw.solver, **_callbacks(stats), "n_x": n_x, "n_g": n_g},
        "ipopt": {**_callbacks(ipopt_stats), "per_iteration_floor_ms": ipopt_per_iteration(n_x, n_g)},
        "cross_check_parts_ms": cross_check_parts(problem, tuner, result.design, repeats),
        "baseline": {"objective": base_ev.objective, "feasible": base_ev.feasible, "evaluations": n_eval,
                     "gap": (base_ev.objective - result.objective) / result.objective},
    }


def verdicts(rows: list[dict[str, Any]]) -> list[list[str]]:
    """The targets table: quantity, target, measured, verdict."""
    out = []
    by = {r["problem"]: r for r in rows}
    for (stem, what), target in TARGETS.items():
        if stem not in by:
            continue
        r = by[stem]
        got = r["phases_ms"]["cross_check"] if what == "cross_check" else \
            r["phases_ms"]["guess"] if what == "guess" else r["times"][what]["median_ms"]
        verdict = "met" if got <= target else "not met"
        out.append([f"{stem}: {what}", f"<= {target:g} ms", f"{got:.3g} ms", verdict])
    for r in rows:
        base = r["times"]["baseline"]["median_ms"]
        for key, target in RATIO_TARGETS.items():
            ours = r["times"][key.split(" / ")[1]]["median_ms"]
            out.append([f"{r['problem']}: {key}", f">= {target:g}x", f"{base / ours:.2f}x",
                        "met" if base / ours >= target else "not met"])
        skipped = r["guesses_per_warm_tune"] == 0.0
        out.append([f"{r['problem']}: guess on a warm start", "skipped",
                    f"{r['guesses_per_warm_tune']:g} per tune",
                    "met" if skipped else "not met"])
    return out


def _cell(t: dict[str, float]) -> str:
    return f"{t['median_ms']:.3g} ({t['min_ms']:.3g}-{t['max_ms']:.3g})"


def _either(stats: dict[str, Any], keys: tuple[str, ...]) -> float:
    return sum(float(stats.get(k, 0.0)) for k in keys)


def markdown(rows: list[dict[str, Any]], meta: dict[str, Any]) -> str:
    m = meta["machine"]
    head = [
        "## Verified designs, end to end (`benchmarks/pipeline.py`)", "",
        f"{meta['repeats']} repeats, interleaved; {host(m)}; total {meta['total_s']:.0f} s; "
        f"seaopt {m['seaopt_git']}.", "",
        "tune = `Tuner.tune` with the NLP built (guess, solves and exchanges, exact metrics, python-control "
        "cross-check); warm = the same from the last design; solve = one solve from the guess's start with "
        "seaopt's solver (CasADi's SQP with qpOASES; IPOPT only where it does not converge); ipopt = the "
        "same solve with IPOPT alone (the solver before); baseline = scipy SLSQP + finite differences on "
        "sampled numpy metrics (no exact check, no cross-check).",
        "",
    ]
    times = [[r["problem"], r["status"], f"{r['build_s']:.2f}",
              *(_cell(r["times"][k]) for k in ("tune", "warm", "solve", "ipopt", "baseline")),
              f"{r['times']['ipopt']['median_ms'] / r['times']['solve']['median_ms']:.2f}x",
              f"{r['times']['baseline']['median_ms'] / r['times']['tune']['median_ms']:.2f}x",
              f"{r['baseline']['gap']:+.2e} ({'feasible' if r['baseline']['feasible'] else 'INFEASIBLE'})"]
             for r in rows]
    phases = [[r["problem"], *(f"{r['phases_ms'][k]:.3g}" for k in PHASES), f"{r['other_ms']:.3g}",
               f"{r['solves_per_tune']:g}"] for r in rows]
    floors = []
    for r in rows:
        for name, what, key in ((r["solver"]["name"], r["solver"], "solve"), ("ipopt", r["ipopt"], "ipopt")):
            callbacks = sum(v for k, v in what.items() if k.startswith("nlp_"))
            own = what["QP"] + what.get("linesearch", 0.0) if "QP" in what else \
                r["ipopt"]["per_iteration_floor_ms"] * what["iterations"]
            floors.append([r["problem"], name, f"{r['solver']['n_x']} x {r['solver']['n_g']}",
                           str(what["iterations"]),
                           *(f"{_either(what, k):.3g}" for k in (("nlp_hess_l",), ("nlp_jac_g", "nlp_jac_fg"),
                                                                 ("nlp_g", "nlp_fg"))),
                           f"{callbacks:.3g}", f"{own:.3g}", f"{callbacks + own:.3g}",
                           _cell(r["times"][key])])
    parts = [[r["problem"], *(f"{v:.3g}" for v in r["cross_check_parts_ms"].values())] for r in rows]
    part_names = list(rows[0]["cross_check_parts_ms"]) if rows else []
    return "\n".join([
        *head,
        md_table(["problem", "status", "build [s]", "tune [ms]", "warm [ms]", "solve [ms]",
                  "ipopt [ms]", "baseline [ms]", "ipopt / solve", "baseline / tune",
                  "baseline's objective gap"], times), "",
        "Phases of one tune [ms] (medians over the repeats; other = the tune's median minus their sum):", "",
        md_table(["problem", *PHASES, "other", "solves per tune"], phases), "",
        "Where one solve's time goes [ms]: the callbacks (Lagrangian Hessian, constraint Jacobian, rows; "
        "the SQP evaluates the objective with them) and the solver's own work: the SQP's QPs and line "
        "search as it times them, IPOPT's per iteration as on a trivial NLP of the same size (linear "
        "rows, the same options):", "",
        md_table(["problem", "solver", "variables x rows", "iterations", "hess_l", "jac", "g", "callbacks",
                  "solver's own", "sum", "solve measured"], floors), "",
        "The cross-check's pieces at the first load, each timed alone on the kept diagrams [ms]:", "",
        md_table(["problem", *part_names], parts), "",
        "Targets:", "",
        md_table(["quantity", "target", "measured", "verdict"], verdicts(rows)),
    ])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="paper only, 2 repeats")
    parser.add_argument("--repeats", type=int, default=15, help="timed repeats per problem")
    parser.add_argument("--problems", nargs="*", default=["paper", "paper_robust"], help="problem stems")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output directory")
    args = parser.parse_args(argv)
    if args.quick:
        args.repeats, args.problems = 2, ["paper"]
    t0 = time.perf_counter()
    meta: dict[str, Any] = {"machine": machine(), "repeats": args.repeats}
    rows = []
    for stem in args.problems:
        print(f"  {stem} ...", file=sys.stderr)
        rows.append(bench(PROBLEMS / f"{stem}.toml", args.repeats))
    meta["total_s"] = time.perf_counter() - t0
    meta["machine"] = finished(meta["machine"])
    text = markdown(rows, meta)
    print(text)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "pipeline.md").write_text(text + "\n")
    (args.out / "pipeline.json").write_text(json.dumps(jsonable({**meta, "problems": rows}), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
