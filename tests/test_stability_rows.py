"""The NLP's stability rows under a loop delay: positive exactly when the exact check finds it stable."""

from __future__ import annotations

import dataclasses

import numpy as np

from seaopt.loop.controller import Design
from seaopt.loop.metrics import MetricGrid, margins, stability
from seaopt.loop.responses import response_function
from seaopt.problem import load_problem
from seaopt.tuning.nlp import TuningNLP
from seaopt.tuning.solve import backed_off
from seaopt.tuning.start import start_context


def _rows(nlp, problem, design, prefix):
    """Values of the NLP rows named ``prefix[i]`` at ``design``, one array per load."""
    x = nlp.start(start_context(problem, design))
    g = np.asarray(nlp.functions["g"](x, nlp.parameters(backed_off(problem)))).ravel()
    named = {blk.name: blk.index for blk in nlp.builder.rows}
    return [g[named[f"{prefix}[{i}]"]] for i in range(len(problem.loads)) if f"{prefix}[{i}]" in named]


def _designs(n, seed):
    rng = np.random.default_rng(seed)
    return [Design(Kp=float(rng.uniform(0.05, 40.0)), Kd=float(10 ** rng.uniform(-4, -0.5)),
                   wc=float(10 ** rng.uniform(0.5, 4.3))) for _ in range(n)]


def test_no_rows_without_a_delay(paper_path):
    """Without a loop delay the exact check alone decides stability (see seaopt.tuning.stability_rows)."""
    problem = load_problem(paper_path)
    assert problem.loop_delay_s == 0.0
    names = [blk.name for blk in TuningNLP(problem, "free").builder.rows]
    assert not any(n.startswith("stable") for n in names)


def test_delay_row_is_the_delay_free_margin(paper_path):
    """With a loop delay, the row is the delay-free loop's lag at its crossover minus omega T."""
    base = load_problem(paper_path)
    problem = dataclasses.replace(base, loop_delay_s=4e-4)
    nlp = TuningNLP(problem, "free")
    free = dataclasses.replace(problem.spec(), delay=0.0)
    verdicts = []
    for design in _designs(60, seed=3):
        (cross, _) = margins(response_function(free, "L", design, problem.loads[0]), MetricGrid().omega())
        if len(cross) != 1:  # the rows see the last crossover; the exact check all of them
            continue
        if not stability(free, design, problem.loads[0]).stable:
            continue
        (row,) = _rows(nlp, problem, design, "stable:delay")
        exact = stability(problem.spec(), design, problem.loads[0]).stable
        assert bool(row[0] >= 0.0) == exact, design
        np.testing.assert_allclose(row[0], cross[0].omega * (cross[0].dm_s - 4e-4), rtol=1e-9, atol=1e-12)
        verdicts.append(exact)
    assert any(verdicts) and not all(verdicts)
