"""The paper problem under each goal: status, binding goals, design and what a verified design costs.

For every ``problems/paper*.toml`` without a parameter box (``benchmarks/robust.py`` has those)
the problem is tuned twice with one :class:`seaopt.Tuner`: the first call builds the NLP (its
build time is reported), the second re-solves the built NLP with the same parameters, so its
times are what a user pays per design once the problem is built: the NLP solver's share (seaopt's
SQP, and beside it IPOPT alone, the solver before it, measured in the same run, repeats
interleaved), and the whole ``tune`` (gridded guess, solves, exact check, python-control
cross-check). A second table does the
same for each step goal alone at one load, where it binds (:data:`STEP_CASES`, the generated goal
tests' cases), for the step goals' target of a solve under 50 ms.
Writes ``goals.json`` and ``goals.md`` to ``--out``. Not a timed test.

    python benchmarks/goals.py             # every paper*.toml, 3 warm repeats
    python benchmarks/goals.py --repeats 1
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

from _common import HERE, STEP_CASES, finished, host, jsonable, machine, md_table, step_case, warm_tunes

from seaopt import Tuner, load_problem

ROOT = HERE.parent



def _goals(problem: Any) -> str:
    hard = [g.key for g in problem.requirements if not g.soft]
    soft = [g.key for g in problem.requirements if g.soft]
    return ", ".join(hard) + (f"; soft: {', '.join(soft)}" if soft else "")


def goal_problems() -> list[Path]:
    """``problems/paper*.toml`` without a parameter box (those are benchmarks/robust.py's)."""
    return [p for p in sorted((ROOT / "problems").glob("paper*.toml"))
            if load_problem(p).uncertainty.box is None]


def bench(path: Path, repeats: int) -> dict[str, Any]:
    """One problem file: a cold tune (with the build), then ``repeats`` warm ones."""
    return bench_problem(load_problem(path), str(path.relative_to(ROOT)), repeats)


def bench_problem(problem: Any, label: str, repeats: int) -> dict[str, Any]:
    """A cold tune of ``problem`` (with the build), then ``repeats`` warm ones, and IPOPT's beside them."""
    tuner, alone = Tuner(), Tuner(plugin="ipopt")
    t0 = time.perf_counter()
    first = tuner.tune(problem)
    cold = time.perf_counter() - t0
    alone.tune(problem)
    walls, solves, ipopt = [], [], []
    for _ in range(repeats):  # interleaved, so both see the same machine
        w, s, again = warm_tunes(tuner, problem, 1)
        walls += w
        solves += s
        ipopt += warm_tunes(alone, problem, 1)[1]
    d = again.design
    return {
        "problem": problem.name, "file": label, "goals": _goals(problem),
        "status": again.status, "objective": again.objective,
        "objective_kind": "worst soft goal" if problem.requirements.soft else "report eq. 14 [s/rad]",
        "binding": [b.key for b in again.binding], "design": {"Kp": d.Kp, "Kd": d.Kd, "wc": d.wc},
        "build_s": first.solver.build_s, "cold_s": cold, "solves": again.solver.solves,
        "solver": again.solver.name, "solve_ms": 1e3 * statistics.median(solves),
        "solve_range_ms": [1e3 * min(solves), 1e3 * max(solves)], "ipopt_ms": 1e3 * statistics.median(ipopt),
        "tune_ms": 1e3 * statistics.median(walls), "iterations": again.solver.iterations,
        "same_design": first.design == again.design,
    }


def _solve(r: dict[str, Any]) -> str:
    """The median solver share and, beside it, the fastest and slowest repeat [ms]."""
    lo, hi = r["solve_range_ms"]
    return f"{r['solve_ms']:.1f} ({lo:.0f}-{hi:.0f})"


def _ratio(r: dict[str, Any]) -> str:
    """IPOPT alone against seaopt's solver, and IPOPT's median [ms]."""
    return f"{r['ipopt_ms'] / r['solve_ms']:.1f}x ({r['ipopt_ms']:.1f})"


def markdown(rows: list[dict[str, Any]], steps: list[dict[str, Any]], meta: dict[str, Any]) -> str:
    table = md_table(
        ["problem", "goals (hard; soft)", "status", "objective", "binding", "K_p", "K_d [s]", "w_c [rad/s]",
         "build [s]", "solve [ms] (range)", "IPOPT alone: x slower (ms)", "verified design [ms]"],
        [[f"`{r['file']}`", r["goals"], r["status"], f"{r['objective']:.4g}", ", ".join(r["binding"]) or "-",
          f"{r['design']['Kp']:.4g}", f"{r['design']['Kd']:.4g}", f"{r['design']['wc']:.4g}",
          f"{r['build_s']:.2f}", _solve(r), _ratio(r), f"{r['tune_ms']:.0f}"] for r in rows])
    parts = [
        "## The paper problem under each goal", "",
        "Each problem tuned once to build its NLP, then re-solved on the built NLP (median of "
        f"{meta['repeats']}): the solver's share (CasADi's SQP with qpOASES, IPOPT where it does not "
        "converge; in brackets its fastest and slowest repeat: the same iterations, so the spread is the "
        "machine's), IPOPT alone in the same run (how many times slower, and its median), and a whole "
        "verified design (gridded guess, solves, exact check, python-control cross-check). Objective: "
        "report eq. 14 [s/rad], or with soft goals "
        "the worst normalised soft goal (<= 1: met).", "", table, ""]
    if steps:
        step_table = md_table(
            ["step goal", "load", "status", "binding", "K_p", "w_c [rad/s]", "solves",
             "last solve's iterations", "solve [ms] (range)", "IPOPT alone: x slower (ms)",
             "verified design [ms]"],
            [[r["file"], r["load"], r["status"], ", ".join(r["binding"]) or "-", f"{r['design']['Kp']:.4g}",
              f"{r['design']['wc']:.4g}", str(r["solves"]), str(r["iterations"]), _solve(r), _ratio(r),
              f"{r['tune_ms']:.0f}"] for r in steps])
        parts += ["## Each step goal alone at one load", "",
                  "The paper problem at one load with one step goal at a level where it binds (the cases of "
                  "`tests/test_goals.py`), measured as above; the step goals' target is a solve under 50 ms.",
                  "", step_table, ""]
    parts += [f"Machine: {host(meta['machine'])}.", ""]
    return "\n".join(parts)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="two problems and one step goal, one repeat (the smoke test)")
    parser.add_argument("--repeats", type=int, default=3, help="warm re-solves per problem (default 3)")
    parser.add_argument("--out", type=Path, default=HERE / "results", help="output directory")
    parser.add_argument("files", nargs="*", type=Path, help="problem files (default problems/paper*.toml)")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error("--repeats must be at least 1")
    files = args.files or goal_problems()
    if args.quick:
        files, args.repeats = [ROOT / "problems" / "paper.toml", ROOT / "problems" / "paper_disk.toml"], 1
    started = machine()
    rows = []
    for path in files:
        print(f"{path.name} ...", file=sys.stderr, flush=True)
        rows.append(bench(path.resolve(), args.repeats))
    steps = []
    for goal, load, levels in (STEP_CASES[2:3] if args.quick else [] if args.files else STEP_CASES):
        print(f"{goal} at one load ...", file=sys.stderr, flush=True)
        row = bench_problem(step_case(goal, load, levels), f"`{goal}`", args.repeats)
        steps.append({**row, "load": f"I_l = {load[0]:g}" + (f", d_l = {load[1]:g}" if load[1] else "")})
    meta = {"machine": finished(started), "repeats": args.repeats}
    args.out.mkdir(parents=True, exist_ok=True)
    data = jsonable({"machine": meta["machine"], "repeats": args.repeats, "problems": rows,
                     "step_goals": steps})
    (args.out / "goals.json").write_text(json.dumps(data, indent=1) + "\n")
    text = markdown(rows, steps, meta)
    (args.out / "goals.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
