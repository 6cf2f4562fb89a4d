"""The Monte-Carlo validation over a parameter box as histograms, one per hard goal."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..robust.worst_case import MonteCarlo
from ._common import load_matplotlib

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["monte_carlo_histogram"]

#: a goal whose normalised value spreads less than this over the samples gets no panel
FLAT = 1e-9


def monte_carlo_histogram(mc: MonteCarlo, title: str = "") -> Figure:
    """Histograms of each hard goal's normalised value over the samples (<= 1: met).

    Parameters
    ----------
    mc : MonteCarlo
        The validation (:func:`seaopt.robust.worst_case.monte_carlo`).
    title : str
        What was validated (e.g. the problem and design).

    Returns
    -------
    matplotlib.figure.Figure
        One panel per goal that varies over the box (samples beyond 1 in red, the limit dashed);
        goals the plant does not move (e.g. the nominal effort) and stability are named in the title.
    """
    mpl = load_matplotlib()
    panels, flat = [], []
    for goal, values in mc.per_goal.items():
        finite = values[np.isfinite(values)]
        if goal != "stable" and finite.size and float(np.ptp(finite)) > FLAT:
            panels.append((goal, values))
        else:
            flat.append(f"{goal} {_flat_value(values)}")
    cols = max(1, min(3, len(panels)))
    rows = max(1, math.ceil(len(panels) / cols))
    fig = mpl.figure.Figure(figsize=(4.2 * cols, 3.4 * rows + 0.9), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols)).ravel()
    for ax, (goal, values) in zip(axes, panels, strict=False):
        _panel(ax, goal, values)
    for ax in axes[len(panels):]:
        ax.set_axis_off()
    head = (f"Monte-Carlo validation: {mc.met} of {mc.samples} samples meet every hard goal "
            f"({100.0 * mc.fraction:.1f} %)")
    if flat:
        head += "\nsame in every sample: " + ", ".join(flat)
    fig.suptitle(head if not title else f"{title}: {head}", fontsize=10)
    return fig


def _flat_value(values: np.ndarray) -> str:
    finite = values[np.isfinite(values)]
    if finite.size < values.size:
        return f"(inf in {values.size - finite.size} samples)"
    return f"{float(finite.max()):.4g}"


def _panel(ax: Axes, goal: str, values: np.ndarray) -> None:
    finite = values[np.isfinite(values)]
    lo, hi = min(float(finite.min()), 1.0), max(float(finite.max()), 1.0)
    pad = 0.03 * (hi - lo)
    edges = [float(e) for e in np.linspace(lo - pad, hi + pad, 41)]
    met, over = finite[finite <= 1.0], finite[finite > 1.0]
    ax.hist(met, bins=edges, color="tab:green", alpha=0.8, label=f"met ({met.size})")
    ax.hist(over, bins=edges, color="tab:red", alpha=0.8,
            label=f"violated ({over.size + values.size - finite.size})")
    ax.axvline(1.0, color="black", lw=1.0, ls="--")
    ax.set_title(goal, fontsize=10)
    ax.set_xlabel("value / level (<= 1: met)")
    ax.set_ylabel("samples")
    ax.legend(loc="best", frameon=False, fontsize=8)
    ax.grid(True, alpha=0.3)
