"""The reliability campaign at scale: N random valid problems (default 2000), every outcome counted.

Each problem is drawn by ``seaopt.campaign.draw_case`` from a seeded generator (seed + index), tuned
and evaluated; the contract (no traceback, status in the vocabulary, ``optimal`` exactly feasible,
stable and cross-checked, ``infeasible`` with a reason and never with a feasible design) is checked
by ``seaopt.campaign.run_case``. Writes ``campaign.json`` and ``campaign.md`` to ``--out`` after
every chunk, so an interrupted run still reports what it counted. Not a timed test.

    python benchmarks/campaign.py                  # 2000 problems, 2 worker processes
    python benchmarks/campaign.py --n 50 --jobs 1  # a quick look
    python benchmarks/campaign.py --family vocabulary --n 500   # the wider goal vocabulary
    python benchmarks/campaign.py --seed 1600 --n 400 --merge   # add seeds to the recorded counts

Every record names the commit it ran on (``code``); ``--merge`` keeps the recorded seeds outside
the new range, so counts from several runs add up and say which code gave which. Worker processes
are replaced every :data:`TASKS_PER_WORKER` problems (CasADi and python-control caches grow in a
long-lived process: 4-5 GB after ~800 tunes).
"""

from __future__ import annotations

import argparse
import functools
import json
import multiprocessing
import sys
import time
import warnings
from collections import Counter
from contextlib import nullcontext
from pathlib import Path
from typing import Any

import numpy as np
from _common import HERE, git_state, jsonable, machine, md_table

from seaopt.campaign import FAMILIES, TIME_LIMIT_S, catalogue, draw_case, run_case
from seaopt.errors import SeaoptError

ROOT = HERE.parent
#: problems a worker process tunes before a fresh one replaces it
TASKS_PER_WORKER = 40


def one(seed: int, family: str = "report", code: str = "") -> dict[str, Any]:
    """Draw, tune and check one problem; its outcome as a record."""
    warnings.simplefilter("error", RuntimeWarning)  # as the test suite does: an overflow is a failure
    t0 = time.perf_counter()
    try:
        case = draw_case(np.random.default_rng(seed), catalogue(ROOT / "problems"), FAMILIES[family])
    except SeaoptError as err:
        return {"seed": seed, "status": "rejected", "message": str(err), "broken": [], "seconds": 0.0,
                "code": code}
    outcome = run_case(case)
    return {"seed": seed, "code": code, "status": outcome.status, "message": outcome.message[:300],
            "broken": list(outcome.broken), "mode": case.mode, "loads": len(case.problem.loads),
            "delay": case.problem.loop_delay_s > 0.0, "goals": sorted(case.problem.requirements.active()),
            "seconds": time.perf_counter() - t0}


def stem(family: str) -> str:
    """File stem of a family's results."""
    return "campaign" if family == "report" else f"campaign_{family}"


def recorded(out: Path, family: str) -> list[dict[str, Any]]:
    """The records of an earlier run of ``family`` (none if there is none)."""
    path = out / f"{stem(family)}.json"
    return list(json.loads(path.read_text())["records"]) if path.exists() else []


def write(records: list[dict[str, Any]], args: argparse.Namespace, out: Path, elapsed: float) -> str:
    records = sorted(records, key=lambda r: r["seed"])
    counts = Counter(r["status"] for r in records)
    broken = [r for r in records if r["broken"]]
    seconds = [r["seconds"] for r in records]
    summary = {"problems": len(records), "family": args.family, "elapsed_s": elapsed,
               "seeds": [records[0]["seed"], records[-1]["seed"]] if records else [],
               "counts": dict(sorted(counts.items())), "contract_broken": len(broken),
               "median_s": float(np.median(seconds)) if records else None,
               "over_60_s": sum(t > 60.0 for t in seconds), "max_s": max(seconds, default=None),
               "time_limit_s": TIME_LIMIT_S, "code": dict(Counter(r.get("code", "?") for r in records))}
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{stem(args.family)}.json").write_text(json.dumps(jsonable(
        {"machine": machine(), "summary": summary, "broken": broken, "records": records}), indent=1) + "\n")
    rows = [[k, v, f"{100.0 * v / max(len(records), 1):.1f} %"] for k, v in sorted(counts.items())]
    codes = ", ".join(f"{n} on {c}" for c, n in summary["code"].items())
    text = [f"## Reliability campaign ({args.family} goals): {len(records)} random problems "
            f"(seeds {summary['seeds'][0] if records else '-'}-{summary['seeds'][-1] if records else '-'})",
            "", md_table(["status", "problems", "share"], rows), "",
            f"Contract broken: {len(broken)} (a traceback, an unknown status, an 'optimal' design that is "
            "not exactly feasible, stable and cross-checked, or an 'infeasible' one without a reason or "
            "with a feasible design).", "",
            f"Median {summary['median_s'] or 0:.2f} s per problem, {summary['over_60_s']} over 60 s, "
            f"slowest {summary['max_s'] or 0:.0f} s (time limit {TIME_LIMIT_S:g} s per tune); this run's "
            f"wall time {elapsed:.0f} s with {args.jobs} worker process(es). Code: {codes}.", ""]
    by_code = sorted({r.get("code", "?") for r in records})
    if len(by_code) > 1:  # merged runs: the counts of each code apart
        statuses = sorted(counts)
        tally = Counter((r.get("code", "?"), r["status"]) for r in records)
        table = [[c, *(tally[(c, st)] for st in statuses)] for c in by_code]
        text += ["By code:", "", md_table(["code", *statuses], table), ""]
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
    parser.add_argument("--family", choices=sorted(FAMILIES), default="report",
                        help="goals drawn: the report's (default) or the wider vocabulary")
    parser.add_argument("--merge", action="store_true",
                        help="keep the recorded seeds outside this run's range (counts add up)")
    args = parser.parse_args(argv)
    if args.quick:
        args.n, args.jobs = 4, 1
    t0 = time.perf_counter()
    seeds = list(range(args.seed, args.seed + args.n))
    new = set(seeds)
    records = [r for r in recorded(args.out, args.family) if r["seed"] not in new] if args.merge else []
    text = ""
    task = functools.partial(one, family=args.family, code=git_state())
    # multiprocessing.Pool, not ProcessPoolExecutor: the executor's max_tasks_per_child hung on
    # Python 3.11 once its first workers retired (no replacements were started)
    spawn = multiprocessing.get_context("spawn")
    with (spawn.Pool(processes=args.jobs, maxtasksperchild=TASKS_PER_WORKER) if args.jobs > 1
          else nullcontext()) as pool:
        results = pool.imap(task, seeds) if pool is not None else map(task, seeds)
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
