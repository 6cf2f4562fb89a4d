"""Pareto front of bandwidth against transparency crossover: re-solving one NLP vs rebuilding.

Usage::

    python benchmarks/sweep.py [--quick] [--weights 21] [--spacing odds] [--efforts 9 12 15 18 21]
                               [--repeats 1] [--seed 0] [--out benchmarks/results]

On ``problems/paper.toml``: the objective weight ``w`` of ``w / omega_b + (1 - w) / omega_0dB``
over ``--weights`` values in [0, 1] times the nominal effort bounds ``--efforts`` [dB], solved
three ways:

reuse-warm   ONE built TuningNLP; only ``objective.weight`` and ``requirements.effort_max_db``
             change (``dataclasses.replace``; they are CasADi parameters), each solve started from
             the previous solution ``x`` and its moved samples (weights in snake order so that
             neighbours are close problems; after a failed solve, from the first gridded start);
reuse-guess  the same NLP, each solve started from a fresh 10 x 10 gridded guess of its own
             problem (the start the rebuild uses, so the two must agree);
rebuild      a fresh TuningNLP and a fresh gridded guess for every point (the damping fit, which
             depends on the plant only, is shared by all three ways).

Every point is solved with :meth:`seaopt.Tuner.solve_checked`: seaopt's solver (CasADi's SQP with
qpOASES, IPOPT where it does not converge), then the exact metrics
(``seaopt.evaluate(..., check=False)``), and where they find a dip or peak between the NLP's samples
the samples move there and the same NLP re-solves (the exchange step, no rebuild); then the
python-control cross-check of the design (``seaopt.evaluate.cross_check_plants`` on the tuner's
kept block diagrams). Totals include everything each way needs (builds, guesses, starts, solves,
exact checks, exchanges, cross-checks); the table also gives the solver's, exact-check and
cross-check times apart. The figure shows
``omega_b`` against ``omega_0dB`` at the design load, one colour per effort bound, with the
report's and the previous design evaluated the same way.

Weights: ``--spacing odds`` (default) puts ``w = 0``, ``w = 1`` and 19 values whose odds
``w / (1 - w)`` are log-spaced over [1e-1, 1e4]; ``--spacing linear`` is ``linspace(0, 1, n)``.
The objective's two terms differ by ``(omega_b / omega_0dB)^2 ~ 50`` in sensitivity, so with linear
weights every ``w`` up to about 0.97 lands on the same vertex of the feasible set (effort bound
and delay margin active) and the front is two points.

``w = 0`` and ``w = 1``: one term of the objective vanishes, but its crossover stays a decision
variable pinned by its equality constraint and band inequalities, so the NLP stays well posed and
IPOPT converges. With ``w = 1`` nothing rewards transparency: the optimum is the corner where the
DOB is switched off (``w_c`` at its lower bound), which maximises ``omega_b`` relative to DC with
``omega_0dB`` of a few rad/s at most; those points are kept in the table and the plot.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from _common import finished, host, jsonable, machine, md_table  # benchmarks/_common.py, beside this script

from seaopt import evaluate
from seaopt.evaluate import cross_check_plants
from seaopt.goals.sampling import Samples
from seaopt.problem import Grid, TuningProblem, load_problem
from seaopt.references import PREVIOUS_DESIGN, REPORT_DESIGN
from seaopt.tuning.guess import grid_guess
from seaopt.tuning.nlp import TuningNLP
from seaopt.tuning.solve import CheckedSolve, Tuner
from seaopt.tuning.status import IPOPT_STATUS

HERE = Path(__file__).resolve().parent
PROBLEMS = HERE.parent / "problems"
DEFAULT_OUT = HERE / "results"
COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown", "tab:pink", "tab:cyan")


# ----------------------------------------------------------------------------- helpers
def variant(base: TuningProblem, weight: float, effort_db: float) -> TuningProblem:
    """``base`` with objective weight ``weight`` and nominal effort bound ``effort_db``."""
    return dataclasses.replace(
        base, objective=dataclasses.replace(base.objective, weight=weight),
        requirements=base.requirements.replace(effort_max_db=effort_db))


def weight_values(n: int, spacing: str) -> list[float]:
    """``n`` weights in [0, 1], both ends included (see the module docstring)."""
    if spacing == "linear" or n < 3:
        return [float(w) for w in np.linspace(0.0, 1.0, n)]
    odds = np.geomspace(1e-1, 1e4, n - 2)
    return [0.0, *(float(r / (1.0 + r)) for r in odds), 1.0]


def order(weights: list[float], efforts: list[float]) -> list[tuple[float, float]]:
    """(effort, weight) pairs, weights in snake order so that neighbours are close problems."""
    out = []
    for i, e in enumerate(efforts):
        out += [(e, w) for w in (weights if i % 2 == 0 else weights[::-1])]
    return out


def _point(solved: CheckedSolve, wall_s: float, cross_s: float, agrees: bool) -> dict[str, Any]:
    raw, ev = solved.raw, solved.evaluation
    solve_s = sum(r.solve_s for r in solved.solves)
    return {"Kp": raw.Kp, "Kd": raw.Kd, "wc": raw.wc, "x": raw.x, "status": raw.return_status,
            "cross_s": cross_s, "agrees": agrees,
            "converged": IPOPT_STATUS.get(raw.return_status) == "solved",
            "iterations": sum(r.iterations for r in solved.solves), "solves": len(solved.solves),
            "exchanges": solved.exchanges, "solve_s": solve_s, "check_s": wall_s - solve_s,
            "feasible": ev.feasible, "violated": list(ev.violated), "objective": ev.objective,
            "omega_b": ev.design_point.bandwidth, "omega_0db": ev.design_point.w0db,
            "effort_nominal_db": ev.design_point.effort_nominal_db}


def _solved(tuner: Tuner, nlp: TuningNLP, problem: TuningProblem, x0: np.ndarray,
            samples: Samples | None = None) -> tuple[dict[str, Any], Samples | None]:
    """Solve from ``x0``, check exactly, exchange samples where the check finds a gap, cross-check."""
    t0 = time.perf_counter()
    solved = tuner.solve_checked(nlp, problem, [x0], samples=samples)
    t1 = time.perf_counter()
    ev = solved.evaluation
    check = cross_check_plants(problem, ev.design, ev.scenarios, ev.variants, tuner.diagrams())
    return _point(solved, t1 - t0, time.perf_counter() - t1, check.agrees), solved.samples


# ----------------------------------------------------------------------------- the two ways
def reuse(base: TuningProblem, pairs: list[tuple[float, float]], tuner: Tuner, warm: bool) -> dict[str, Any]:
    """One build; warm starts from the previous solution, or a fresh gridded guess per point."""
    t0 = time.perf_counter()
    first = variant(base, pairs[0][1], pairs[0][0])
    fit = tuner.fit(first)
    nlp = TuningNLP(first, "rule", fit)
    cold = tuner.start(nlp, first, grid_guess(first, fit, (10, 10)).best)
    x = cold
    samples: Samples | None = None
    points = []
    for effort, weight in pairs:
        problem = variant(base, weight, effort)
        if not warm:
            x = tuner.start(nlp, problem, grid_guess(problem, fit, (10, 10)).best)
        # warm: the samples moved for the previous point stay (any placement is a valid sample)
        point, moved = _solved(tuner, nlp, problem, x, samples if warm else None)
        x = point["x"] if point["converged"] else cold
        samples = moved if point["converged"] else None
        points.append({"effort_db": effort, "weight": weight, **point})
    return {"total_s": time.perf_counter() - t0, "builds": 1, "build_s": nlp.build_s, "points": points}


def rebuild(base: TuningProblem, pairs: list[tuple[float, float]], tuner: Tuner) -> dict[str, Any]:
    """A fresh NLP and a fresh gridded guess for every point."""
    t0 = time.perf_counter()
    points = []
    build_s = []
    for effort, weight in pairs:
        problem = variant(base, weight, effort)
        fit = tuner.fit(problem)  # cached: the same plant
        nlp = TuningNLP(problem, "rule", fit)
        build_s.append(nlp.build_s)
        guess = grid_guess(problem, fit, (10, 10))
        x0 = tuner.start(nlp, problem, guess.best)
        points.append({"effort_db": effort, "weight": weight, **_solved(tuner, nlp, problem, x0)[0]})
    return {"total_s": time.perf_counter() - t0, "builds": len(pairs), "build_s": sum(build_s),
            "points": points}


def references(base: TuningProblem) -> list[dict[str, Any]]:
    """The report's and the previous design, exact metrics on ``base``."""
    out = []
    for label, d in (("report's design", REPORT_DESIGN), ("previous design", PREVIOUS_DESIGN)):
        ev = evaluate(base, Kp=d.Kp, Kd=d.Kd, wc=d.wc, check=False)
        out.append({"label": label, **d.as_dict(), "omega_b": ev.design_point.bandwidth,
                    "omega_0db": ev.design_point.w0db, "effort_nominal_db": ev.design_point.effort_nominal_db,
                    "feasible": ev.feasible, "violated": list(ev.violated), "objective": ev.objective})
    return out


# ----------------------------------------------------------------------------- report
WAYS = ("reuse-warm", "reuse-guess", "rebuild")


def _versus(a: list[dict[str, Any]], b: list[dict[str, Any]]) -> dict[str, Any]:
    """How the points of one way compare with another's (exact objectives, same order)."""
    pairs = list(zip(a, b, strict=True))
    both = [(p, q) for p, q in pairs if p["feasible"] and q["feasible"]]
    return {
        "max_rel_objective_difference_both_feasible": max(
            (abs(p["objective"] - q["objective"]) / abs(q["objective"]) for p, q in both), default=math.nan),
        "better": sum(p["feasible"] and (not q["feasible"] or p["objective"] < q["objective"] * (1 - 1e-6))
                      for p, q in pairs),
        "worse": sum(q["feasible"] and (not p["feasible"] or q["objective"] < p["objective"] * (1 - 1e-6))
                     for p, q in pairs),
    }


def summary(runs: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """Totals, counts and the agreement of the ways with the rebuild."""
    out: dict[str, Any] = {}
    for name in WAYS:
        run = runs[name]
        pts = run["points"]
        out[name] = {
            "total_s": run["total_s"], "builds": run["builds"], "build_s": run["build_s"],
            "points": len(pts), "solves": sum(p["solves"] for p in pts),
            "exchanges": sum(p["exchanges"] for p in pts),
            "ipopt_total_s": sum(p["solve_s"] for p in pts), "check_total_s": sum(p["check_s"] for p in pts),
            "cross_total_s": sum(p["cross_s"] for p in pts), "agree": sum(p["agrees"] for p in pts),
            "median_solve_ms": 1e3 * statistics.median(p["solve_s"] for p in pts),
            "total_iterations": sum(p["iterations"] for p in pts),
            "converged": sum(p["converged"] for p in pts), "feasible": sum(p["feasible"] for p in pts),
            "rebuild_over_this": runs["rebuild"]["total_s"] / runs[name]["total_s"],
            "vs_rebuild": _versus(pts, runs["rebuild"]["points"]),
            "infeasible_points": [f"{p['effort_db']:g} dB, w={p['weight']:.4g}: {', '.join(p['violated'])}"
                                  for p in pts if not p["feasible"]],
        }
    return out


def markdown(
    s: dict[str, Any], runs: dict[str, Any], refs: list[dict[str, Any]], meta: dict[str, Any]
) -> str:
    """Totals, the front and the reference designs."""
    m, n = meta["machine"], len(runs["rebuild"]["points"])
    out = ["## Pareto sweep: one NLP re-solved vs rebuilt (`benchmarks/sweep.py`)", "",
           f"paper.toml (grid of {meta['args']['grid_points'] or 200} points), {meta['n_weights']} weights "
           f"({meta['args']['spacing']} spacing) x "
           f"{meta['n_efforts']} effort bounds = {n} solves per way; {host(m)}; "
           f"script total {meta['total_s']:.0f} s; "
           f"seaopt {m['seaopt_git']}.", "",
           "better / worse than rebuild: points where this way's design is exactly feasible and the "
           "rebuild's is not or has a higher objective (and vice versa).", ""]
    out.append(md_table(
        ["way", "total [s]", "rebuild / this", "builds", "build total [s]", "solve total [s]",
         "exact checks [s]", "cross-checks [s]", "solves (exchanges)", "median solve per point [ms]",
         "iterations (sum)", "converged", "exact-feasible", "python-control agrees",
         "better / worse than rebuild"],
        [[name, f"{s[name]['total_s']:.2f}", f"{s[name]['rebuild_over_this']:.1f}x", s[name]["builds"],
          f"{s[name]['build_s']:.2f}", f"{s[name]['ipopt_total_s']:.2f}", f"{s[name]['check_total_s']:.2f}",
          f"{s[name]['cross_total_s']:.2f}",
          f"{s[name]['solves']} ({s[name]['exchanges']})",
          f"{s[name]['median_solve_ms']:.4g}", s[name]["total_iterations"],
          f"{s[name]['converged']}/{n}", f"{s[name]['feasible']}/{n}", f"{s[name]['agree']}/{n}",
          f"{s[name]['vs_rebuild']['better']} / {s[name]['vs_rebuild']['worse']}"] for name in WAYS]))
    out.append("")
    for name in WAYS:
        bad = s[name]["infeasible_points"]
        out.append(f"- {name}: " + (f"{len(bad)} exactly infeasible points: " + "; ".join(bad) if bad
                                    else "every point exactly feasible."))
    out += ["", "Front (reuse-guess; omega at the design load; the last column is the warm-started design "
                "when its objective differs by more than 1e-6, relative):", ""]
    warm = {(p["effort_db"], p["weight"]): p for p in runs["reuse-warm"]["points"]}
    rows = []
    for p in sorted(runs["reuse-guess"]["points"], key=lambda p: (p["effort_db"], p["weight"])):
        q = warm[(p["effort_db"], p["weight"])]
        same = (q["feasible"] == p["feasible"]
                and abs(q["objective"] - p["objective"]) <= 1e-6 * abs(p["objective"]))
        rows.append([f"{p['effort_db']:g}", f"{p['weight']:.4g}", f"{p['Kp']:.4g}", f"{p['Kd']:.4g}",
                     f"{p['wc']:.4g}", f"{p['omega_b']:.4g}", f"{p['omega_0db']:.4g}",
                     f"{p['objective']:.5g}",
                     p["iterations"], "yes" if p["feasible"] else "no: " + ", ".join(p["violated"]),
                     "same" if same else f"Kp {q['Kp']:.4g}, wc {q['wc']:.4g}, objective {q['objective']:.4g}"
                     + ("" if q["feasible"] else " (infeasible: " + ", ".join(q["violated"]) + ")")])
    out.append(md_table(
        ["effort bound [dB]", "w", "K_p", "K_d [s]", "w_c [rad/s]", "omega_b [rad/s]", "omega_0dB [rad/s]",
         "objective [s/rad]", "iter", "exact-feasible", "reuse-warm"], rows))
    out += ["", "Reference designs (exact metrics on paper.toml):", ""]
    out.append(md_table(
        ["design", "K_p", "K_d [s]", "w_c [rad/s]", "omega_b [rad/s]", "omega_0dB [rad/s]", "effort [dB]",
         "meets requirements"],
        [[r["label"], r["Kp"], r["Kd"], r["wc"], f"{r['omega_b']:.4g}", f"{r['omega_0db']:.4g}",
          f"{r['effort_nominal_db']:.2f}", "yes" if r["feasible"] else "no: " + ", ".join(r["violated"])]
         for r in refs]))
    return "\n".join(out + [""])


def _finite(p: dict[str, Any]) -> bool:
    return math.isfinite(p["omega_b"] * p["omega_0db"])


def plot(runs: dict[str, Any], refs: list[dict[str, Any]], efforts: list[float], path: Path) -> None:
    """omega_b against omega_0dB, one colour per effort bound, the reference designs marked."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 6.5), layout="constrained")
    ax = fig.subplots()
    for i, e in enumerate(efforts):
        colour = COLOURS[i % len(COLOURS)]
        pts = sorted((p for p in runs["reuse-guess"]["points"] if p["effort_db"] == e),
                     key=lambda p: p["weight"])
        ok = [p for p in pts if p["feasible"] and _finite(p)]
        ax.plot([p["omega_0db"] for p in ok], [p["omega_b"] for p in ok], marker="o", color=colour,
                label=f"effort $\\leq$ {e:g} dB")
        rb = [p for p in runs["rebuild"]["points"] if p["effort_db"] == e and p["feasible"] and _finite(p)]
        ax.plot([p["omega_0db"] for p in rb], [p["omega_b"] for p in rb], linestyle="none", marker="o",
                markersize=11, markerfacecolor="none", color=colour)
        wm = [p for p in runs["reuse-warm"]["points"] if p["effort_db"] == e and _finite(p)]
        ax.plot([p["omega_0db"] for p in wm if p["feasible"]], [p["omega_b"] for p in wm if p["feasible"]],
                linestyle="none", marker="^", markersize=5, color=colour)
        bad = [p for p in pts + wm if not p["feasible"] and _finite(p)]
        ax.plot([p["omega_0db"] for p in bad], [p["omega_b"] for p in bad], linestyle="none", marker="x",
                markersize=9, color=colour)
    for r, marker in zip(refs, ("*", "D"), strict=True):
        ax.plot(r["omega_0db"], r["omega_b"], linestyle="none", marker=marker, markersize=12, color="black",
                label=f"{r['label']} ({r['effort_nominal_db']:.1f} dB"
                      f"{', violates ' + ', '.join(r['violated']) if r['violated'] else ''})")
    for kw, label in (({"marker": "o", "markerfacecolor": "none", "markersize": 11}, "rebuilt each time"),
                      ({"marker": "^", "markersize": 5}, "one NLP, warm-started (if feasible)"),
                      ({"marker": "x", "markersize": 9}, "exactly infeasible (any way)")):
        ax.plot([], [], linestyle="none", color="gray", label=label, **kw)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"transparency crossover $\omega_{0dB}$ at the design load $I_l$ = 0.04 kg m$^2$ [rad/s]")
    ax.set_ylabel(r"bandwidth $\omega_b$ at the design load [rad/s]")
    ax.set_title("Fronts over the objective weight w (paper.toml; lines: one NLP, fresh gridded start)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small")
    fig.savefig(path, dpi=120)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="3 weights x 2 effort bounds, grid of 50 points")
    parser.add_argument("--seed", type=int, default=0,
                        help="recorded only: nothing here is random (the solves are deterministic)")
    parser.add_argument("--repeats", type=int, default=1,
                        help="repeat both ways this many times; totals are medians (each way is long)")
    parser.add_argument("--weights", type=int, default=21, help="number of weights in [0, 1]")
    parser.add_argument("--spacing", choices=("odds", "linear"), default="odds",
                        help="weights with log-spaced odds w/(1-w) (and 0, 1), or linear")
    parser.add_argument("--efforts", type=float, nargs="+", default=[9.0, 12.0, 15.0, 18.0, 21.0],
                        help="nominal effort bounds [dB]")
    parser.add_argument("--grid-points", type=int, default=None,
                        help="frequency-grid points of the problem (default: paper.toml's 200)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output directory")
    args = parser.parse_args(argv)
    if args.quick:
        args.weights, args.efforts, args.repeats, args.grid_points = 3, [12.0, 21.0], 1, 50
    base = load_problem(PROBLEMS / "paper.toml")
    if args.grid_points:
        g = base.grid
        base = dataclasses.replace(base, grid=Grid(omega_min=g.omega_min, omega_max=g.omega_max,
                                                   points=args.grid_points))
    weights = weight_values(args.weights, args.spacing)
    pairs = order(weights, args.efforts)
    import control  # noqa: F401 - the cross-check's import, paid once before any way is timed
    tuner = Tuner()
    tuner.fit(base)  # shared by both ways (the plant does not change)
    meta: dict[str, Any] = {"machine": machine(), "n_weights": len(weights), "n_efforts": len(args.efforts),
                            "args": {k: str(v) if isinstance(v, Path) else v for k, v in vars(args).items()}}
    t_start = time.perf_counter()
    totals: dict[str, list[float]] = {name: [] for name in WAYS}
    runs: dict[str, dict[str, Any]] = {}
    ways = {"reuse-warm": lambda: reuse(base, pairs, tuner, warm=True),
            "reuse-guess": lambda: reuse(base, pairs, tuner, warm=False),
            "rebuild": lambda: rebuild(base, pairs, tuner)}
    for _ in range(max(args.repeats, 1)):
        for name, way in ways.items():
            runs[name] = way()
            totals[name].append(runs[name]["total_s"])
            print(f"  {name}: {runs[name]['total_s']:.1f} s", file=sys.stderr)
    for name in runs:
        runs[name]["total_s"] = statistics.median(totals[name])
        runs[name]["totals_s"] = totals[name]
        for pt in runs[name]["points"]:
            del pt["x"]
    refs = references(base)
    s = summary(runs)
    meta["total_s"] = time.perf_counter() - t_start
    meta["machine"] = finished(meta["machine"])
    text = markdown(s, runs, refs, meta)
    print(text)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "sweep.md").write_text(text)
    (args.out / "sweep.json").write_text(json.dumps(jsonable({**meta, "summary": s, "references": refs,
                                                               "runs": runs}), indent=1))
    plot(runs, refs, args.efforts, args.out / "sweep.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
