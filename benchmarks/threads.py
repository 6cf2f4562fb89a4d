"""One BLAS thread against the default, side by side: what a verified design costs with each.

seaopt's linear algebra is on small matrices; OpenBLAS's worker threads only compete for the
cores (``seaopt/cli/threads.py``, which the CLI uses). A BLAS reads its thread count when it
loads, and the solvers' (inside casadi) load with the first solver, so each setting runs in its own
process: the default environment, and ``OPENBLAS_NUM_THREADS = OMP_NUM_THREADS = MKL_NUM_THREADS
= 1``, alternating ``--blocks`` times. In each, every problem is tuned once (the build), then
``--repeats`` times on the built NLP. Reported: medians of the NLP solver's share (CasADi's SQP,
IPOPT where it does not converge) and of the whole verified design (gridded guess, solves, exact
check, python-control cross-check). Writes ``threads.json``
and ``threads.md`` to ``--out``. Not a timed test.

    python benchmarks/threads.py             # paper, paper_sensitivity, paper_step, each step goal alone
    python benchmarks/threads.py --repeats 3
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path
from typing import Any

from _common import HERE, STEP_CASES, finished, host, jsonable, machine, md_table, step_case, warm_tunes

from seaopt import Tuner, load_problem
from seaopt.cli.threads import THREAD_VARIABLES

ROOT = HERE.parent


def _cases(quick: bool) -> list[tuple[str, Any]]:
    files = ["paper.toml"] if quick else ["paper.toml", "paper_sensitivity.toml", "paper_step.toml"]
    cases = [(f"`problems/{f}`", load_problem(ROOT / "problems" / f)) for f in files]
    return cases + ([] if quick else [(f"`{g}` alone", step_case(g, ld, v)) for g, ld, v in STEP_CASES])


def measure(quick: bool, repeats: int) -> dict[str, dict[str, list[float]]]:
    """In this process: per problem, the build, then ``repeats`` tunes (walls and solver shares [s])."""
    out = {}
    for label, problem in _cases(quick):
        tuner = Tuner()
        tuner.tune(problem)
        walls, ipopt, _ = warm_tunes(tuner, problem, repeats)
        out[label] = {"walls": walls, "ipopt": ipopt}
    return out


def _run(one_thread: bool, quick: bool, repeats: int) -> dict[str, dict[str, list[float]]]:
    env = {k: v for k, v in os.environ.items() if k not in THREAD_VARIABLES}
    if one_thread:
        env.update({name: "1" for name in THREAD_VARIABLES})
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", "--repeats", str(repeats)]
    done = subprocess.run(cmd + (["--quick"] if quick else []), env=env, check=True, capture_output=True,
                          text=True, cwd=HERE)
    return json.loads(done.stdout)


def bench(quick: bool, repeats: int, blocks: int) -> list[dict[str, Any]]:
    """``blocks`` alternations of a default process and a one-thread process."""
    runs: dict[str, dict[str, dict[str, list[float]]]] = {"default": {}, "one thread": {}}
    for _ in range(blocks):
        for name in runs:
            print(f"{name} ...", file=sys.stderr, flush=True)
            for label, times in _run(name == "one thread", quick, repeats).items():
                into = runs[name].setdefault(label, {"walls": [], "ipopt": []})
                into["walls"] += times["walls"]
                into["ipopt"] += times["ipopt"]
    rows = []
    for label in runs["default"]:
        med = {name: {"tune_ms": 1e3 * statistics.median(runs[name][label]["walls"]),
                      "ipopt_ms": 1e3 * statistics.median(runs[name][label]["ipopt"])} for name in runs}
        ratio = med["default"]["tune_ms"] / med["one thread"]["tune_ms"]
        rows.append({"problem": label, **med, "ratio": ratio})
    return rows


def markdown(rows: list[dict[str, Any]], meta: dict[str, Any]) -> str:
    table = md_table(
        ["problem", "solve [ms], default", "solve [ms], one thread", "verified design [ms], default",
         "verified design [ms], one thread", "default / one thread"],
        [[r["problem"], f"{r['default']['ipopt_ms']:.1f}", f"{r['one thread']['ipopt_ms']:.1f}",
          f"{r['default']['tune_ms']:.0f}", f"{r['one thread']['tune_ms']:.0f}", f"{r['ratio']:.2f}x"]
         for r in rows])
    return "\n".join([
        "## One BLAS thread against the default", "",
        f"Each problem tuned with its NLP built, {meta['repeats']} tunes per process, {meta['blocks']} "
        "alternating processes with the default environment and with `OPENBLAS_NUM_THREADS`, "
        "`OMP_NUM_THREADS` and `MKL_NUM_THREADS` = 1, as the CLI runs (medians).", "", table, "",
        f"Machine: {host(meta['machine'])}.", ""])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="paper only, one block of one tune (smoke test)")
    parser.add_argument("--repeats", type=int, default=4, help="tunes per block (default 4)")
    parser.add_argument("--blocks", type=int, default=2, help="alternations (default 2)")
    parser.add_argument("--out", type=Path, default=HERE / "results", help="output directory")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)  # one process's measurement
    args = parser.parse_args(argv)
    if args.repeats < 1 or args.blocks < 1:
        parser.error("--repeats and --blocks must be at least 1")
    if args.quick:
        args.repeats, args.blocks = 1, 1
    if args.child:
        print(json.dumps(measure(args.quick, args.repeats)))
        return 0
    started = machine()
    rows = bench(args.quick, args.repeats, args.blocks)
    meta = {"machine": finished(started), "repeats": args.repeats, "blocks": args.blocks}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "threads.json").write_text(json.dumps(jsonable({**meta, "problems": rows}), indent=1) + "\n")
    text = markdown(rows, meta)
    (args.out / "threads.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
