"""Helpers shared by the benchmark scripts: machine description, JSON and Markdown output.

The scripts run as ``python benchmarks/<name>.py``, so this file, beside them, is importable as
``_common`` (Python puts a script's own folder first on its path).
"""

from __future__ import annotations

import dataclasses
import math
import os
import platform
import subprocess
import time
from pathlib import Path
from typing import Any

import casadi
import numpy as np
import scipy

from seaopt import Load, load_problem

__all__ = ["machine", "finished", "host", "speed_probe", "QUIET_PROBE_MS", "git_state", "jsonable",
           "md_table", "STEP_CASES", "step_case", "warm_tunes"]

HERE = Path(__file__).resolve().parent


#: a reference :func:`speed_probe` [ms]: the fastest seen on this project's 2-core machine when it was
#: set (2026-12-24; 35 ms once since); its host is shared, and within one hour the probe took from 39
#: to 116 ms with nothing else running here
QUIET_PROBE_MS = 39.0


def speed_probe(repeats: int = 7) -> float:
    """A fixed pure-Python loop (one million additions), the median of ``repeats`` runs [ms].

    Absolute timings scale with it: a run whose probe is 1.5x :data:`QUIET_PROBE_MS` ran on a host
    that was that much slower, whatever seaopt did.
    """
    times = []
    for _ in range(repeats):
        t0, total = time.perf_counter(), 0
        for i in range(1_000_000):
            total += i
        times.append(time.perf_counter() - t0)
    return 1e3 * sorted(times)[repeats // 2]


def host(m: dict[str, Any]) -> str:
    """``m`` (:func:`machine`, :func:`finished`) in words: CPU, cores, load and the speed probes."""
    probe, end = m["speed_probe_ms"], m.get("speed_probe_end_ms")
    at_end = "" if end is None else f", {end:.0f} ms at the end"
    return (f"{m['cpu']}, {m['cores']} cores, load average {m['load_average'][0]:.2f} at start, speed probe "
            f"{probe:.0f} ms at the start{at_end} (reference {QUIET_PROBE_MS:.0f} ms, the fastest seen when "
            f"it was set; {max(probe, end or probe) / QUIET_PROBE_MS:.2f}x it at the slowest)")


def finished(m: dict[str, Any]) -> dict[str, Any]:
    """``m`` (:func:`machine`, taken before the run) with the speed probe after it: a host that slowed
    during the run shows in the two probes."""
    return {**m, "speed_probe_end_ms": speed_probe()}


def machine() -> dict[str, Any]:
    """CPU, cores, load, the host's speed (:func:`speed_probe`) and library versions of this run."""
    cpu = platform.processor() or "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "load_average": list(os.getloadavg()),
            "speed_probe_ms": speed_probe(),
            "python": platform.python_version(), "numpy": np.__version__, "scipy": scipy.__version__,
            "casadi": casadi.__version__, "platform": platform.platform(), "seaopt_git": git_state()}


def git_state() -> str:
    """Commit of the checkout, plus "+ modified: ..." for uncommitted changes under seaopt/."""
    def git(*cmd: str) -> str:
        done = subprocess.run(["git", "-C", str(HERE.parent), *cmd], capture_output=True, text=True,
                              timeout=30, check=False)
        return done.stdout if done.returncode == 0 else ""

    commit = git("rev-parse", "--short", "HEAD").strip() or "unknown"
    changed = [line[3:] for line in git("status", "--porcelain", "--", "seaopt").splitlines() if line]
    return commit + (f" + modified: {', '.join(changed)}" if changed else "")


def jsonable(x: Any) -> Any:
    """Infinities as "inf"/"-inf", nan as null (seaopt's JSON convention), recursively."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [jsonable(v) for v in x]
    if isinstance(x, bool | int | str) or x is None:
        return x
    if isinstance(x, float | np.floating):
        v = float(x)
        return None if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else v
    return str(x)


def md_table(headers: list[str], rows: list[list[Any]]) -> str:
    """A Markdown table."""
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


#: each step goal alone on the paper problem at one load, at a level where it binds (the cases of
#: tests/test_goals.py): ``(goal, load (I_l [kg m^2], d_l [N m s/rad]), levels)``
STEP_CASES: tuple[tuple[str, tuple[float, float], dict[str, Any]], ...] = (
    ("overshoot_max_pct", (1.5874, 0.0), {"overshoot_max_pct": 2.0}),
    ("rise_time_max_s", (1.5874, 0.0), {"rise_time_max_s": 0.0049, "effort_max_db": None}),
    ("settling_time_max_s", (1.5874, 0.0), {"settling_time_max_s": 0.02}),
    ("iae_max", (0.04, 0.5), {"iae_max": 0.0061, "effort_max_db": None}),
    ("disturbance_peak_max", (0.04, 0.0), {"disturbance_peak_max": 0.0372, "effort_max_db": None}),
    ("disturbance_recovery_max_s", (0.04, 0.0),
     {"disturbance_recovery_max_s": 0.00836, "effort_max_db": None}),
)


def step_case(goal: str, load: tuple[float, float], levels: dict[str, Any]) -> Any:
    """The paper problem at one load with ``levels`` (one of :data:`STEP_CASES`)."""
    paper = load_problem(HERE.parent / "problems" / "paper.toml")
    ld = Load(I_l=load[0], d_l=load[1])
    return dataclasses.replace(paper, name=f"paper_{goal}", loads=(ld,),
                               requirements=paper.requirements.replace(**levels),
                               objective=dataclasses.replace(paper.objective, design_load=ld))


def warm_tunes(tuner: Any, problem: Any, repeats: int) -> tuple[list[float], list[float], Any]:
    """``repeats`` tunes on ``tuner`` (its NLP built): walls [s], the solver's shares [s], the last result."""
    walls, ipopt, result = [], [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = tuner.tune(problem)
        walls.append(time.perf_counter() - t0)
        ipopt.append(result.solver.solve_s)
    return walls, ipopt, result
