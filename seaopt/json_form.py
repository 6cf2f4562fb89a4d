"""JSON-ready forms of seaopt's results: no inf or nan (JSON has neither), plain dicts and lists.

Infinities become the strings ``"inf"``/``"-inf"``, nan becomes ``null``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .check import CrossCheck
    from .loop.metrics import ScenarioMetrics

__all__ = ["json_number", "json_ready", "check_dict", "scenario_dict"]


def check_dict(c: CrossCheck) -> dict[str, Any]:
    """JSON-ready summary of a cross-check: verdict, worst ratio and the disagreements."""
    return {
        "agrees": c.agrees,
        "max_discrepancy": json_number(c.max_discrepancy),
        "comparisons": len(c.comparisons),
        "disagreements": [
            {"metric": d.metric, "I_l": d.I_l, "seaopt": json_number(d.seaopt),
             "control": json_number(d.control), "tolerance": d.tolerance}
            for d in c.disagreements
        ],
    }


def scenario_dict(m: ScenarioMetrics) -> dict[str, Any]:
    """JSON-ready dictionary of one scenario's metrics."""
    return {
        "I_l": m.I_l,
        "d_l": m.d_l,
        "stable": m.stable,
        "origin_mode": m.stability.origin_mode,
        "spectral_abscissa": json_number(m.stability.spectral_abscissa),
        "dc_gain": json_number(m.dc_gain),
        "bandwidth": json_number(m.bandwidth),
        "w0db": json_number(m.w0db),
        "phase_margin_deg": json_number(m.phase_margin_deg),
        "delay_margin_s": json_number(m.delay_margin_s),
        "gain_margin_db": json_number(m.gain_margin_db),
        "effort_nominal_db": json_number(m.effort_nominal_db),
        "effort_loaded_db": json_number(m.effort_loaded_db),
        "peak_ry_db": json_number(m.peak_ry_db),
        "peak_dy_db": json_number(m.peak_dy_db),
        "peak_ny_db": json_number(m.peak_ny_db),
        "objective": json_number(m.objective),
        "gain_crossovers": [
            {"omega": c.omega, "phase_margin_deg": c.pm_deg, "delay_margin_s": c.dm_s} for c in m.crossovers
        ],
    }


def json_number(x: float) -> float | str | None:
    """JSON has no inf/nan: infinities become the strings "inf"/"-inf", nan becomes null."""
    if math.isnan(x):
        return None
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return float(x)


def json_ready(obj: Any) -> Any:
    """``obj`` (nested dicts, lists, tuples) with every float through :func:`json_number`."""
    if isinstance(obj, dict):
        return {k: json_ready(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_ready(v) for v in obj]
    return json_number(obj) if isinstance(obj, float) else obj
