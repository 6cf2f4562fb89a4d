"""Each active goal against its bound, shaded where violated (systune's ``viewGoal``).

What is violated is the view's data (:meth:`seaopt.goals.view.GoalView.curve_violations` and
the flags of its :class:`~seaopt.goals.view.Points`); this module only draws it: the bound
dashed, forbidden regions and violated stretches shaded red, violated points red.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..goals.view import GoalView, Points
from ._common import load_matplotlib

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["goal_figure", "goal_figures"]

_RED = "tab:red"
_VIOLATED: dict[str, Any] = {"color": _RED, "alpha": 0.25, "lw": 0}
#: marker of the points of each kind of view: poles are crosses by convention
_MARKERS = {"poles": "x"}
#: the views drawn in a complex plane (legend beside the axes)
_PLANES = ("nyquist", "poles")
#: the marker colour of a legend entry that stands for the points of several loads
_SHARED = "0.35"


def goal_figure(view: GoalView) -> Figure:
    """One goal view as a figure: curves, the bound dashed, violations shaded red."""
    mpl = load_matplotlib()
    fig = mpl.figure.Figure(figsize=(7.0, 4.2), layout="constrained")
    ax = fig.add_subplot()
    cmap = mpl.colormaps["viridis"]
    per_load = max(len(view.curves), len(view.points), 1)
    colours = [cmap(x) for x in np.linspace(0.0, 0.85, per_load)]
    if view.kind == "nyquist":
        _nyquist(ax, view, colours)
    elif view.kind == "poles":
        _pole_map(ax, view)
    else:
        _over_axis(ax, view, colours)
    _points(ax, view, colours)
    if view.violated():  # one legend entry for every red mark
        ax.plot([], [], color=_RED, alpha=0.4, lw=6, label="violated")
    ax.set_title(view.title, fontsize="medium")
    ax.set_xlabel(view.xlabel)
    ax.set_ylabel(view.ylabel)
    ax.grid(True, which="both", alpha=0.3)
    if view.kind in _PLANES:  # inside, the legend would hide curves, poles or regions
        ax.legend(fontsize="small", loc="center left", bbox_to_anchor=(1.02, 0.5))
    else:
        ax.legend(fontsize="small", loc="best")
    return fig


def goal_figures(views: Sequence[GoalView]) -> list[tuple[str, Figure]]:
    """``(file stem, figure)`` of every view."""
    return [(v.name, goal_figure(v)) for v in views]


def _over_axis(ax: Axes, view: GoalView, colours: Sequence[object]) -> None:
    if view.measured_band is not None and view.kind == "frequency":
        ax.axvspan(*view.measured_band, color="0.92", zorder=0, label="measured band (else the fitted model)")
    for curve, colour in zip(view.curves, colours[: len(view.curves)], strict=True):
        ax.plot(curve.x, curve.y, color=colour, label=curve.label)
    if view.limit is not None:
        lim = view.limit
        ax.plot(lim.x, lim.y, "k--", lw=1.2, label=lim.label)
        for curve, bad in zip(view.curves, view.curve_violations(), strict=True):
            if bad.any():
                bound = np.interp(curve.x, lim.x, lim.y)
                ax.fill_between(curve.x, curve.y, bound, where=bad, **_VIOLATED)
    if view.kind == "frequency":
        ax.set_xscale("log")
    finite = _finite([c.y for c in view.curves])
    if finite.size and view.limit is not None:
        # the curves' bulk, the bound and every marked point (a point is never cut off)
        marked = _finite([p.y for p in view.points])
        keep = np.concatenate([np.percentile(finite, [1.0, 99.5]), _finite([view.limit.y]), marked])
        lo, hi = float(np.min(keep)), float(np.max(keep))
        pad = 0.08 * (hi - lo) + 1e-9
        ax.set_ylim(lo - pad, hi + pad)


def _finite(arrays: Sequence[np.ndarray]) -> np.ndarray:
    """The finite values of ``arrays``, flattened into one."""
    return np.concatenate([np.ravel(a)[np.isfinite(np.ravel(a))] for a in arrays] + [np.zeros(0)])


def _nyquist(ax: Axes, view: GoalView, colours: Sequence[object]) -> None:
    mpl = load_matplotlib()
    for curve, colour in zip(view.curves, colours[: len(view.curves)], strict=True):
        ax.plot(curve.x, curve.y, color=colour, label=curve.label)
        ax.plot(curve.x, -curve.y, color=colour, lw=0.8, alpha=0.5)  # negative frequencies
    circle = np.exp(1j * np.linspace(0.0, 2.0 * np.pi, 361))
    ax.plot(circle.real, circle.imag, color="0.5", lw=0.8, ls=":", label="|L| = 1")
    ax.plot([-1.0], [0.0], "k+", ms=10)
    reach = 1.0  # the farthest point of a region from the origin
    if view.disk is not None:
        (cx, cy), r = view.disk.centre, view.disk.radius
        ax.add_patch(mpl.patches.Circle((cx, cy), r, **_VIOLATED, label=view.disk.label))
        reach = max(reach, abs(cx) + r)
    _regions(ax, view)
    for region in view.regions:
        reach = max(reach, float(np.max(np.hypot(region.x, region.y))))
    # the marked points near the bound are shown too (a crossover just off a gain-margin segment);
    # one far out (|L| = 70 at a low-frequency phase crossover) would shrink the bound to a dot
    near = _finite([np.hypot(p.x, p.y) for p in view.points])
    span = max(2.5, 1.3 * reach, 1.15 * float(np.max(near[near <= 10.0 * reach], initial=0.0)))
    ax.set_xlim(-span, 0.6 * span)
    ax.set_ylim(-0.8 * span, 0.8 * span)
    ax.set_aspect("equal", adjustable="box")


def _pole_map(ax: Axes, view: GoalView) -> None:
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.axvline(0.0, color="0.5", lw=0.8)
    _regions(ax, view)
    if view.window is not None:
        x_lo, x_hi, y_lo, y_hi = view.window
        ax.set_xlim(x_lo, x_hi)
        ax.set_ylim(y_lo, y_hi)
    # no equal aspect: poles of a stiff loop spread far more along Im s than along Re s, and the
    # regions are in data coordinates, so a cone keeps its meaning at any scale


def _regions(ax: Axes, view: GoalView) -> None:
    mpl = load_matplotlib()
    for region in view.regions:
        if region.closed:
            xy = np.column_stack([region.x, region.y])
            ax.add_patch(mpl.patches.Polygon(xy, closed=True, **_VIOLATED, label=region.label))
        else:  # a segment has no area: a thick translucent stroke
            ax.plot(region.x, region.y, color=_RED, alpha=0.45, lw=7, solid_capstyle="butt",
                    label=region.label)


def _points(ax: Axes, view: GoalView, colours: Sequence[object]) -> None:
    """Each load's points in its colour, the violated ones red; one legend entry per label.

    A label shared by several loads (``"gain crossovers"``) gets a neutral marker in the legend:
    the load's colour is already that of its curve.
    """
    marker = _MARKERS.get(view.kind, "o")
    labels = [p.label for p in view.points]
    for pts, colour in zip(view.points, colours[: len(view.points)], strict=True):
        own = labels.count(pts.label) == 1
        ok = ~np.asarray(pts.violated, dtype=bool)
        ax.plot(pts.x[ok], pts.y[ok], marker, color=colour, ms=7, mew=2, ls="none",
                label=pts.label if own else "_nolegend_")
        _violated_points(ax, pts, marker)
    for label in dict.fromkeys(lb for lb in labels if labels.count(lb) > 1):
        ax.plot([], [], marker, color=_SHARED, ms=7, mew=2, ls="none", label=label)


def _violated_points(ax: Axes, pts: Points, marker: str) -> None:
    bad = np.asarray(pts.violated, dtype=bool)
    if bad.any():
        ax.plot(pts.x[bad], pts.y[bad], marker, color=_RED, ms=9, mew=2.5, ls="none")
