"""Plain-text tables for the terminal (the CLI's human output)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from ..check import CrossCheck
from ..evaluate import Evaluation
from ..loop.metrics import ScenarioMetrics
from ..tuning.result import TuneResult

__all__ = ["format_table", "evaluation_text", "plants_text", "check_text", "comparison_text", "tune_text"]


def _fmt(x: float, digits: int = 4) -> str:
    if isinstance(x, bool):
        return "yes" if x else "NO"
    if isinstance(x, str):
        return x
    if math.isnan(x):
        return "-"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    if x != 0.0 and (abs(x) >= 1e5 or abs(x) < 1e-3):
        return f"{x:.{digits - 1}e}"
    return f"{x:.{digits}g}"


def format_table(header: Sequence[str], rows: Sequence[Sequence[object]]) -> str:
    """Right-aligned fixed-width table; floats get 4 significant digits."""
    cells = [[str(h) for h in header]] + [
        [_fmt(c) if isinstance(c, (float, int, bool)) else str(c) for c in row] for row in rows
    ]
    widths = [max(len(r[i]) for r in cells) for i in range(len(header))]
    lines = ["  ".join(c.rjust(w) for c, w in zip(r, widths, strict=True)) for r in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def evaluation_text(ev: Evaluation) -> str:
    """Scenario table and requirement table of an :class:`Evaluation`."""
    d = ev.design
    head = (
        f"problem {ev.problem}: design Kp = {d.Kp:.6g}, Kd = {d.Kd:.6g} s ({ev.kd_source}), "
        f"wc = {d.wc:.6g} rad/s"
    )
    scen = format_table(
        ["I_l kg m^2", "stable", "DC gain", "w_b rad/s", "w_0dB rad/s", "PM deg", "DM ms",
         "GM dB", "effort dB", "objective"],
        [
            [m.I_l, m.stable, m.dc_gain, m.bandwidth, m.w0db, m.phase_margin_deg,
             1e3 * m.delay_margin_s, m.gain_margin_db, m.effort_nominal_db, m.objective]
            for m in ev.scenarios
        ],
    )
    where = ["worst at"] if ev.variants else []
    reqs = format_table(
        ["requirement", "limit", "worst value", "slack", "unit", "normalised", "holds", *where],
        [
            [_label(r), f"{'>=' if r.sense == 'min' else '<='} {_fmt(r.limit)}", r.value, r.slack,
             r.unit, r.normalised, ("soft: " if r.soft else "") + ("yes" if r.holds else "NO"),
             *([_worst_at(ev, r)] if ev.variants else [])]
            for r in ev.requirements
        ],
    )
    hard = "all hard requirements hold" if any(r.soft for r in ev.requirements) else "all requirements hold"
    verdict = hard if ev.feasible else "VIOLATED: " + ", ".join(ev.violated)
    if any(r.soft for r in ev.requirements):
        verdict += (f"; worst normalised soft goal {ev.soft_objective:.6g} (<= 1: every soft goal met; "
                    "tune minimises it)")
    origin = (
        "stable: poles of the minimal loop; 'stable' allows the one marginal mode at s = 0 of a free "
        "load (DOB integrator cancelling the load's zero)."
    )
    obj = f"objective (report eq. 14) at I_l = {ev.design_point.I_l:g}: {ev.objective:.6g} s/rad"
    extra = [*([plants_text(ev)] if ev.variants else []), *([data_text(ev)] if ev.coverage else [])]
    parts = [head, scen, *extra, reqs, f"{obj}\n{verdict}"]
    if ev.check is not None:
        parts.append(check_text(ev.check))
    return "\n\n".join(parts + [origin])


def _worst_row(label: str, sc: tuple[ScenarioMetrics, ...]) -> list[Any]:
    return [label, all(m.stable for m in sc), min(m.phase_margin_deg for m in sc),
            1e3 * min(m.delay_margin_s for m in sc), min((m.gain_margin_db for m in sc), key=abs),
            min(m.bandwidth for m in sc)]


def plants_text(ev: Evaluation) -> str:
    """Worst metrics over the loads on each plant (empty without variants)."""
    if not ev.variants:
        return ""
    rows = [_worst_row("nominal (lumped model)", ev.scenarios)]
    rows += [_worst_row(v.label, v.scenarios) for v in ev.variants]
    return "per plant, worst over the loads:\n" + format_table(
        ["plant", "stable", "PM deg", "DM ms", "GM dB", "w_b rad/s"], rows)


def data_text(ev: Evaluation) -> str:
    """What the measured responses show, per load (empty without a measured plant)."""
    if not ev.coverage:
        return ""
    rows = [[c.I_l, c.name, f"{c.band[0]:.4g} .. {c.band[1]:.4g}",
             f"{c.points_per_decade[0]:.4g} ({c.points_per_decade[1]:.3g} at the widest gap)",
             "; ".join(c.outside) or "-"] for c in ev.coverage]
    return ("measured plant: margins, crossovers, bandwidth, peaks and bounds are the measured responses', "
            "interpolated in log-magnitude and phase by cubic splines through the measured points (beyond "
            "the band: the fitted model rescaled at the band's end); poles, stability, DC values, H_qly "
            "(transparency, passivity) and step-response goals are the fitted model's.\n"
            + format_table(["I_l kg m^2", "data", "band rad/s", "points/decade",
                            "outside the band (fitted model)"], rows))


def check_text(c: CrossCheck) -> str:
    """One line (plus one per disagreement) on the python-control cross-check."""
    if c.agrees:
        return (f"python-control cross-check: all {len(c.comparisons)} metrics agree "
                f"(worst discrepancy {c.max_discrepancy:.2g} of its tolerance)")
    lines = [f"python-control cross-check: {len(c.disagreements)} DISAGREEMENT(S)"]
    lines += [f"  {d.metric} at I_l = {d.I_l:g}: seaopt {d.seaopt:.8g}, python-control {d.control:.8g} "
              f"(tolerance {d.tolerance:.2g})" for d in c.disagreements]
    return "\n".join(lines)


def comparison_text(rows: Sequence[tuple[str, Evaluation]]) -> str:
    """Designs side by side: gains, exact metrics (worst over the scenarios) and objective."""
    header = ["design", "K_p", "K_d s", "w_c rad/s", "w_b rad/s", "w_0dB rad/s", "PM deg", "DM ms",
              "GM dB", "effort dB", "objective", "feasible"]
    body = []
    for label, ev in rows:
        sc = ev.scenarios
        body.append([
            label, ev.design.Kp, ev.design.Kd, ev.design.wc,
            min(m.bandwidth for m in sc), ev.design_point.w0db,
            min(m.phase_margin_deg for m in sc), 1e3 * min(m.delay_margin_s for m in sc),
            min((m.gain_margin_db for m in sc), key=abs), max(m.effort_nominal_db for m in sc),
            ev.objective, ev.feasible,
        ])
    return format_table(header, body)


def _guess_line(result: TuneResult) -> str:
    g = result.initial_guess
    where = f"Kp = {g.Kp:.4g}, Kd = {g.Kd:.4g} s, wc = {g.wc:.4g} rad/s"
    if not result.guess_searched:
        return f"initial guess: the warm start given ({where}); no grid searched"
    return (f"initial guess (grid, {'feasible' if result.guess_feasible else 'NO feasible point'}): "
            f"{where}, objective {g.objective:.4g}")


def tune_text(result: TuneResult, comparison: Sequence[tuple[str, Evaluation]]) -> str:
    """Human summary of a :class:`~seaopt.tuning.solve.TuneResult` with a comparison table."""
    s = result.solver
    lines = [
        f"problem {result.problem}: {result.status.upper()} - {result.message}",
        f"solver {s.name}: {s.return_status} after {s.iterations} iterations; "
        f"build {s.build_s:.3f} s, solve {s.solve_s:.3f} s ({s.solves} solve(s), {s.refinements} "
        "refinement(s) after the exact check)",
        _guess_line(result),
        "sampled vs exact: " + ", ".join(f"{k} {a:.6g} / {b:.6g}" for k, (a, b) in result.sampled.items())
        + f" (max relative error {result.max_sampling_error:.1e})",
        "binding goals (Lagrange multiplier): "
        + (", ".join(f"{b.key} ({b.multiplier:.3g})" for b in result.binding) or "none"),
    ]
    parts = ["\n".join(lines), comparison_text(comparison), evaluation_text(result.evaluation)]
    return "\n\n".join(parts)


def _worst_at(ev: Evaluation, r: Any) -> str:
    """The plant and load of ``r``'s worst value (``per_scenario``: nominal loads, then each variant's)."""
    values = list(r.per_scenario)
    if not values or all(v == values[0] for v in values):
        return "all alike"
    pick = min if r.sense == "min" else max
    i = values.index(pick(values, key=lambda v: -math.inf if math.isnan(v) else v))
    plants = [("nominal", ev.scenarios), *((v.label, v.scenarios) for v in ev.variants)]
    n = len(ev.scenarios)
    label, scenarios = plants[i // n]
    return f"{label}, I_l = {scenarios[i % n].I_l:g}"


def _label(check: Any) -> str:
    return check.label or check.name
