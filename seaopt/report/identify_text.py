"""Plain text and JSON of an identification (``seaopt identify``)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from ..identify.fit import Identification
from ..json_form import json_ready
from .text import format_table

__all__ = ["identification_text", "identification_dict"]


def _row(e: Any) -> list[Any]:
    if e.fixed:
        return [e.name, e.value, "-", "-", "fixed"]
    if math.isnan(e.value):
        return [e.name, "-", "-", "-", "NOT DETERMINED"]
    rel = 100.0 * e.std_error / abs(e.value) if e.value else math.inf
    return [e.name, e.value, e.std_error, f"{rel:.3g} %", "fitted"]


def identification_text(fits: Mapping[str, Identification], chosen: str | None) -> str:
    """Each fit's parameters with standard errors, misfit, unseen directions; which one was written."""
    parts = []
    for label, f in fits.items():
        rows = [_row(e) for e in f.estimates]
        table = format_table(["parameter", "value", "std error", "relative", ""], rows)
        lines = [f"{label} model: {f.status.upper()} - {f.message}", table,
                 f"misfit {f.misfit_db:.4g} dB and {f.misfit_deg:.4g} deg RMS over every point; whitened RMS "
                 f"{f.scale:.3g} (scales the standard errors); {f.converged} of {f.starts} starts converged"]
        for v in f.unseen:
            terms = " ".join(f"{c:+.3f} log {n}" for n, c in v.items())
            lines.append(f"  unseen direction: {terms}")
        parts.append("\n".join(lines))
    if chosen is not None:
        parts.append(f"written: the {chosen} model's plant (the better fit)" if len(fits) > 1
                     else f"written: the {chosen} model's plant")
    else:
        parts.append("no problem file written: no fit determined every parameter")
    return "\n\n".join(parts)


def identification_dict(fits: Mapping[str, Identification], chosen: str | None) -> dict[str, Any]:
    """JSON-ready: per fit its status, estimates, misfits, unseen directions and residuals per point."""
    out: dict[str, Any] = {"chosen": chosen, "fits": {}}
    for label, f in fits.items():
        out["fits"][label] = {
            "status": f.status, "message": f.message, "model": f.model,
            "estimates": [{"name": e.name, "value": e.value, "std_error": e.std_error, "fixed": e.fixed}
                          for e in f.estimates],
            "I_g": f.I_g, "misfit_db": f.misfit_db, "misfit_deg": f.misfit_deg, "scale": f.scale,
            "unseen": [dict(v) for v in f.unseen], "starts": f.starts, "converged": f.converged,
            "residuals": [{"log_magnitude": [float(x) for x in r.real],
                           "phase_rad": [float(x) for x in r.imag]} for r in f.residuals],
        }
    return json_ready(out)
