"""The reliability campaign inside CI: random valid problems keep the documented contract.

Each example draws a problem from the bundled catalogue with every plant parameter scaled
within [1/3, 3], random goals and levels, loads, loop delay and mode (seaopt.campaign). The
contract: no traceback; the status is in the vocabulary; "optimal" means exactly feasible,
stable and python-control agreeing; "infeasible" has a reason and never comes with a feasible
design. ``benchmarks/campaign.py`` runs the same on 2000 problems and writes the counts.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from seaopt.campaign import catalogue, draw_case, run_case
from seaopt.errors import SeaoptError

ROOT = Path(__file__).resolve().parent.parent
BASES = catalogue(ROOT / "problems")


@settings(max_examples=200, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(min_value=0, max_value=2**32 - 1))
def test_random_valid_problems_keep_the_contract(seed):
    try:
        case = draw_case(np.random.default_rng(seed), BASES)
    except SeaoptError:
        return  # a draw outside the documented ranges is bad input, tested elsewhere
    outcome = run_case(case)
    assert outcome.broken == (), (seed, outcome)


def test_same_input_same_output(tmp_path):
    """Two runs of the same problem give the same JSON apart from timing fields."""
    from seaopt import load_problem, tune

    def strip(d):
        if isinstance(d, dict):
            return {k: strip(v) for k, v in d.items() if not (k.endswith("_s") or k == "build_s")}
        if isinstance(d, list):
            return [strip(v) for v in d]
        return d

    problem = load_problem(ROOT / "problems" / "paper_robust.toml")
    a, b = (json.dumps(strip(tune(problem).to_dict()), sort_keys=True, default=str) for _ in range(2))
    assert a == b
