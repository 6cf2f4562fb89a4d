"""Markdown cells and tables of ``report.md``."""

from __future__ import annotations

import math
from typing import Any

__all__ = ["fmt", "md_table"]


def fmt(x: float, digits: int = 4) -> str:
    """A table cell: ``digits`` significant digits, "-" for nan, "yes"/"**no**" for booleans."""
    if isinstance(x, bool):
        return "yes" if x else "**no**"
    if math.isnan(x):
        return "-"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:.{digits}g}"


def md_table(header: list[str], rows: list[list[Any]]) -> str:
    """A markdown table; non-string cells through :func:`fmt`."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(c if isinstance(c, str) else fmt(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)
