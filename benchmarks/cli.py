"""Wall time of the CLI ``seaopt tune problems/paper.toml``, from process start to exit, by phase.

Usage::

    python benchmarks/cli.py [--quick] [--repeats 5] [--problem problems/paper.toml]
                             [--out benchmarks/results]

Every measurement is a fresh Python process (imports are what a user pays each time):

- ``interpreter``: ``python -c pass``, start and exit of the interpreter alone;
- ``import seaopt``: ``python -c "import seaopt"`` (python-control, scipy and matplotlib load where
  they are used, not here);
- ``seaopt --help`` and ``bad input`` (``seaopt tune`` of a file that does not exist, exit 2): what a
  user pays before any work;
- ``import control``: ``python -c "import control"``, the floor that the python-control
  cross-check puts under any CLI that runs it;
- ``seaopt tune``: the whole CLI as a user runs it, the installed ``seaopt`` script where there
  is one beside this Python, else ``python -m seaopt.cli``;
- phases: one more process that imports, then runs the steps of :meth:`seaopt.Tuner.tune` one by
  one under timers (imports in the order the CLI pays them, the damping fit, the gridded guess, the
  NLP build, the start and the solve, the exact metrics and the python-control cross-check).

The table gives the median, minimum and maximum over ``--repeats`` runs of each; the phases do not
include interpreter start and exit, which ``interpreter`` measures. The processes run with Python's
bytecode cache on, as an installed package has it (``PYTHONDONTWRITEBYTECODE`` is dropped from their
environment, and one warm-up import writes the cache): without it every import compiles seaopt's
sources again, about 0.15 s more.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
DEFAULT_OUT = HERE / "results"
DEFAULT_PROBLEM = HERE.parent / "problems" / "paper.toml"
#: the performance issue's targets [s]: imports, the CLI before any work, and tune above its floor
TARGETS = {"import seaopt": 0.4, "seaopt --help": 0.5, "bad input": 0.5, "seaopt tune - import control": 0.5}


def phases(problem_path: str) -> dict[str, float]:
    """Seconds of each step of one tuning, imports first, in a process that has imported nothing."""
    out: dict[str, float] = {}
    t = time.perf_counter()

    def lap(name: str) -> None:
        nonlocal t
        now = time.perf_counter()
        out[name] = now - t
        t = now

    import casadi  # noqa: F401
    import numpy  # noqa: F401

    lap("import numpy + casadi")
    import control  # noqa: F401

    lap("import python-control")
    from seaopt import evaluate, load_problem
    from seaopt.check import cross_check
    from seaopt.cli import main  # noqa: F401  (what the CLI imports besides)
    from seaopt.tuning.guess import grid_guess
    from seaopt.tuning.solve import Tuner, backed_off

    lap("import seaopt (rest)")
    problem = load_problem(problem_path)
    tuner = Tuner()
    lap("load problem")
    tuner.fit(problem)
    lap("damping fit")
    guess = grid_guess(problem, tuner.kd_of(problem))
    lap("gridded guess")
    nlp, _ = tuner.nlp(problem)
    lap("build NLP (the first nlpsol loads the solver libraries)")
    raw = nlp.solve(tuner.start(nlp, problem, guess.starts[0]), backed_off(problem))
    lap("start + solve")
    ev = evaluate(problem, Kp=raw.Kp, Kd=raw.Kd, wc=raw.wc, check=False)
    lap("exact metrics")
    agrees = cross_check(problem.spec(), ev.design, problem.loads, ev.scenarios).agrees
    lap("python-control cross-check")
    if not (ev.feasible and agrees):
        raise RuntimeError(f"the timed tuning of {problem_path} is not a checked feasible design")
    return out


def user_env() -> dict[str, str]:
    """This process's environment with the bytecode cache on (what a user's installation has)."""
    return {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def wall(cmd: list[str], status: int = 0) -> float:
    """Wall time [s] of one run of ``cmd``, which must exit with ``status``."""
    t0 = time.perf_counter()
    done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=300,
                          env=user_env())
    if done.returncode != status:
        raise RuntimeError(f"{' '.join(cmd)} exited with {done.returncode}, not {status}")
    return time.perf_counter() - t0


def cli_command(*args: str) -> list[str]:
    """``seaopt ARGS`` with the script installed beside this Python, else ``-m``."""
    script = shutil.which("seaopt", path=str(Path(sys.executable).parent))
    return [script, *args] if script else [sys.executable, "-m", "seaopt.cli", *args]


def measure(problem: str, repeats: int) -> dict[str, list[float]]:
    """Every measurement ``repeats`` times, interleaved so that a slow spell hits all alike."""
    runs: dict[str, list[float]] = {}
    child = [sys.executable, str(Path(__file__).resolve()), "--child", problem]
    wall([sys.executable, "-c", "import seaopt.cli, seaopt.check, seaopt.loop.systems"])  # writes the cache
    for _ in range(repeats):
        runs.setdefault("interpreter", []).append(wall([sys.executable, "-c", "pass"]))
        runs.setdefault("import seaopt", []).append(wall([sys.executable, "-c", "import seaopt"]))
        runs.setdefault("seaopt --help", []).append(wall(cli_command("--help")))
        runs.setdefault("bad input", []).append(wall(cli_command("tune", "no-such-problem.toml"), status=2))
        runs.setdefault("import control", []).append(wall([sys.executable, "-c", "import control"]))
        runs.setdefault("seaopt tune", []).append(wall(cli_command("tune", problem)))
        done = subprocess.run(child, check=True, capture_output=True, text=True, timeout=300, env=user_env())
        for name, seconds in json.loads(done.stdout).items():
            runs.setdefault(name, []).append(seconds)
    return runs


def summary(runs: dict[str, list[float]]) -> dict[str, Any]:
    """Medians, the floor python-control puts under the CLI, and the target's verdict."""
    med = {name: statistics.median(v) for name, v in runs.items()}
    cli, floor = med["seaopt tune"], med["import control"]
    not_seaopt = ("interpreter", "import seaopt", "seaopt --help", "bad input", "import control",
                  "seaopt tune", "import python-control")
    measured = {**{k: med[k] for k in ("import seaopt", "seaopt --help", "bad input")},
                "seaopt tune - import control": cli - floor}
    return {
        "cli_median_s": cli,
        "import_control_median_s": floor,
        # seaopt's own imports and steps, each a median: no interpreter, no python-control import
        "seaopt_own_s": sum(v for name, v in med.items() if name not in not_seaopt),
        "targets": {k: {"target_s": TARGETS[k], "median_s": v, "met": v <= TARGETS[k]}
                    for k, v in measured.items()},
    }


def markdown(runs: dict[str, list[float]], meta: dict[str, Any]) -> str:
    from _common import host, md_table  # benchmarks/_common.py, beside this script

    s = meta["summary"]
    rows = [[name, f"{statistics.median(v):.3f}", f"{min(v):.3f}", f"{max(v):.3f}"]
            for name, v in runs.items()]
    m = meta["machine"]
    lines = [
        f"## CLI wall time: `seaopt tune {meta['problem']}`",
        "",
        f"Machine: {host(m)}; "
        f"Python {m['python']}, numpy {m['numpy']}, scipy {m['scipy']}, casadi {m['casadi']}, "
        f"control {meta['control']}; seaopt {m['seaopt_git']}. {meta['repeats']} fresh processes each.",
        "",
        md_table(["measurement", "median [s]", "min [s]", "max [s]"], rows),
        "",
        md_table(["target", "median [s]", "target [s]", "verdict"],
                 [[k, f"{t['median_s']:.3f}", f"{t['target_s']:.1f}", "met" if t["met"] else "NOT met"]
                  for k, t in s["targets"].items()]),
        "",
        f"- Whole CLI: {s['cli_median_s']:.2f} s median; `python -c \"import control\"` alone: "
        f"{s['import_control_median_s']:.2f} s, the floor under any CLI that runs the python-control "
        "cross-check.",
        f"- seaopt's own share (the phases but python-control's import, medians summed): "
        f"{s['seaopt_own_s']:.2f} s; the rest of the CLI is python-control's import, interpreter start "
        "and exit (which tears the imported modules down again), the comparison rows and printing.",
    ]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="1 repeat")
    parser.add_argument("--repeats", type=int, default=5, help="fresh processes per measurement")
    parser.add_argument("--problem", default=str(DEFAULT_PROBLEM), help="problem file to tune")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output directory")
    parser.add_argument("--child", help=argparse.SUPPRESS)  # PROBLEM: print the phases as JSON
    args = parser.parse_args(argv)
    if args.child:
        print(json.dumps(phases(args.child)))
        return 0
    from _common import finished, jsonable, machine

    from seaopt.problem import load_problem

    load_problem(args.problem)  # a bad file fails here, in one line, not in a child's traceback
    repeats = 1 if args.quick else args.repeats
    started = machine()
    runs = measure(args.problem, repeats)
    import control

    meta: dict[str, Any] = {"machine": finished(started), "control": control.__version__, "repeats": repeats,
                            "problem": Path(args.problem).name, "summary": summary(runs)}
    text = markdown(runs, meta)
    print(text)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "cli.md").write_text(text)
    (args.out / "cli.json").write_text(json.dumps(jsonable({**meta, "runs": runs}), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
