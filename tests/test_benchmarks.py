"""Smoke test: every benchmark script runs in --quick mode and writes parseable Markdown and JSON.

The scripts are loaded from their files (they are scripts, not a package; nothing edits sys.path).
Their shared helpers, ``benchmarks/_common.py``, are loaded the same way and registered as the
module ``_common`` they import (run as scripts, Python finds it beside them).
"""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"

#: script -> files it must write
OUTPUTS = {
    "solvers": ("solvers.md", "solvers.json"),
    "scaling": ("scaling.md", "scaling.json", "scaling.png"),
    "sweep": ("sweep.md", "sweep.json", "sweep.png"),
    "cli": ("cli.md", "cli.json"),
    "campaign": ("campaign.md", "campaign.json"),
    "goals": ("goals.md", "goals.json"),
    "robust": ("robust.md", "robust.json"),
    "pipeline": ("pipeline.md", "pipeline.json"),
    "threads": ("threads.md", "threads.json"),
}


@pytest.fixture
def load(monkeypatch):
    def _module(module_name: str, path: Path):
        spec = importlib.util.spec_from_file_location(module_name, path)
        module = importlib.util.module_from_spec(spec)
        monkeypatch.setitem(sys.modules, spec.name, module)  # dataclasses look their module up there
        spec.loader.exec_module(module)
        return module

    def _load(name: str):
        _module("_common", BENCHMARKS / "_common.py")
        return _module(f"benchmark_{name}", BENCHMARKS / f"{name}.py")

    return _load


@pytest.mark.parametrize("name", list(OUTPUTS))
def test_quick_run(name, load, tmp_path, capsys):
    assert load(name).main(["--quick", "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    for file in OUTPUTS[name]:
        assert (tmp_path / file).stat().st_size > 0, file
    md = (tmp_path / f"{name}.md").read_text()
    assert md.startswith("## ") and "|---|" in md
    assert md.strip() in printed  # the table printed is the table written
    data = json.loads((tmp_path / f"{name}.json").read_text())
    assert data["machine"]["cores"] >= 1
    if name != "campaign":  # every timed table says how fast the host was while it ran
        probes = data["machine"]["speed_probe_ms"], data["machine"]["speed_probe_end_ms"]  # before and after
        assert min(probes) > 0.0 and all(f"{p:.0f} ms" in md for p in probes) and "speed probe" in md
    if name == "solvers":
        solvers = {row["solver"]: row for row in data["summary"]}
        assert solvers["ipopt-exact"]["success_rate"] == 1.0
        assert solvers["brute-force"]["feasible_rate"] == 1.0
    if name == "goals":
        assert [r["status"] for r in data["problems"]] == ["optimal", "optimal"]
        assert "disk_margin_min" in data["problems"][1]["binding"]
        (step,) = data["step_goals"]
        assert step["status"] == "optimal" and "settling_time_max_s" in step["binding"]
    if name == "robust":
        assert data["three_body"]["three_body"]["status"] == "optimal" and data["three_body"]["price"] > 0.0
        assert data["uncertain"]["status"] == "robust" and data["uncertain"]["met"] == 20
        labels = [r["label"] for r in data["comparison"]]
        assert labels[-2:] == ["seaopt three-body", "seaopt box-robust"]
    if name == "pipeline":
        (paper,) = data["problems"]
        assert paper["status"] == paper["warm_status"] == "optimal" and paper["same_design_warm"]
        assert paper["guesses_per_warm_tune"] == 0.0 and paper["solves_per_tune"] >= 1
        assert paper["baseline"]["evaluations"] > 0
        assert all(paper["phases_ms"][k] > 0.0 for k in ("guess", "solve", "exact", "cross_check"))
    if name == "threads":
        (paper,) = data["problems"]
        assert paper["default"]["tune_ms"] > 0.0 and paper["one thread"]["tune_ms"] > 0.0
    if name == "scaling":
        assert [s["kind"] for s in data["sweeps"]] == ["points", "loads"]
    if name == "sweep":
        runs = data["runs"]
        assert [len(runs[w]["points"]) for w in ("reuse-warm", "reuse-guess", "rebuild")] == [6, 6, 6]
        assert [runs[w]["builds"] for w in ("reuse-warm", "reuse-guess", "rebuild")] == [1, 1, 6]
        # the same NLP from the same gridded start must give the rebuild's designs
        assert data["summary"]["reuse-guess"]["vs_rebuild"]["worse"] == 0
        assert all(data["summary"][w]["agree"] == 6 for w in ("reuse-warm", "reuse-guess", "rebuild"))
    if name == "cli":
        runs = data["runs"]
        assert {"interpreter", "import seaopt", "seaopt --help", "bad input", "import control", "seaopt tune",
                "damping fit", "python-control cross-check"} <= set(runs)
        assert set(data["summary"]["targets"]) == {"import seaopt", "seaopt --help", "bad input",
                                                   "seaopt tune - import control"}
        assert all(len(v) == 1 and v[0] > 0.0 for v in runs.values())
        # the target is the CLI above the python-control floor, both from the same run (a timing
        # comparison of two single runs is the machine's: 2.63 s against 2.86 s under load)
        tune_above = data["summary"]["targets"]["seaopt tune - import control"]["median_s"]
        assert tune_above == runs["seaopt tune"][0] - runs["import control"][0]
