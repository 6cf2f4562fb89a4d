"""The reliability campaign at scale: N random valid problems (default 2000), every outcome counted.

Each problem is drawn by ``seaopt.campaign.draw_case`` from a seeded generator (seed + index), tuned
and evaluated; the contract (no traceback, status in the vocabulary, ``optimal`` exactly feasible,
stable and cross-checked, ``infeasible`` with a reason and never with a feasible design) is checked
by ``seaopt.campaign.run_case``. Writes ``campaign.json`` and ``campaign.md`` to ``--out`` after
every chunk, so an interrupted run still reports what it counted. Not a timed test.

    python benchmarks/campaign.py                  # 2000 problems, 2 worker processes
    python benchmarks/campaign.py --n 50 --jobs 1  # a quick look
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from contextlib import nullcontext
from pathlib import Path
from typing import Any

import numpy as np
from _common import HERE, jsonable, machine, md_table

from seaopt.campaign import catalogue, draw_case, run_case
from seaopt.errors import SeaoptError

ROOT = HERE.parent


def one(seed: int) -> dict[str, Any]:
    """Draw, tune and check one problem; its outcome as a record."""
    warnings.simplefilter("error", RuntimeWarning)  # as the test suite does: an overflow is a failure
    t0 = time.perf_counter()
    try:
        case = draw_case(np.random.default_rng(seed), catalogue(ROOT / "problems"))
    except SeaoptError as err:
        return {"seed": seed, "status": "rejected", "message": str(err), "broken": [], "seconds": 0.0}
    outcome = run_case(case)
    return {"seed": seed, "status": outcome.status, "message": outcome.message[:300],
            "broken": list(outcome.broken), "mode": case.mode, "loads": len(case.problem.loads),
            "delay": case.problem.loop_delay_s > 0.0, "goals": sorted(case.problem.requirements.active()),
            "seconds": time.perf_counter() - t0}


def write(records: list[dict[str, Any]], args: argparse.Namespace, out: Path, elapsed: float) -> str:
    counts = Counter(r["status"] for r in records)
    broken = [r for r in records if r["broken"]]
    summary = {"problems": len(records), "requested": args.n, "seed": args.seed, "elapsed_s": elapsed,
               "counts": dict(sorted(counts.items())), "contract_broken": len(broken),
               "median_s": float(np.median([r["seconds"] for r in records])) if records else None}
    out.mkdir(parents=True, exist_ok=True)
    (out / "campaign.json").write_text(json.dumps(jsonable({"machine": machine(), "summary": summary,
                                                            "broken": broken, "records": records}),
                                                  indent=1) + "\n")
    rows = [[k, v, f"{100.0 * v / max(len(records), 1):.1f} %"] for k, v in sorted(counts.items())]
    text = [f"## Reliability campaign: {len(records)} of {args.n} random problems (seed {args.seed})", "",
            md_table(["status", "problems", "share"], rows), "",
            f"Contract broken: {len(broken)} (a traceback, an unknown status, an 'optimal' design that is "
            "not exactly feasible, stable and cross-checked, or an 'infeasible' one without a reason or "
            "with a feasible design).", "",
            f"Wall time {elapsed:.0f} s, median {summary['median_s'] or 0:.2f} s per problem, "
            f"{args.jobs} worker process(es).", ""]
    text += [f"- seed {r['seed']}: {r['status']}: {'; '.join(r['broken'])}" for r in broken[:20]]
    (out / "campaign.md").write_text("\n".join(text) + "\n")
    return "\n".join(text)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="4 problems, one process (the smoke test)")
    parser.add_argument("--n", type=int, default=2000, help="number of problems (default 2000)")
    parser.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--out", type=Path, default=HERE / "results", help="output directory")
    args = parser.parse_args(argv)
    if args.quick:
        args.n, args.jobs = 4, 1
    t0 = time.perf_counter()
    records: list[dict[str, Any]] = []
    seeds = list(range(args.seed, args.seed + args.n))
    text = ""
    with ProcessPoolExecutor(max_workers=args.jobs) if args.jobs > 1 else nullcontext() as pool:
        results = pool.map(one, seeds, chunksize=4) if pool is not None else map(one, seeds)
        for k, rec in enumerate(results, start=1):
            records.append(rec)
            if k % 50 == 0 or k == len(seeds):
                text = write(records, args, args.out, time.perf_counter() - t0)
                print(f"[{time.perf_counter() - t0:7.1f} s] {k}/{len(seeds)}: "
                      f"{dict(Counter(r['status'] for r in records))}", file=sys.stderr, flush=True)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
