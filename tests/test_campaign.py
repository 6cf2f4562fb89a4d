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
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from seaopt.campaign import VOCABULARY, catalogue, draw_case, run_case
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


@settings(max_examples=40, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(min_value=0, max_value=2**32 - 1))
def test_random_problems_with_the_wider_goal_vocabulary_keep_the_contract(seed):
    """As above, with sensitivity, disk-margin, passivity, pole and step goals."""
    try:
        case = draw_case(np.random.default_rng(seed), BASES, VOCABULARY)
    except SeaoptError:
        return
    outcome = run_case(case)
    assert outcome.broken == (), (seed, outcome)


#: seeds of benchmarks/campaign.py that once ended in check_failed (the class in the comment)
REGRESSIONS = {
    99: "loaded effort peaking at DC, below the grid",
    105: "objective's first crossing on a shallow dip of |H_ry|",
    290: "IPOPT converged to a loop that its delay destabilises",
    1226: "python-control's interpolated bandwidth 1.6e-6 off",
    1350: "objective's first crossing on a shallow dip of |H_ry|",
}


@pytest.mark.parametrize("seed", sorted(REGRESSIONS))
def test_campaign_regressions(seed):
    outcome = run_case(draw_case(np.random.default_rng(seed), BASES))
    assert outcome.broken == (), (seed, outcome)
    assert outcome.status != "check_failed", (seed, REGRESSIONS[seed], outcome.message)


def test_loaded_effort_below_its_dc_value_is_proven():
    """Seed 99: the loaded effort's level lies below |H_ru(0)|, which no design moves."""
    outcome = run_case(draw_case(np.random.default_rng(99), BASES))
    assert outcome.status == "infeasible" and outcome.message.startswith("proven infeasible"), outcome.message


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
