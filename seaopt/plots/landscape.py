"""The objective landscape with every requirement boundary (the report's Fig. 7)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from ..goals.requirements import Requirements
from ..problem import TuningProblem
from ..tuning.guess import GridGuess, Landscape, grid_bounds, landscape
from ._common import load_matplotlib

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..tuning.result import TuneResult

__all__ = ["objective_landscape", "requirement_label"]

#: colours of the requirement boundaries in :func:`objective_landscape` (no red/green: markers)
BOUNDARY_COLOURS = ("tab:blue", "tab:orange", "tab:purple", "tab:brown", "tab:pink", "tab:cyan",
                    "tab:olive", "tab:gray", "black")


def requirement_label(name: str, req: Requirements) -> str:
    """Words for one goal and its level, e.g. ``"delay margin ≥ 1.25 ms"``.

    Parameters
    ----------
    name : str
        A goal key of ``req``, or ``"stable"``.
    req : Requirements
        The goals.

    Examples
    --------
    >>> requirement_label("delay_margin_s", Requirements())
    'delay margin ≥ 1.25 ms'
    >>> requirement_label("effort_max_db", Requirements())
    'effort ||H_ru||_inf (effort_map nominal) ≤ 15 dB'
    """
    if name == "stable":
        return "closed-loop stability"
    goal = req.get(name)
    op = "≥" if goal.sense == "min" else "≤"
    words = goal.label + "".join(f" ({k} {v})" for k, v in goal.options().items())
    if goal.unit == "s" and abs(goal.level) < 1.0:
        return f"{words} {op} {goal.level * 1e3:g} ms"
    return f"{words} {op} {goal.level:g} {goal.unit}"


def _finite_field(z: np.ndarray) -> np.ndarray:
    """``z`` with nan/-inf as the most negative and +inf as the most positive finite value (>= 1)."""
    fin = z[np.isfinite(z)]
    lo = min(-1.0, float(fin.min())) if fin.size else -1.0
    hi = max(1.0, float(fin.max())) if fin.size else 1.0
    return np.nan_to_num(np.asarray(z, dtype=float), nan=lo, posinf=hi, neginf=lo)


def _slack_fields(land: Landscape) -> dict[str, np.ndarray]:
    """Finite slack per requirement; stability as +-1 so that its boundary is a 0-crossing."""
    out = {k: _finite_field(v) for k, v in land.slack.items() if k != "stable"}
    if "stable" in land.slack:
        out["stable"] = np.where(land.slack["stable"] >= 0.0, 1.0, -1.0)
    return out


def _draw_objective(fig: Figure, ax: Axes, land: Landscape) -> None:
    """Filled contours of the objective on a log colour scale (inf masked)."""
    mpl = load_matplotlib()
    obj = np.ma.masked_invalid(np.where(np.isfinite(land.objective), land.objective, np.nan))
    if obj.count() == 0:
        ax.text(0.5, 0.5, "objective undefined on the whole grid", transform=ax.transAxes,
                ha="center", va="center")
        return
    lo, hi = float(obj.min()), float(obj.max())
    if not hi > lo:
        lo, hi = lo / 1.1, hi * 1.1
    levels = np.geomspace(lo, hi, 17)
    cs = ax.contourf(land.Kp, land.wc, obj, levels=levels, cmap="viridis",
                     norm=mpl.colors.LogNorm(vmin=lo, vmax=hi))
    cbar = fig.colorbar(cs, ax=ax, pad=0.02)
    cbar.set_label("objective  $w/\\omega_b + (1 - w)/\\omega_{0\\,\\mathrm{dB}}$  [s/rad]")
    cbar.ax.yaxis.set_major_locator(mpl.ticker.LogLocator(subs=(1.0, 2.0, 5.0)))
    cbar.ax.yaxis.set_minor_locator(mpl.ticker.NullLocator())
    cbar.ax.yaxis.set_major_formatter(mpl.ticker.FormatStrFormatter("%g"))


def _draw_boundaries(ax: Axes, land: Landscape, req: Requirements) -> list[Any]:
    """Slack = 0 contour of every requirement, the infeasible region greyed; legend handles."""
    mpl = load_matplotlib()
    halo = [mpl.patheffects.withStroke(linewidth=4.0, foreground="white")]
    fields = _slack_fields(land)
    handles: list[Any] = []
    for (name, z), colour in zip(fields.items(), BOUNDARY_COLOURS, strict=False):
        label = requirement_label(name, req)
        crosses = bool((z < 0).any() and (z > 0).any())
        if crosses:
            cs = ax.contour(land.Kp, land.wc, z, levels=[0.0], colors=[colour], linewidths=2.0)
            cs.set_path_effects(halo)
        else:
            label += " (holds on the whole grid)" if (z >= 0).all() else " (violated on the whole grid)"
        handles.append(mpl.lines.Line2D([], [], color=colour, lw=2.0 if crosses else 0.0,
                                        marker=None if crosses else "$-$", label=label))
    margin = np.min(np.stack(list(fields.values())), axis=0)
    if (margin < 0).any():
        ax.contourf(land.Kp, land.wc, margin, levels=[float(margin.min()) - 1.0, 0.0],
                    colors=["white"], alpha=0.6)
    handles.append(mpl.patches.Patch(facecolor="0.85", edgecolor="0.5", label="infeasible (greyed out)"))
    return handles


def _draw_points(ax: Axes, result: TuneResult | None, guess: GridGuess | None) -> list[Any]:
    """Grid-guess points, initial guess (green x) and optimum (red star); legend handles."""
    handles: list[Any] = []
    if guess is not None:
        for ok, face, edge, label in ((True, "white", "black", "grid point, feasible"),
                                      (False, "0.4", "0.4", "grid point, infeasible")):
            pts = [(p.Kp, p.wc) for p in guess.points if p.feasible is ok]
            if pts:
                x, y = zip(*pts, strict=True)
                handles += ax.plot(x, y, ls="none", marker="o", ms=3.5, mew=0.6, mfc=face, mec=edge,
                                   label=label)
    if result is not None:
        g, d = result.initial_guess, result.design
        handles += ax.plot([g.Kp], [g.wc], ls="none", marker="x", ms=11, mew=3, color="limegreen",
                           label=f"initial guess (K_p = {g.Kp:.3g}, ω_c = {g.wc:.4g} rad/s)")
        handles += ax.plot([d.Kp], [d.wc], ls="none", marker="*", ms=17, mfc="red", mec="black",
                           mew=0.8, label=f"optimum (K_p = {d.Kp:.3g}, ω_c = {d.wc:.4g} rad/s)")
    return handles


def _landscape_title(problem: TuningProblem) -> str:
    inertias = sorted(ld.I_l for ld in problem.loads)
    design = problem.objective.design_load.I_l
    if inertias == [design]:
        return f"{problem.name}: objective and requirements at $I_l$ = {design:g} kg m²"
    where = (f"$I_l$ = {inertias[0]:g} kg m²" if len(inertias) == 1 else
             f"the worst of {len(inertias)} loads, $I_l$ = {inertias[0]:g} … {inertias[-1]:g} kg m²")
    return f"{problem.name}: objective at $I_l$ = {design:g} kg m², requirements at {where}"


def objective_landscape(
    problem: TuningProblem,
    kd_of: Callable[[np.ndarray], np.ndarray],
    *,
    result: TuneResult | None = None,
    guess: GridGuess | None = None,
    shape: tuple[int, int] = (60, 60),
) -> Figure:
    """Objective and requirement boundaries over ``(K_p, w_c)`` (the report's Fig. 7).

    The objective (report eq. 14, at the problem's design load) is drawn as
    filled contours on a log colour scale (white where a crossing is missing);
    each requirement's boundary (its worst slack over the loads = 0) is a
    coloured line; the region violating any requirement is greyed out.

    Parameters
    ----------
    problem : TuningProblem
        Bounds, loads, requirements and objective.
    kd_of : callable
        ``K_d`` [s] for an array of ``K_p`` [-]: the damping rule used, e.g.
        ``seaopt.tuning.solve.Tuner().fit(problem)``.
    result : TuneResult, optional
        Marks its initial guess (green cross) and design (red star).
    guess : GridGuess, optional
        Marks the points of the gridded search (filled: infeasible).
    shape : (int, int)
        Landscape grid points in ``K_p`` and ``w_c`` (bounds included).

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    SeaoptError
        If matplotlib is not installed.

    Examples
    --------
    >>> import dataclasses
    >>> from seaopt.loop.model import TABLE1
    >>> from seaopt.problem import problem_from_dict
    >>> from seaopt.tuning.solve import Tuner
    >>> p = problem_from_dict({"plant": dataclasses.asdict(TABLE1), "loads": {"I_l": [0.04]}})
    >>> fig = objective_landscape(p, Tuner().fit(p), shape=(8, 8))
    >>> fig.axes[0].get_xlabel()
    'proportional gain $K_p$ [-]'
    """
    mpl = load_matplotlib()
    land = landscape(problem, kd_of, *grid_bounds(problem, shape))
    fig = mpl.figure.Figure(figsize=(8.0, 7.0), layout="constrained")
    ax = fig.add_subplot()
    _draw_objective(fig, ax, land)
    handles = _draw_boundaries(ax, land, problem.requirements)
    handles += _draw_points(ax, result, guess)
    b = problem.bounds
    ax.set_xlim(land.Kp.min(), land.Kp.max())
    ax.set_ylim(land.wc.min(), b.wc[1])
    ax.set_xlabel("proportional gain $K_p$ [-]")
    ax.set_ylabel("DOB cut-off frequency $\\omega_c$ [rad/s]")
    ax.set_title(_landscape_title(problem), fontsize="medium")
    fig.legend(handles=handles, loc="outside lower center", ncols=2, fontsize="small", frameon=False)
    return fig

