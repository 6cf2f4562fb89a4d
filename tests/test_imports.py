"""What ``import seaopt`` and the CLI load before any work: python-control, scipy, matplotlib where used."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

HEAVY = ("control", "scipy", "matplotlib")
PAPER = Path(__file__).resolve().parents[1] / "problems" / "paper.toml"


def _loaded(code: str) -> list[str]:
    probe = f"{code}\nimport json, sys\nprint(json.dumps(sorted(m for m in {HEAVY!r} if m in sys.modules)))"
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120,
                          check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("code", [
    "import seaopt",
    "import seaopt.cli",
    "from seaopt.cli import main\ntry:\n    main(['--help'])\nexcept SystemExit:\n    pass",
    "from seaopt.cli import main\nassert main(['tune', 'no-such-problem.toml']) == 2",
])
def test_nothing_heavy_is_imported_before_it_is_used(code):
    assert _loaded(code) == []


def test_a_tune_loads_python_control_for_its_cross_check():
    code = ("import seaopt\nfrom seaopt.loop.controller import Design\n"
            f"seaopt.evaluate(seaopt.load_problem({str(PAPER)!r}), Design(Kp=3.0, Kd=0.019, wc=105.4))")
    assert "control" in _loaded(code)  # the probe sees a module that is loaded: the test can fail
