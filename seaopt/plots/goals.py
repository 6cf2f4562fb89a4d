"""Each active goal against its bound, shaded where violated (systune's ``viewGoal``)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..goals.view import GoalView
from ._common import load_matplotlib

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["goal_figure", "goal_figures"]

_VIOLATED: dict[str, Any] = {"color": "tab:red", "alpha": 0.25, "lw": 0}


def goal_figure(view: GoalView) -> Figure:
    """One goal view as a figure: curves, the bound dashed, violations shaded red."""
    mpl = load_matplotlib()
    fig = mpl.figure.Figure(figsize=(7.0, 4.2), layout="constrained")
    ax = fig.add_subplot()
    cmap = mpl.colormaps["viridis"]
    colours = [cmap(x) for x in np.linspace(0.0, 0.85, max(len(view.curves), 1))]
    if view.kind == "nyquist":
        _nyquist(ax, view, colours)
    else:
        _over_axis(ax, view, colours)
    ax.set_title(view.title)
    ax.set_xlabel(view.xlabel)
    ax.set_ylabel(view.ylabel)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small", loc="best")
    return fig


def goal_figures(views: Sequence[GoalView]) -> list[tuple[str, Figure]]:
    """``(file stem, figure)`` of every view."""
    return [(v.name, goal_figure(v)) for v in views]


def _over_axis(ax: Axes, view: GoalView, colours: Sequence[object]) -> None:
    for curve, colour in zip(view.curves, colours, strict=True):
        ax.plot(curve.x, curve.y, color=colour, label=curve.label)
    if view.limit is not None:
        lim = view.limit
        ax.plot(lim.x, lim.y, "k--", lw=1.2, label=lim.label)
        for curve in view.curves:
            bound = np.interp(curve.x, lim.x, lim.y)
            bad = curve.y > bound if view.sense == "max" else curve.y < bound
            if bad.any():
                ax.fill_between(curve.x, curve.y, bound, where=bad, **_VIOLATED)
        if any((c.y > np.interp(c.x, lim.x, lim.y)).any() if view.sense == "max"
               else (c.y < np.interp(c.x, lim.x, lim.y)).any() for c in view.curves):
            ax.plot([], [], color="tab:red", alpha=0.4, lw=6, label="violated")
    if view.kind == "frequency":
        ax.set_xscale("log")
    finite = np.concatenate([c.y[np.isfinite(c.y)] for c in view.curves] + [np.zeros(0)])
    if finite.size and view.limit is not None:
        lo = min(float(np.percentile(finite, 1)), float(np.min(view.limit.y)))
        hi = max(float(np.percentile(finite, 99.5)), float(np.max(view.limit.y)))
        pad = 0.08 * (hi - lo) + 1e-9
        ax.set_ylim(lo - pad, hi + pad)


def _nyquist(ax: Axes, view: GoalView, colours: Sequence[object]) -> None:
    mpl = load_matplotlib()
    for curve, colour in zip(view.curves, colours, strict=True):
        ax.plot(curve.x, curve.y, color=colour, label=curve.label)
        ax.plot(curve.x, -curve.y, color=colour, lw=0.8, alpha=0.5)
    if view.disk is not None:
        (cx, cy), r = view.disk.centre, view.disk.radius
        ax.add_patch(mpl.patches.Circle((cx, cy), r, **_VIOLATED, label=view.disk.label))
        ax.plot([-1.0], [0.0], "k+", ms=10)
        span = max(2.5, 1.3 * (abs(cx) + r))
        ax.set_xlim(-span, 0.6 * span)
        ax.set_ylim(-0.8 * span, 0.8 * span)
    ax.set_aspect("equal", adjustable="box")
