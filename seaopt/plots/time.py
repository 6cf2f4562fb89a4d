"""Time-domain figures of simulated runs (the report's Figs. 14 and 15)."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ValidationError
from ..loop.controller import Design
from ..loop.model import Load
from ..loop.responses import LoopSpec, frequency_response
from ..timedomain.simulate import SimulationResult
from ._common import load_matplotlib, magnitude_db

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["time_window", "frf_overlay"]


def time_window(results: Mapping[str, SimulationResult], t0: float = 10.0, t1: float = 10.5) -> Figure:
    """Reference and measured torque over ``[t0, t1]`` [s], one subplot per controller (Fig. 14).

    Parameters
    ----------
    results : mapping of str to SimulationResult
        Name -> run (e.g. :func:`seaopt.timedomain.experiments.chirp_experiment`), 1 to 8 runs.
    t0, t1 : float
        Window [s], ``t0 < t1``, inside every run.

    Returns
    -------
    matplotlib.figure.Figure
        One axes per run, each with the reference and the measured torque.
    """
    if not 1 <= len(results) <= 8:
        raise ValidationError(f"`results` must hold 1 to 8 runs, got {len(results)}")
    if not t0 < t1:
        raise ValidationError(f"the window needs t0 < t1, got {t0!r}, {t1!r}")
    mpl = load_matplotlib()
    fig = mpl.figure.Figure(figsize=(8.0, 1.9 * len(results) + 0.8), layout="constrained")
    axes = np.atleast_1d(fig.subplots(len(results), 1, sharex=True, squeeze=False)[:, 0])
    for ax, (name, res) in zip(axes, results.items(), strict=True):
        k = (res.t >= t0) & (res.t <= t1)
        if np.count_nonzero(k) < 2:
            raise ValidationError(f"run {name!r} has fewer than 2 samples in [{t0}, {t1}] s")
        ax.plot(res.t[k], res.r[k], color="black", lw=1.0, ls="--", label="reference $r$")
        ax.plot(res.t[k], res.y_m[k], color="tab:blue", lw=1.2, label="torque $\\tau$ (measured)")
        ax.set_ylabel("torque [N m]")
        ax.set_title(name, fontsize="medium", loc="left")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="upper right", fontsize="small")
    axes[-1].set_xlabel("time $t$ [s]")
    axes[-1].set_xlim(t0, t1)
    return fig


def frf_overlay(
    omega: np.ndarray, H_est: np.ndarray, spec: LoopSpec, design: Design, load: Load | None, delay_s: float,
    *, label: str = "estimate (chirp, H1)", models: Mapping[str, np.ndarray] | None = None,
) -> Figure:
    """Estimated FRF over the theoretical ``H_ry`` without and with a loop delay (Fig. 15).

    Parameters
    ----------
    omega : numpy.ndarray
        Frequencies of the estimate [rad/s], > 0.
    H_est : numpy.ndarray
        Complex estimate (:func:`seaopt.timedomain.experiments.frf_estimate`).
    spec : LoopSpec
        Loop structure of the theory (its own ``delay`` is replaced).
    design : Design
        The simulated controller.
    load : Load or None
        Load of the run (``None``: nominal).
    delay_s : float
        Loop delay [s] of the second theoretical curve (drawn only if > 0).
    label : str
        Legend entry of the estimate.
    models : mapping of str to numpy.ndarray, optional
        Further model responses on ``omega`` (e.g. the exact discrete closed loop,
        :func:`seaopt.timedomain.sampled_loop.discrete_loop`), drawn dotted.

    Returns
    -------
    matplotlib.figure.Figure
        Magnitude [dB] and phase [deg] axes over a log frequency axis.
    """
    w = np.asarray(omega, dtype=float)
    h = np.asarray(H_est, dtype=complex)
    if w.ndim != 1 or w.shape != h.shape or w.size < 2 or not np.all(w > 0.0):
        raise ValidationError("`omega` (> 0) and `H_est` must be 1-D arrays of the same size >= 2")
    if not delay_s >= 0.0:
        raise ValidationError(f"`delay_s` must be >= 0, got {delay_s!r}")
    mpl = load_matplotlib()
    fig = mpl.figure.Figure(figsize=(8.0, 6.5), layout="constrained")
    ax_m, ax_p = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    curves = [("theory $H_{ry}$, no delay", 0.0, "black", "-")]
    if delay_s > 0.0:
        curves.append((f"theory $H_{{ry}}$, delay {1e3 * delay_s:.3g} ms", delay_s, "tab:red", "--"))
    ax_m.semilogx(w, magnitude_db(h), color="tab:blue", lw=0.0, marker=".", ms=3, label=label)
    ax_p.semilogx(w, np.degrees(np.unwrap(np.angle(h))), color="tab:blue", lw=0.0, marker=".", ms=3)
    drawn = [(text, frequency_response(dataclasses.replace(spec, delay=T), "H_ry", design, w, load),
              colour, ls) for text, T, colour, ls in curves]
    for i, (text, h_model) in enumerate((models or {}).items()):
        h_model = np.asarray(h_model, dtype=complex)
        if h_model.shape != w.shape:
            raise ValidationError(f"model {text!r} must have the shape of `omega`, got {h_model.shape}")
        drawn.append((text, h_model, ("tab:green", "tab:purple", "tab:orange")[i % 3], ":"))
    for text, th, colour, ls in drawn:
        ax_m.semilogx(w, magnitude_db(th), color=colour, ls=ls, lw=1.3, label=text)
        ax_p.semilogx(w, np.degrees(np.unwrap(np.angle(th))), color=colour, ls=ls, lw=1.3)
    ax_m.set_ylabel("magnitude [dB] (N m/N m)")
    ax_p.set_ylabel("phase [deg]")
    ax_p.set_xlabel("frequency $\\omega$ [rad/s]")
    ax_m.set_title("reference tracking $H_{ry}$: estimated vs. theoretical", fontsize="medium")
    ax_m.legend(loc="lower left", fontsize="small")
    for ax in (ax_m, ax_p):
        ax.grid(True, which="both", alpha=0.3)
    ax_p.set_xlim(float(w.min()), float(w.max()))
    return fig
