"""Plain-text tables of a robust tune over a parameter box.

:func:`robust_text` shows the rounds of :func:`seaopt.robust.robust_tune.robust_tune`, the worst
point of the box found for every hard goal, and the Monte-Carlo validation.
"""

from __future__ import annotations

from typing import Any

from ..json_form import json_ready
from ..robust.robust_tune import RobustResult
from ..robust.worst_case import MonteCarlo, WorstCase
from .text import format_table

__all__ = ["robust_text", "robust_dict"]


def _worst_table(wc: WorstCase) -> str:
    rows = [[g.goal, g.value, g.normalised, "yes" if g.normalised <= 1.0 else "NO", g.variant.label]
            for g in wc.goals]
    return format_table(["goal", "worst value", "normalised", "holds", "worst point of the box"], rows)


def _monte_carlo_text(mc: MonteCarlo) -> str:
    worst = "; ".join(f"{c.variant.label} ({c.worst_normalised():.4g})" for c in mc.worst[:3])
    return (f"Monte-Carlo validation: {mc.met} of {mc.samples} samples of the box meet every hard goal "
            f"({100.0 * mc.fraction:.1f} %); worst normalised value {float(mc.normalised.max()):.4g} at "
            f"{worst}")


def robust_text(rr: RobustResult) -> str:
    """The rounds, the worst point found per goal and the Monte-Carlo line."""
    rows = []
    for k, r in enumerate(rr.rounds, 1):
        d = r.result.design
        violated = ", ".join(g.goal for g in r.worst.violated) if r.worst else "-"
        rows.append([k, r.plants, r.result.status, r.result.objective, d.Kp, d.Kd, d.wc, r.seconds,
                     violated or "none", len(r.added)])
    parts = [f"robust tune over the box: {rr.status.upper()} - {rr.message}",
             format_table(["round", "plants", "status", "objective", "K_p", "K_d s", "w_c rad/s", "time s",
                           "violated in the box", "added"], rows)]
    if rr.worst is not None:
        parts.append(f"worst point of the box per hard goal ({rr.worst.method}):\n" + _worst_table(rr.worst))
    if rr.monte_carlo is not None:
        parts.append(_monte_carlo_text(rr.monte_carlo))
    return "\n\n".join(parts)


def robust_dict(rr: RobustResult) -> dict[str, Any]:
    """JSON-ready summary: status, rounds, worst point per goal, Monte-Carlo counts."""
    worst = rr.worst
    mc = rr.monte_carlo
    return json_ready({
        "status": rr.status,
        "message": rr.message,
        "seconds": rr.seconds,
        "rounds": [{"plants": r.plants, "status": r.result.status, "objective": r.result.objective,
                    "design": r.result.design.as_dict(), "seconds": r.seconds,
                    "added": [v.label for v in r.added]} for r in rr.rounds],
        "worst_case": None if worst is None else {
            "method": worst.method, "evaluations": worst.evaluations,
            "goals": [{"goal": g.goal, "value": g.value, "normalised": g.normalised,
                       "point": g.variant.label} for g in worst.goals]},
        "monte_carlo": None if mc is None else {
            "samples": mc.samples, "met": mc.met, "fraction": mc.fraction,
            "worst_normalised": float(mc.normalised.max()),
            "worst": [{"point": c.variant.label, "normalised": c.worst_normalised()} for c in mc.worst]},
    })
