"""seaopt.timedomain's import graph runs one way: no module imports one that imports it back.

Read from the source text (``ast``), so a cycle hidden behind ``TYPE_CHECKING`` or a function-level
import counts too.
"""

from __future__ import annotations

import ast
from pathlib import Path

import seaopt.timedomain

PACKAGE = Path(seaopt.timedomain.__file__).parent


def _imports() -> dict[str, set[str]]:
    mods = {f.stem for f in PACKAGE.glob("*.py") if f.stem != "__init__"}
    edges: dict[str, set[str]] = {m: set() for m in mods}
    for m in mods:
        for node in ast.walk(ast.parse((PACKAGE / f"{m}.py").read_text())):
            if isinstance(node, ast.ImportFrom) and node.level == 1:
                names = [node.module] if node.module else [a.name for a in node.names]
                edges[m].update(n for n in names if n in mods)
    return edges


def _reachable(edges: dict[str, set[str]], start: str) -> set[str]:
    seen, todo = set(), list(edges[start])
    while todo:
        m = todo.pop()
        if m not in seen:
            seen.add(m)
            todo.extend(edges[m])
    return seen


def test_no_import_cycles():
    edges = _imports()
    cyclic = sorted(m for m in edges if m in _reachable(edges, m))
    assert not cyclic, f"modules on an import cycle: {cyclic}"


def test_signals_do_not_import_the_simulator():
    assert "simulate" not in _reachable(_imports(), "signals")
