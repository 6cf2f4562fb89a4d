"""How seaopt's build time, solve time and memory grow with grid size and load scenarios.

Usage::

    python benchmarks/scaling.py [--quick] [--repeats 5] [--seed 0] [--out benchmarks/results]
                                 [--points 50 100 200 400 800 1600] [--loads 1 2 4 8 16 31]

On ``problems/paper.toml``: sweep 1 changes ``problem.grid.points`` (the H-infinity effort grid,
1 load), sweep 2 the number of load scenarios (log-spaced over 0.04..10 kg m^2, grid of 200). Each
size runs in a fresh Python process (so that memory freed by an earlier size is not reused and
hidden): after the imports (the damping fit and the start are computed once by the parent and
passed on) and a tiny warm-up NLP (which loads the
solvers' libraries), the NLP is built once (build time and build memory), then solved ``--repeats`` times
from the same start (seaopt's 10 x 10 gridded guess of the paper problem; crossovers from the
exact metrics of each size's problem): median, min and max solve time, and time per iteration
(iteration counts can change with the size). The solve is seaopt's (CasADi's SQP with qpOASES,
IPOPT where it does not converge); beside it, in the same process, the same solves with IPOPT
alone (``plugin="ipopt"``, the solver before), and the ratio. ``--quick`` runs every size in one process
(faster; memory after the first size is then understated). The growth exponent is
the slope of log(time) against log(size) (``numpy.polyfit``, degree 1, every size of the sweep).

Memory: peak resident-set growth of the child process (Linux ``VmHWM`` reset through
``/proc/self/clear_refs``, minus ``VmRSS`` before), which includes CasADi's C++ allocations;
``tracemalloc`` would see Python's allocations only. Where ``clear_refs`` is not writable, the
``resource.getrusage`` maxrss delta is used (growth beyond the process's earlier peak); the JSON
says which.
"""

from __future__ import annotations

import argparse
import dataclasses
import gc
import json
import math
import re
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import casadi
import numpy as np
from _common import finished, host, jsonable, machine, md_table  # benchmarks/_common.py, beside this script

from seaopt import evaluate
from seaopt.loop.damping import DampingFit
from seaopt.loop.model import log_spaced_loads
from seaopt.problem import Grid, TuningProblem, load_problem
from seaopt.tuning.backends import Solvers, ipopt_options
from seaopt.tuning.guess import GridPoint, grid_guess
from seaopt.tuning.nlp import TuningNLP
from seaopt.tuning.solve import Tuner, backed_off
from seaopt.tuning.status import IPOPT_STATUS

HERE = Path(__file__).resolve().parent
PROBLEMS = HERE.parent / "problems"
DEFAULT_OUT = HERE / "results"


# ----------------------------------------------------------------------------- helpers
class PeakMemory:
    """Peak resident-set growth of a block of code [MiB] (see the module docstring)."""

    def __init__(self) -> None:
        self.method = "VmHWM reset via /proc/self/clear_refs"
        try:
            self._reset()
            self._status()
        except OSError:
            self.method = "resource.getrusage ru_maxrss delta"

    @staticmethod
    def _status() -> dict[str, int]:
        text = Path("/proc/self/status").read_text()
        return {k: int(re.search(rf"{k}:\s+(\d+)", text).group(1))  # type: ignore[union-attr]
                for k in ("VmRSS", "VmHWM")}

    @staticmethod
    def _reset() -> None:
        Path("/proc/self/clear_refs").write_text("5")  # "5": reset the peak RSS to the current RSS

    def start(self) -> None:
        gc.collect()
        if self.method.startswith("VmHWM"):
            self._reset()
            self._before = self._status()["VmRSS"]
        else:
            self._before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss

    def stop(self) -> float:
        if self.method.startswith("VmHWM"):
            return (self._status()["VmHWM"] - self._before) / 1024.0
        return (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - self._before) / 1024.0


def exponent(sizes: list[int], times: list[float]) -> float:
    """Slope of log(time) against log(size); nan with fewer than two sizes."""
    if len(sizes) < 2:
        return math.nan
    return float(np.polyfit(np.log(sizes), np.log(times), 1)[0])


# ----------------------------------------------------------------------------- one size
def sized(base: TuningProblem, kind: str, n: int) -> TuningProblem:
    """``base`` with ``n`` grid points or ``n`` loads."""
    if kind == "points":
        g = base.grid
        return dataclasses.replace(base, grid=Grid(omega_min=g.omega_min, omega_max=g.omega_max, points=n))
    return dataclasses.replace(base, loads=log_spaced_loads(0.04, 10.0, n))


def common_start() -> dict[str, Any]:
    """The damping fit and gridded start of paper.toml, computed once and handed to every child."""
    base = load_problem(PROBLEMS / "paper.toml")
    fit = Tuner().fit(base)
    return {"fit": dataclasses.asdict(fit), "start": dataclasses.asdict(grid_guess(base, fit, (10, 10)).best)}


def measure(kind: str, n: int, repeats: int, common: dict[str, Any]) -> dict[str, Any]:
    """Build once, solve ``repeats`` times (run in a fresh process); times [s], memory [MiB]."""
    base = load_problem(PROBLEMS / "paper.toml")
    tuner = Tuner()
    fit = DampingFit(**{**common["fit"], "coef": tuple(common["fit"]["coef"])})
    start = GridPoint(**common["start"])
    problem = sized(base, kind, n)
    import scipy.linalg  # noqa: F401 - the build imports them lazily: not the NLP's memory
    import scipy.optimize  # noqa: F401
    x = casadi.SX.sym("x")  # warm-up: load the solvers' libraries before anything is measured
    warm = Solvers({"x": x, "f": (x - 1) ** 2}, "sqpmethod", ipopt_options("rule", {}))
    warm.solve(x0=0.0)
    warm.function("ipopt")(x0=0.0)
    mem = PeakMemory()
    mem.start()
    t0 = time.perf_counter()
    nlp = TuningNLP(problem, "rule", fit)
    build_s = time.perf_counter() - t0
    build_mib = mem.stop()
    x0 = tuner.start(nlp, problem, start)
    backed = backed_off(problem)
    mem.start()
    raw = nlp.solve(x0, backed)
    solve_mib = mem.stop()
    times = [raw.solve_s]
    for _ in range(repeats - 1):
        raw = nlp.solve(x0, backed)
        times.append(raw.solve_s)
    ev = evaluate(problem, Kp=raw.Kp, Kd=max(raw.Kd, 0.0), wc=raw.wc, check=False)
    med = statistics.median(times)
    return {
        "size": n, "build_s": build_s, "build_mib": build_mib, "solve_mib": solve_mib,
        "memory_method": mem.method, "solve_s_median": med, "solve_s_min": min(times),
        "solve_s_max": max(times), "repeats": len(times), "iterations": raw.iterations,
        "solve_s_per_iteration": med / max(raw.iterations, 1), "status": raw.return_status,
        "converged": IPOPT_STATUS.get(raw.return_status) == "solved", "feasible": ev.feasible,
        "violated": list(ev.violated), "objective": ev.objective,
        "constraints": int(nlp.constraint_bounds(problem)[0].size),  # the NLP's constraint rows
        "solver": raw.solver, **ipopt_alone(problem, fit, x0, backed, repeats),
    }


def ipopt_alone(problem: TuningProblem, fit: DampingFit, x0: np.ndarray, backed: TuningProblem,
                repeats: int) -> dict[str, Any]:
    """The same solves with IPOPT alone: median time [s], iterations, status."""
    nlp = TuningNLP(problem, "rule", fit, plugin="ipopt")
    times, raw = [], None
    for _ in range(repeats):
        raw = nlp.solve(x0, backed)
        times.append(raw.solve_s)
    assert raw is not None
    return {"ipopt_solve_s_median": statistics.median(times), "ipopt_iterations": raw.iterations,
            "ipopt_status": raw.return_status}


def measure_in_child(
    jobs: list[tuple[str, int]], repeats: int, common: dict[str, Any]
) -> list[dict[str, Any]]:
    """:func:`measure` of each ``(kind, size)`` (one after the other) in a fresh interpreter."""
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", *(f"{k}:{n}" for k, n in jobs),
           "--repeats", str(repeats), "--common", json.dumps(common)]
    done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"{jobs} failed:\n{done.stderr}")
    rows = json.loads(done.stdout.strip().splitlines()[-1])  # Python's json reads its own Infinity/NaN
    for (kind, _), row in zip(jobs, rows, strict=True):
        print(f"  {kind} = {row['size']}: build {row['build_s']:.2f} s, "
              f"solve {1e3 * row['solve_s_median']:.1f} ms", file=sys.stderr)
    return rows


def run_sweeps(sizes: dict[str, list[int]], repeats: int, shared: bool) -> list[dict[str, Any]]:
    """Both sweeps with their fitted exponents (``shared``: every size in one process)."""
    common = common_start()
    jobs = [(kind, n) for kind, ns in sizes.items() for n in ns]
    if shared:
        rows = measure_in_child(jobs, repeats, common)
    else:
        rows = [row for job in jobs for row in measure_in_child([job], repeats, common)]
    out = []
    for kind, ns in sizes.items():
        mine = [row for (k, _), row in zip(jobs, rows, strict=True) if k == kind]
        out.append({
            "kind": kind, "rows": mine,
            "exponent_solve": exponent(ns, [r["solve_s_median"] for r in mine]),
            "exponent_per_iteration": exponent(ns, [r["solve_s_per_iteration"] for r in mine]),
            "exponent_build": exponent(ns, [r["build_s"] for r in mine]),
        })
    return out


# ----------------------------------------------------------------------------- report
LABELS = {"points": "frequency-grid points (1 load)", "loads": "load scenarios (grid of 200 points)"}


def markdown(sweeps: list[dict[str, Any]], meta: dict[str, Any]) -> str:
    """One table per sweep plus the exponents."""
    m = meta["machine"]
    out = ["## Scaling of the NLP solve (`benchmarks/scaling.py`)", "",
           "seaopt's solver (CasADi's SQP with qpOASES, IPOPT where it does not converge) and, beside it, "
           "IPOPT alone on the same NLP from the same start.", "",
           f"paper.toml; one fresh process per size; solve time = median of {meta['args']['repeats']} solves "
           f"after one build; memory = peak RSS growth ({meta['memory_method']}); {host(m)}; "
           f"total {meta['total_s']:.0f} s; seaopt {m['seaopt_git']}.", ""]
    for s in sweeps:
        out += [f"### {LABELS[s['kind']]}", ""]
        out.append(md_table(
            ["size", "constraints", "build [s]", "solve [ms] median (min-max)", "iterations",
             "ms / iteration", "IPOPT alone [ms] (iterations)", "IPOPT / solve", "build mem [MiB]",
             "first-solve mem [MiB]", "status", "exact-feasible", "objective [s/rad]"],
            [[r["size"], r["constraints"], f"{r['build_s']:.2f}",
              f"{1e3 * r['solve_s_median']:.4g} ({1e3 * r['solve_s_min']:.4g}-{1e3 * r['solve_s_max']:.4g})",
              r["iterations"], f"{1e3 * r['solve_s_per_iteration']:.3g}",
              f"{1e3 * r['ipopt_solve_s_median']:.4g} ({r['ipopt_iterations']})",
              f"{r['ipopt_solve_s_median'] / r['solve_s_median']:.2f}x", f"{r['build_mib']:.1f}",
              f"{r['solve_mib']:.1f}", r["status"],
              "yes" if r["feasible"] else "no: " + ", ".join(r["violated"]), f"{r['objective']:.6g}"]
             for r in s["rows"]]))
        out += ["", f"growth exponent (slope of log time vs log size): solve {s['exponent_solve']:.2f}, "
                    f"solve per iteration {s['exponent_per_iteration']:.2f}, build {s['exponent_build']:.2f}",
                ""]
    return "\n".join(out)


def plot(sweeps: list[dict[str, Any]], path: Path) -> None:
    """Log-log time and memory against size, one column per sweep."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 7), layout="constrained")
    axes = fig.subplots(2, len(sweeps), squeeze=False)
    for col, s in enumerate(sweeps):
        sizes = np.array([r["size"] for r in s["rows"]], dtype=float)
        med = np.array([r["solve_s_median"] for r in s["rows"]])
        lo = med - np.array([r["solve_s_min"] for r in s["rows"]])
        hi = np.array([r["solve_s_max"] for r in s["rows"]]) - med
        ax = axes[0, col]
        ax.errorbar(sizes, med, yerr=[lo, hi], marker="o", capsize=3,
                    label=f"solve (median, min-max), slope {s['exponent_solve']:.2f}")
        ax.plot(sizes, [r["solve_s_per_iteration"] for r in s["rows"]], marker="^", linestyle=":",
                label=f"solve per iteration, slope {s['exponent_per_iteration']:.2f}")
        ax.plot(sizes, [r["ipopt_solve_s_median"] for r in s["rows"]], marker="v", linestyle="-.",
                label="IPOPT alone (median)")
        ax.plot(sizes, [r["build_s"] for r in s["rows"]], marker="s", linestyle="--",
                label=f"build, slope {s['exponent_build']:.2f}")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(f"{LABELS[s['kind']]} [-]")
        ax.set_ylabel("wall time [s]")
        ax.set_title(f"seaopt's solve vs {s['kind']}")
        ax.grid(True, which="both", alpha=0.3)
        bottom, top = ax.get_ylim()
        ax.set_ylim(bottom, top * 30.0)  # room above the build line, so the legend hides no point
        ax.legend(loc="upper left")
        ax = axes[1, col]
        for key, label, marker in (("build_mib", "build", "s"), ("solve_mib", "first solve", "o")):
            values = np.array([max(r[key], 1e-2) for r in s["rows"]])  # log axis: floor at 0.01 MiB
            ax.plot(sizes, values, marker=marker, label=f"{label} peak RSS growth")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(f"{LABELS[s['kind']]} [-]")
        ax.set_ylabel("peak RSS growth [MiB] (floor 0.01)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    fig.savefig(path, dpi=120)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true",
                        help="points 50, 100 and loads 1, 2; 1 repeat; one process for all, not one per size")
    parser.add_argument("--seed", type=int, default=0,
                        help="recorded only: nothing here is random (the solves are deterministic)")
    parser.add_argument("--repeats", type=int, default=5, help="timed solves per size")
    parser.add_argument("--points", type=int, nargs="+", default=[50, 100, 200, 400, 800, 1600])
    parser.add_argument("--loads", type=int, nargs="+", default=[1, 2, 4, 8, 16, 31])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output directory")
    parser.add_argument("--child", nargs="+", help=argparse.SUPPRESS)  # KIND:N [KIND:N ...]
    parser.add_argument("--common", help=argparse.SUPPRESS)  # the child's fit and start, as JSON
    args = parser.parse_args(argv)
    if args.child:  # in a fresh process: print the rows of these KIND:N jobs as JSON
        common = json.loads(args.common)
        jobs = [job.split(":") for job in args.child]
        print(json.dumps([measure(kind, int(n), args.repeats, common) for kind, n in jobs]))
        return 0
    if args.quick:
        args.points, args.loads, args.repeats = [50, 100], [1, 2], 1
    t_start = time.perf_counter()
    meta: dict[str, Any] = {"machine": machine(),
                            "args": {k: str(v) if isinstance(v, Path) else v for k, v in vars(args).items()}}
    sweeps = run_sweeps({"points": args.points, "loads": args.loads}, args.repeats, shared=args.quick)
    meta["memory_method"] = sweeps[0]["rows"][0]["memory_method"]
    meta["total_s"] = time.perf_counter() - t_start
    meta["machine"] = finished(meta["machine"])
    text = markdown(sweeps, meta)
    print(text)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "scaling.md").write_text(text)
    (args.out / "scaling.json").write_text(json.dumps(jsonable({**meta, "sweeps": sweeps}), indent=1))
    plot(sweeps, args.out / "scaling.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
