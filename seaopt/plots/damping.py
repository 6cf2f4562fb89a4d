"""The damping rule ``K_d(K_p)`` and its polynomial fit (the report's Fig. 5)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..loop.damping import DampingFit, kd_for_damping
from ..loop.model import Actuator
from ._common import load_matplotlib

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["damping_rule"]


def damping_rule(nominal: Actuator, fit: DampingFit, points: int = 201) -> Figure:
    """Exact ``K_d(K_p)`` (root-found) against the report's polynomial fit, with the fit error.

    Parameters
    ----------
    nominal : Actuator
        Nominal actuator (``P_n``).
    fit : DampingFit
        The fit (:func:`seaopt.loop.damping.fit_damping_rule`); its interval sets the ``K_p`` axis.
    points : int
        ``K_p`` samples of the exact curve.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from seaopt.loop.damping import fit_damping_rule
    >>> from seaopt.loop.model import TABLE1, lumped_actuator
    >>> act = lumped_actuator(TABLE1)
    >>> fig = damping_rule(act, fit_damping_rule(act, 0.0, 5.0, degree=4, points=11), points=21)
    >>> fig.axes[0].get_ylabel()
    '$K_d$ [s]'
    """
    mpl = load_matplotlib()
    kp = np.linspace(fit.lo, fit.hi, points)
    exact = np.array([kd_for_damping(nominal, float(k), fit.zeta) for k in kp])
    fitted = np.asarray(fit(kp), dtype=float)
    fig = mpl.figure.Figure(figsize=(7.5, 6.0), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(3, 1.4))
    top.plot(kp, exact, color="black", lw=2.0, label=f"exact (least-damped pair at $\\zeta$ = {fit.zeta:g})")
    top.plot(kp, fitted, color="tab:red", lw=1.4, ls="--", label=f"degree-{fit.degree} polynomial fit")
    top.set_ylabel("$K_d$ [s]")
    top.set_title(f"damping rule of the nominal PD loop (fit error up to {fit.max_error:.2e} s)")
    top.legend(loc="upper left", frameon=False)
    top.grid(True, alpha=0.3)
    bottom.plot(kp, 1e3 * (fitted - exact), color="tab:red", lw=1.2)
    bottom.axhline(0.0, color="black", lw=0.8)
    bottom.set_xlabel("proportional gain $K_p$ [-]")
    bottom.set_ylabel("fit - exact [ms]")
    bottom.grid(True, alpha=0.3)
    return fig
