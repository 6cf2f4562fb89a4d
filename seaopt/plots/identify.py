"""Measured frequency responses against the fitted model (``seaopt identify``'s ``bode.png``)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from ..identify.fit import Identification
from ..loop.frf_data import FRFData
from ._common import load_matplotlib, magnitude_db

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["identification_bode"]

_STYLES = {"lumped": "-", "three_body": "--"}


def _label(d: FRFData) -> str:
    where = "load locked" if d.I_l is None else f"I_l = {d.I_l:g} kg m^2"
    return f"{d.name.rsplit('/', 1)[-1]} ({where})"


def identification_bode(data: Sequence[FRFData], fits: Mapping[str, Identification]) -> Figure:
    """Data (points) and each fit (lines) in magnitude and phase, and each fit's residual per point.

    Parameters
    ----------
    data : sequence of FRFData
        The measurements, in the order the fits saw them.
    fits : mapping of str to Identification
        Label -> fit (e.g. ``{"lumped": ..., "three_body": ...}``); its residuals give its response.

    Returns
    -------
    matplotlib.figure.Figure
        Magnitude [dB], phase [deg] and the residuals (magnitude [dB], phase [deg]) over log frequency.
    """
    mpl = load_matplotlib()
    fig = mpl.figure.Figure(figsize=(8.5, 9.0), layout="constrained")
    ax_m, ax_p, ax_rm, ax_rp = fig.subplots(4, 1, sharex=True, height_ratios=(3, 2, 1.3, 1.3))
    colours = mpl.colormaps["tab10"].colors
    for k, d in enumerate(data):
        c = colours[k % len(colours)]
        ax_m.plot(d.omega, magnitude_db(d.response), ".", ms=3, color=c, label=_label(d))
        ax_p.plot(d.omega, np.degrees(np.unwrap(np.angle(d.response))), ".", ms=3, color=c)
        for label, fit in fits.items():
            if len(fit.residuals) != len(data):
                continue
            res = fit.residuals[k]
            model = d.response / np.exp(res)
            style = _STYLES.get(fit.model, "-")
            legend = f"{label} fit ({fit.misfit_db:.2g} dB, {fit.misfit_deg:.2g} deg RMS)"
            ax_m.plot(d.omega, magnitude_db(model), style, lw=1.2, color=c, label=legend if k == 0 else None)
            ax_p.plot(d.omega, np.degrees(np.unwrap(np.angle(model))), style, lw=1.2, color=c)
            ax_rm.plot(d.omega, 20.0 / np.log(10.0) * res.real, style, lw=0.9, color=c)
            ax_rp.plot(d.omega, np.degrees(res.imag), style, lw=0.9, color=c)
    ax_m.set_xscale("log")
    ax_m.set_ylabel("|P| [dB]")
    ax_p.set_ylabel("phase [deg]")
    ax_rm.set_ylabel("residual [dB]")
    ax_rp.set_ylabel("residual [deg]")
    ax_rp.set_xlabel("frequency [rad/s]")
    for ax in (ax_rm, ax_rp):
        ax.axhline(0.0, color="black", lw=0.6)
    for ax in (ax_m, ax_p, ax_rm, ax_rp):
        ax.grid(True, which="both", alpha=0.3)
    ax_m.legend(loc="lower left", fontsize="small", frameon=False)
    ax_m.set_title("measured frequency responses and the fitted models (lumped solid, three-body dashed)",
                   fontsize="medium")
    return fig
