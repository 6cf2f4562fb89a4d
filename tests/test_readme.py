"""The README's two commands exist, and CI runs the README's test command."""

from __future__ import annotations

from pathlib import Path

from seaopt import load_problem

ROOT = Path(__file__).resolve().parent.parent
INSTALL_AND_RUN = "pip install -e . && seaopt tune problems/paper.toml"
TEST_COMMAND = 'pip install -e ".[test]" && pytest'


def test_readme_gives_both_commands():
    text = (ROOT / "README.md").read_text()
    assert INSTALL_AND_RUN in text
    assert TEST_COMMAND in text


def test_ci_runs_the_readme_test_command():
    lines = [ln.strip() for ln in (ROOT / ".ci" / "run").read_text().splitlines()]
    assert 'python -m pip install --quiet -e ".[test]"' in lines
    assert lines[-1] == "pytest"  # the README's test command, last, so its status is CI's


def test_readme_table_of_goals_is_the_registry():
    """Regenerate with: python -c "from seaopt.goals.requirements import goal_table; print(goal_table())"."""
    from seaopt.goals.requirements import goal_table

    text = (ROOT / "README.md").read_text()
    start, end = "<!-- goals table: begin -->\n", "\n<!-- goals table: end -->"
    assert text[text.index(start) + len(start):text.index(end)] == goal_table()


def test_docs_links_stay_inside_the_repository():
    for path in [ROOT / "README.md", *(ROOT / "docs").glob("*.md"), *(ROOT / "seaopt").rglob("*.py")]:
        assert "shared/design" not in path.read_text(), path


def test_readme_goal_comparison_is_the_benchmark_result():
    """The README's table of the paper problem under each goal is ``benchmarks/goals.py``'s last output.

    Regenerate with ``python benchmarks/goals.py`` and paste ``benchmarks/results/goals.md`` between
    the markers.
    """
    text = (ROOT / "README.md").read_text()
    start, end = "<!-- goals benchmark: begin -->\n", "<!-- goals benchmark: end -->"
    block = text[text.index(start) + len(start):text.index(end)]
    assert block == (ROOT / "benchmarks" / "results" / "goals.md").read_text()
    problems = sorted(p.name for p in (ROOT / "problems").glob("paper*.toml")
                      if load_problem(p).uncertainty.box is None)  # a box's problem: benchmarks/robust.py
    assert all(f"`problems/{name}`" in block for name in problems)  # every paper problem is in it


def test_readme_quotes_the_robust_benchmark():
    """Regenerate with ``python benchmarks/robust.py`` and paste ``benchmarks/results/robust.md``."""
    text = (ROOT / "README.md").read_text()
    start, end = "<!-- robust benchmark: begin -->\n", "<!-- robust benchmark: end -->"
    block = text[text.index(start) + len(start):text.index(end)]
    assert block == (ROOT / "benchmarks" / "results" / "robust.md").read_text()
