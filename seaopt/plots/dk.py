"""Figures of the D-K (mu-synthesis) study: mu per iteration, controller Bode, control signal."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..robust.dk_study import DKStudy
from ._common import DESIGN_STYLES, load_matplotlib, magnitude_db

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["dk_figures", "mu_iterations", "controller_bode", "control_signal"]

_DESIGNS = ("mu", "seaopt", "previous", "PD only")


def _figure(rows: int) -> tuple[Figure, Any]:
    fig = load_matplotlib().figure.Figure(figsize=(7.0, 2.6 * rows), layout="constrained")
    return fig, fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]


def mu_iterations(study: DKStudy) -> Figure:
    """Upper (solid) and lower (dotted) mu bound over frequency, one colour per D-K iteration."""
    fig, (ax,) = _figure(1)
    colours = load_matplotlib().cm.viridis(np.linspace(0.0, 0.9, len(study.dk.mu)))
    for it, bound, c in zip(study.dk.iterations, study.dk.mu, colours, strict=True):
        ax.semilogx(study.dk.omega, bound.upper, color=c, label=f"it {it.iteration}: peak {it.mu_peak:.3f}")
        ax.semilogx(study.dk.omega, bound.lower, ":", color=c)
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set(xlabel="omega [rad/s]", ylabel="mu [-]", title="D-K iteration: mu of the unscaled closed loop")
    ax.legend(fontsize="small")
    return fig


def controller_bode(study: DKStudy) -> Figure:
    """Magnitude and phase of ``u / y_m``, and ``|u / r|``, of the mu controller and the PD + DOB designs."""
    fig, axes = _figure(3)
    w = study.omega
    for k, name in enumerate(n for n in _DESIGNS if f"K:{n}" in study.responses):
        kr, ky = study.responses[f"K:{name}"]
        style = DESIGN_STYLES[k % len(DESIGN_STYLES)]
        axes[0].semilogx(w, magnitude_db(ky), style, label=name)
        axes[1].semilogx(w, np.degrees(np.unwrap(np.angle(ky))), style, label=name)
        axes[2].semilogx(w, magnitude_db(kr), style, label=name)
    for ax in axes:
        ax.axvline(study.nyquist_rad_s, color="r", lw=0.8)
    axes[0].set(ylabel="|u/y_m| [dB]", title="controllers (red: Nyquist frequency pi/Ts)")
    axes[1].set(ylabel="phase u/y_m [deg]")
    axes[2].set(ylabel="|u/r| (controller) [dB]", xlabel="omega [rad/s]")
    axes[0].legend(fontsize="small")
    return fig


def control_signal(study: DKStudy) -> Figure:
    """Effort ``|u / r|`` of the closed loops (nominal; the mu design also on the smallest load)."""
    fig, (ax,) = _figure(1)
    w = study.omega
    for k, name in enumerate(n for n in _DESIGNS if f"u/r:{n}" in study.responses):
        ax.semilogx(w, magnitude_db(study.responses[f"u/r:{name}"]), DESIGN_STYLES[k % len(DESIGN_STYLES)],
                    label=name)
    ax.semilogx(w, magnitude_db(study.responses["u/r:mu:smallest load"]), color="0.5",
                label="mu, smallest load")
    ax.axvline(study.nyquist_rad_s, color="r", lw=0.8)
    ax.set(xlabel="omega [rad/s]", ylabel="|u/r| [dB]", title="control signal per reference (red: pi/Ts)")
    ax.legend(fontsize="small")
    return fig


def dk_figures(study: DKStudy) -> dict[str, Figure]:
    """Every figure of the study, by name (``mu_iterations``, ``controller_bode``, ``control_signal``)."""
    return {"mu_iterations": mu_iterations(study), "controller_bode": controller_bode(study),
            "control_signal": control_signal(study)}
