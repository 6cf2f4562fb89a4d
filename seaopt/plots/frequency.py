"""Bode families and Nyquist plots over load inertias (the report's Figs. 8-11, 16-18)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ValidationError
from ..loop.controller import Design
from ..loop.maps import MAPS
from ..loop.model import Load
from ..loop.responses import LoopSpec, frequency_response
from ._common import DESIGN_STYLES, MAP_TITLES, MAP_UNITS, load_colours, load_matplotlib, magnitude_db

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["bode_family", "nyquist"]


def _inertia_arrow(ax: Axes, omega: np.ndarray, dbs: Sequence[np.ndarray], inertias: np.ndarray) -> None:
    """Arrow from the lightest to the heaviest load's curve where they differ most (>= 1 dB).

    ``dbs`` holds one ``(n_loads, n_omega)`` magnitude array per design; the arrow goes
    on the design and frequency with the largest spread, its label beyond the tail.
    """
    if inertias.size < 2:
        return
    lo, hi = int(np.argmin(inertias)), int(np.argmax(inertias))
    edge = omega.size // 10  # keep the arrow off the axes' edges
    spreads = [db[hi, edge:omega.size - edge] - db[lo, edge:omega.size - edge] for db in dbs]
    d = int(np.argmax([np.abs(sp).max() for sp in spreads]))
    k = int(np.argmax(np.abs(spreads[d])))
    tail, head = dbs[d][lo, k + edge], dbs[d][hi, k + edge]
    if not abs(head - tail) >= 1.0:
        return
    x = omega[k + edge]
    ax.annotate("", xy=(x, head), xytext=(x, tail),
                arrowprops=dict(arrowstyle="-|>", color="black", lw=1.2, shrinkA=0, shrinkB=0))
    # the label goes beyond the tail, on the side where the tail's own curve leaves it free
    up = head > tail
    j0, j1 = max(k + edge - 1, 0), min(k + edge + 1, omega.size - 1)
    slope = (dbs[d][lo, j1] - dbs[d][lo, j0]) / math.log10(omega[j1] / omega[j0]) if j1 > j0 else 0.0
    side = 0 if abs(slope) < 3.0 else (-1 if (slope < 0) == up else 1)
    ax.annotate("increasing $I_l$", xy=(x, tail), xytext=(4 * side, -4 if up else 4),
                textcoords="offset points", ha={-1: "right", 0: "center", 1: "left"}[side],
                va="top" if up else "bottom", fontsize="small",
                bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="none", alpha=0.85))


def _check_bode_args(name: str, designs: Sequence[Design], labels: Sequence[str] | None) -> list[str]:
    if name not in MAPS:
        raise ValidationError(f"unknown map {name!r}; choose one of {', '.join(MAPS)}")
    if not 1 <= len(designs) <= len(DESIGN_STYLES):
        raise ValidationError(f"`designs` must hold 1 to {len(DESIGN_STYLES)} designs, got {len(designs)}")
    if labels is None:
        return [f"$K_p$ = {d.Kp:.3g}, $K_d$ = {d.Kd:.3g} s, $\\omega_c$ = {d.wc:.4g} rad/s"
                for d in designs]
    if len(labels) != len(designs):
        raise ValidationError(f"`labels` must hold one label per design ({len(designs)}), got {len(labels)}")
    return list(labels)


def bode_family(
    spec: LoopSpec | Sequence[LoopSpec],
    name: str,
    designs: Sequence[Design],
    loads: Sequence[Load],
    omega: np.ndarray | None = None,
    *,
    labels: Sequence[str] | None = None,
    nominal: bool = True,
    phase: bool = False,
) -> Figure:
    """Magnitude (and phase) of one map over loads and designs (the report's Figs. 8-10, 16-18).

    Parameters
    ----------
    spec : LoopSpec or sequence of LoopSpec
        Loop structure, or one per design (e.g. with and without the DOB).
    name : str
        One of :data:`seaopt.loop.maps.MAPS`.
    designs : sequence of Design
        1 to 4 designs, drawn solid, dashed, dotted, dash-dotted.
    loads : sequence of Load
        Load scenarios, one colour each (log scale of ``I_l``).
    omega : array_like, optional
        Frequencies [rad/s]; default 1000 log-spaced over ``[1, 1e4]``.
    labels : sequence of str, optional
        Legend label per design; default its gains.
    nominal : bool
        Also draw each design's nominal response (``P = P_n``) in black: dashed for
        one design, in the design's own line style for several.
    phase : bool
        Add a phase subplot [deg].

    Returns
    -------
    matplotlib.figure.Figure
        The magnitude axes hold one line per ``(design, load)`` (design-major), then one
        nominal line per design.

    Examples
    --------
    >>> from seaopt.loop.controller import BUTTERWORTH2
    >>> from seaopt.loop.model import TABLE1, log_spaced_loads, lumped_actuator
    >>> from seaopt.references import REPORT_DESIGN
    >>> act = lumped_actuator(TABLE1)
    >>> spec = LoopSpec(act, act, BUTTERWORTH2)
    >>> fig = bode_family(spec, "H_ry", [REPORT_DESIGN], log_spaced_loads(0.04, 10.0, 3))
    >>> len(fig.axes[0].get_lines())
    4
    """
    mpl = load_matplotlib()
    texts = _check_bode_args(name, designs, labels)
    w = np.geomspace(1.0, 1e4, 1000) if omega is None else np.asarray(omega, dtype=float)
    fig = mpl.figure.Figure(figsize=(8.0, 7.5 if phase else 5.5), layout="constrained")
    axes = list(fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))) if phase else [fig.add_subplot()]
    colours = load_colours(fig, axes, loads)
    specs = [spec] * len(designs) if isinstance(spec, LoopSpec) else list(spec)
    if len(specs) != len(designs):
        raise ValidationError(
            f"`spec` must be one LoopSpec or one per design ({len(designs)}), got {len(specs)}"
        )
    responses = [np.stack([frequency_response(sp, name, d, w, ld) for ld in loads])
                 for sp, d in zip(specs, designs, strict=True)]
    handles: list[Any] = []
    several = len(designs) > 1
    for i, (H, text) in enumerate(zip(responses, texts, strict=True)):
        for h, c in zip(H, colours, strict=True):
            _bode_line(axes, w, h, color=c, ls=DESIGN_STYLES[i], lw=1.5)
        handles.append(mpl.lines.Line2D([], [], color="0.5", ls=DESIGN_STYLES[i], lw=1.5, label=text))
    for i, (sp, d, text) in enumerate(zip(specs, designs, texts, strict=True)):
        if nominal:  # black, in the design's own line style when there are several
            ls = DESIGN_STYLES[i] if several else "--"
            _bode_line(axes, w, frequency_response(sp, name, d, w, None), color="black", ls=ls, lw=1.2)
            handles.insert(2 * i + 1, mpl.lines.Line2D(
                [], [], color="black", ls=ls, lw=1.2,
                label="nominal ($P = P_n$)" + (f", {text}" if several else "")))
    _inertia_arrow(axes[0], w, [magnitude_db(H) for H in responses], np.array([ld.I_l for ld in loads]))
    _label_bode(axes, name, w)
    fig.legend(handles=handles, loc="outside lower center", ncols=2 if several else 1,
               fontsize="small", frameon=False)
    return fig


def _label_bode(axes: Sequence[Axes], name: str, w: np.ndarray) -> None:
    unit = MAP_UNITS[name]
    axes[0].set_ylabel(f"|{name}| [dB" + ("" if unit in ("-", "N m/N m") else f" re 1 {unit}") + "]")
    axes[0].set_title(f"{name}: {MAP_TITLES[name]}", fontsize="medium")
    for ax in axes:
        ax.grid(True, which="major", alpha=0.4)
        ax.grid(True, which="minor", alpha=0.12)
    if len(axes) > 1:
        axes[1].set_ylabel(f"phase of {name} [deg]")
    axes[-1].set_xlabel("frequency $\\omega$ [rad/s]")
    axes[-1].set_xlim(w[0], w[-1])


def _bode_line(axes: Sequence[Axes], w: np.ndarray, h: np.ndarray, **style: Any) -> None:
    axes[0].semilogx(w, magnitude_db(h), **style)
    if len(axes) > 1:
        axes[1].semilogx(w, np.degrees(np.unwrap(np.angle(h))), **style)


def _direction_arrow(ax: Axes, L: np.ndarray, colour: Any, radius: float) -> None:
    """Arrow head half-way along the part of ``L`` inside ``|L| <= radius``, towards higher omega."""
    inside = np.abs(L) <= radius
    seg = np.abs(np.diff(L)) * (inside[:-1] & inside[1:])
    if seg.sum() <= 0.0:
        return
    i = int(np.searchsorted(np.cumsum(seg), 0.5 * seg.sum()))
    ahead = np.flatnonzero(np.abs(L[i:] - L[i]) > 0.04 * radius)
    if ahead.size == 0:
        return
    j = i + int(ahead[0])
    ax.annotate("", xy=(L[j].real, L[j].imag), xytext=(L[i].real, L[i].imag),
                arrowprops=dict(arrowstyle="-|>", color=colour, lw=1.2, shrinkA=0, shrinkB=0,
                                mutation_scale=14))


def _nyquist_limits(ax: Axes, curves: list[np.ndarray], radius: float) -> None:
    """Equal-aspect view of the curves inside ``|L| <= radius``, the unit circle and ``-1``."""
    pts = np.concatenate([c[np.abs(c) <= radius] for c in curves] + [np.array([-1.05 + 1.05j, 1.05])])
    pad = 0.08 * radius
    x0, x1 = float(pts.real.min()) - pad, float(pts.real.max()) + pad
    y1 = max(float(np.abs(pts.imag).max()), 1.05) + pad  # symmetric: the mirror image is drawn
    half = max(x1 - x0, 2.0 * y1) / 2.0  # square view, so the equal-aspect box fills the figure
    xc = 0.5 * (x0 + x1)
    ax.set_xlim(xc - half, xc + half)
    ax.set_ylim(-half, half)
    ax.set_aspect("equal", adjustable="box")


def nyquist(
    spec: LoopSpec, design: Design, loads: Sequence[Load], omega: np.ndarray | None = None,
    *, radius: float = 3.0,
) -> Figure:
    """Nyquist plot of the loop gain ``L`` per load (the report's Fig. 11).

    ``L`` is broken at the plant input and contains the DOB's integrator, so it is
    large at low frequency; the view is limited to the part of every curve with
    ``|L| <= radius``, with the unit circle and the critical point ``-1``. Solid
    lines are ``omega > 0`` (arrows: increasing frequency), faint dashed lines
    their mirror image ``omega < 0``.

    Parameters
    ----------
    spec : LoopSpec
        Loop structure.
    design : Design
        Tunables.
    loads : sequence of Load
        Load scenarios, one colour each.
    omega : array_like, optional
        Frequencies [rad/s]; default 4000 log-spaced over ``[1e-2, 1e6]``.
    radius : float
        Only ``|L| <= radius`` decides the axis limits.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from seaopt.loop.controller import BUTTERWORTH2
    >>> from seaopt.loop.model import TABLE1, Load, lumped_actuator
    >>> from seaopt.references import REPORT_DESIGN
    >>> act = lumped_actuator(TABLE1)
    >>> fig = nyquist(LoopSpec(act, act, BUTTERWORTH2), REPORT_DESIGN, [Load(I_l=0.04), Load(I_l=10.0)])
    >>> fig.axes[0].get_aspect()
    1.0
    """
    mpl = load_matplotlib()
    if not radius > 1.0:
        raise ValidationError(f"`radius` must be > 1 (to show the unit circle), got {radius!r}")
    w = np.geomspace(1e-2, 1e6, 4000) if omega is None else np.asarray(omega, dtype=float)
    fig = mpl.figure.Figure(figsize=(7.5, 6.5), layout="constrained")
    ax = fig.add_subplot()
    colours = load_colours(fig, ax, loads)
    t = np.linspace(0.0, 2.0 * math.pi, 361)
    ax.plot(np.cos(t), np.sin(t), color="0.5", ls=":", lw=1.0, label="unit circle")
    ax.axhline(0.0, color="0.8", lw=0.6, zorder=0)
    ax.axvline(0.0, color="0.8", lw=0.6, zorder=0)
    curves = []
    for ld, c in zip(loads, colours, strict=True):
        L = frequency_response(spec, "L", design, w, ld)
        L = np.where(np.abs(L) <= 1e3 * radius, L, np.nan)  # far off the view: do not draw
        curves.append(L[np.isfinite(L)])
        ax.plot(L.real, -L.imag, color=c, lw=0.8, ls="--", alpha=0.35)
        ax.plot(L.real, L.imag, color=c, lw=1.5)
        _direction_arrow(ax, curves[-1], c, radius)
    ax.plot([-1.0], [0.0], ls="none", marker="+", ms=14, mew=2.5, color="red", label="critical point −1")
    _nyquist_limits(ax, curves, radius)
    ax.set_xlabel("Re $L(j\\omega)$")
    ax.set_ylabel("Im $L(j\\omega)$")
    ax.set_title(f"Nyquist plot of $L$: $K_p$ = {design.Kp:.3g}, $K_d$ = {design.Kd:.3g} s, "
                 f"$\\omega_c$ = {design.wc:.4g} rad/s", fontsize="medium")
    handles = [mpl.lines.Line2D([], [], color="0.3", lw=1.5, label="$\\omega > 0$ (arrow: increasing)"),
               mpl.lines.Line2D([], [], color="0.3", lw=0.8, ls="--", alpha=0.5, label="$\\omega < 0$"),
               *ax.get_lines()[:1], ax.get_lines()[-1]]
    fig.legend(handles=handles, loc="outside lower center", ncols=4, fontsize="small", frameon=False)
    return fig

