"""mu figures: bounds over frequency for several designs, and the uncertainty cover (issue 7)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ..loop.model import Actuator
from ..robust.interconnection import RobustSetup
from ..robust.uncertainty import relative_error
from ._common import DESIGN_STYLES, load_matplotlib

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..robust.mu_analysis import DesignMu
    from ..robust.mu_study import MuStudy

__all__ = ["mu_curves", "uncertainty_cover", "mu_figures"]


def mu_curves(views: Sequence[DesignMu], *, multiplicative: bool = False) -> Figure:
    """RS and RP mu (upper solid, lower dotted) and the scenario view over frequency.

    Parameters
    ----------
    views : sequence of DesignMu
        One per design (:func:`seaopt.robust.mu_analysis.analyse_design`), each its own colour.
    multiplicative : bool
        Also draw the RS and RP mu of the multiplicative cover (dash-dotted, right panel).

    Returns
    -------
    matplotlib.figure.Figure
        Left axes: RS mu; middle: RP upper, lower and the worst sampled-load weighted
        deviation (dashed); right (if ``multiplicative``): the multiplicative cover's mu.
    """
    mpl = load_matplotlib()
    n = 3 if multiplicative else 2
    fig = mpl.figure.Figure(figsize=(5.0 * n, 4.5), layout="constrained")
    axes = fig.subplots(1, n, sharex=True)
    colours = mpl.colormaps["tab10"](np.arange(len(views)) % 10)
    for v, c in zip(views, colours, strict=True):
        axes[0].loglog(v.omega, v.rs, color=c, ls=DESIGN_STYLES[0], label=v.name)
        axes[1].loglog(v.omega, v.rp_upper, color=c, ls="-", label=f"{v.name}: upper")
        axes[1].loglog(v.omega, v.rp_lower, color=c, ls=":", lw=2.5)
        axes[1].loglog(v.omega, np.max(v.scenario_perf, axis=0), color=c, ls="--", lw=1.0)
        if multiplicative:
            axes[2].loglog(v.omega, v.rs_mult, color=c, ls="-.", label=f"{v.name}: RS")
            axes[2].loglog(v.omega, v.rp_mult, color=c, ls="-", lw=1.0)
    titles = ["robust stability mu (complex LFT in 1/I_l)",
              "robust performance mu: upper —, lower ⋯, sampled loads --",
              "multiplicative cover: RS -·, RP —"]
    for ax, title in zip(axes, titles, strict=False):
        ax.axhline(1.0, color="k", lw=0.8)
        ax.set_ylim(bottom=1e-3)  # below, every curve only rolls off with the plant
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("frequency ω [rad/s]")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("μ [-]")
    axes[0].legend(fontsize=8)
    return fig


def uncertainty_cover(setup: RobustSetup, act: Actuator, omega: np.ndarray | None = None,
                      n_loads: int = 9) -> Figure:
    """``|P(I_l)/P_n - 1|`` of sampled loads against the fitted multiplicative weight ``|W|``.

    Returns
    -------
    matplotlib.figure.Figure
        One axes: ``n_loads`` thin coloured lines (log ``I_l``), ``|W|`` thick black.
    """
    mpl = load_matplotlib()
    w = np.geomspace(1e-2, 1e5, 1500) if omega is None else np.asarray(omega, dtype=float)
    loads = setup.range.inertias(n_loads)
    delta = np.abs(relative_error(act, loads, w, setup.range.d_l))
    fig = mpl.figure.Figure(figsize=(7.0, 4.5), layout="constrained")
    ax = fig.add_subplot()
    cmap = mpl.colormaps["viridis"](np.linspace(0.0, 0.9, n_loads))
    for d, c, i in zip(delta, cmap, loads, strict=True):
        ax.loglog(w, d, color=c, lw=1.0, label=f"$I_l$ = {i:.3g}")
    ax.loglog(w, np.abs(setup.weight.response(w)), color="k", lw=2.5,
              label=f"|W| (coverage {setup.weight.coverage_ridge:.3f} on the ridge)")
    ax.set_xlabel("frequency ω [rad/s]")
    ax.set_ylabel("|P(I_l)/P_n − 1| [-]")
    ax.set_title("load range as a multiplicative perturbation of P_n", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    return fig


def mu_figures(study: MuStudy) -> dict[str, Figure]:
    """Every figure of a :class:`~seaopt.robust.mu_study.MuStudy`: ``{"mu": ..., "cover": ...}``."""
    return {"mu": mu_curves(study.designs, multiplicative=True),
            "cover": uncertainty_cover(study.setup, study.actuator)}
