"""Figures of a tuning problem and its designs (the report's Figs. 7-11 and 16-18).

Every function returns a :class:`matplotlib.figure.Figure` built with the
object-oriented API (no pyplot state), so it works headless, in a notebook
(a ``Figure`` displays itself) and in scripts (:func:`save`). matplotlib is an
optional dependency (``pip install seaopt[plot]``): it is imported when a
function is called, and its absence raises :class:`~seaopt.errors.SeaoptError`.
Nothing in seaopt imports this module.

Conventions: frequencies in rad/s on log axes, magnitudes in dB, phases in deg;
one colour per load inertia (viridis, dark = light load, with a log colour bar
of ``I_l`` in kg m^2), one line style per design.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .controller import Design
from .errors import SeaoptError, ValidationError
from .evaluate import REQUIREMENT_INFO
from .guess import GridGuess, Landscape, grid_bounds, landscape
from .model import Load
from .problem import TuningProblem
from .requirements import Requirements
from .responses import MAPS, LoopSpec, frequency_response

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from .solve import TuneResult

__all__ = ["objective_landscape", "bode_family", "nyquist", "save", "requirement_label"]

#: line styles of successive designs in :func:`bode_family`
DESIGN_STYLES = ("-", "--", ":", "-.")
#: colours of the requirement boundaries in :func:`objective_landscape` (no red/green: markers)
BOUNDARY_COLOURS = ("tab:blue", "tab:orange", "tab:purple", "tab:brown", "tab:pink", "tab:cyan",
                    "tab:olive", "tab:gray", "black")
#: what each map is, for titles
MAP_TITLES = {
    "H_ry": "reference tracking",
    "H_dy": "input-disturbance rejection",
    "H_ny": "measurement-noise transmission",
    "H_ru": "effort (plant input per reference)",
    "H_qly": "transparency (torque per imposed load motion)",
    "L": "loop gain (broken at the plant input)",
}
#: unit of each map's magnitude (the reference of its dB)
MAP_UNITS = {"H_ry": "N m/N m", "H_dy": "N m/N m", "H_ny": "N m/N m", "H_ru": "N m/N m",
             "H_qly": "N m/rad", "L": "-"}
#: requirement key -> words used in legends
_WORDS = {
    "phase_margin_deg": "phase margin",
    "delay_margin_s": "delay margin",
    "bandwidth_min": "bandwidth",
    "gain_margin_db": "gain margin |GM|",
    "peak_ry_max_db": "peak |H_ry|",
    "peak_dy_max_db": "peak |H_dy|",
    "peak_ny_max_db": "peak |H_ny|",
}
_TINY = 1e-300  # floor of magnitudes before log10 (an exact zero would warn)


def _mpl() -> Any:
    """The ``matplotlib`` package with the submodules used here imported."""
    try:
        import matplotlib
        import matplotlib.cm
        import matplotlib.colors
        import matplotlib.figure
        import matplotlib.lines
        import matplotlib.patches
        import matplotlib.patheffects
        import matplotlib.ticker
    except ImportError as err:
        raise SeaoptError("matplotlib is needed for plots: pip install seaopt[plot]") from err
    return matplotlib


def _db(h: np.ndarray) -> np.ndarray:
    return 20.0 * np.log10(np.maximum(np.abs(h), _TINY))


def requirement_label(name: str, req: Requirements) -> str:
    """Words for one requirement and its level, e.g. ``"delay margin ≥ 1.25 ms"``.

    Parameters
    ----------
    name : str
        A key of :meth:`Requirements.active`, or ``"stable"``.
    req : Requirements
        The levels.

    Examples
    --------
    >>> requirement_label("delay_margin_s", Requirements())
    'delay margin ≥ 1.25 ms'
    >>> requirement_label("effort_max_db", Requirements())
    'effort ‖H_ru‖∞ (nominal loop) ≤ 15 dB'
    """
    if name == "stable":
        return "closed-loop stability"
    level = req.active()[name]
    _, sense, unit, _ = REQUIREMENT_INFO[name]
    op = "≥" if sense == "min" else "≤"
    if name == "effort_max_db":
        words = f"effort ‖H_ru‖∞ ({req.effort_map} loop)"
    else:
        words = _WORDS[name]
    if unit == "s" and abs(level) < 1.0:
        return f"{words} {op} {level * 1e3:g} ms"
    return f"{words} {op} {level:g} {unit}"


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
    mpl = _mpl()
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
    mpl = _mpl()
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
        ``seaopt.solve.Tuner().fit(problem)``.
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
    >>> from seaopt.model import TABLE1
    >>> from seaopt.problem import problem_from_dict
    >>> from seaopt.solve import Tuner
    >>> p = problem_from_dict({"plant": dataclasses.asdict(TABLE1), "loads": {"I_l": [0.04]}})
    >>> fig = objective_landscape(p, Tuner().fit(p), shape=(8, 8))
    >>> fig.axes[0].get_xlabel()
    'proportional gain $K_p$ [-]'
    """
    mpl = _mpl()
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


def _load_colours(fig: Figure, axes: Any, loads: Sequence[Load]) -> list[Any]:
    """One viridis colour per load (log ``I_l``) and a colour bar of ``I_l`` next to ``axes``."""
    mpl = _mpl()
    inertias = np.array([ld.I_l for ld in loads], dtype=float)
    lo, hi = float(inertias.min()), float(inertias.max())
    if not hi > lo:
        lo, hi = lo / 2.0, hi * 2.0
    norm = mpl.colors.LogNorm(vmin=lo, vmax=hi)
    cmap = mpl.colors.LinearSegmentedColormap.from_list(
        "viridis_dark", mpl.colormaps["viridis"](np.linspace(0.0, 0.9, 256)))
    sm = mpl.cm.ScalarMappable(norm=norm, cmap=cmap)
    cbar = fig.colorbar(sm, ax=axes, pad=0.02, aspect=30)
    cbar.set_label("load inertia $I_l$ [kg m²]")
    ticks = [float(v) for v in np.unique(inertias)]
    cbar.set_ticks(ticks, labels=[f"{v:.3g}" for v in ticks])
    cbar.ax.yaxis.set_minor_locator(mpl.ticker.NullLocator())
    return [sm.to_rgba(v) for v in inertias]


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
    spec: LoopSpec,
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
    spec : LoopSpec
        Loop structure.
    name : str
        One of :data:`seaopt.responses.MAPS`.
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
    >>> from seaopt.controller import BUTTERWORTH2
    >>> from seaopt.model import TABLE1, log_spaced_loads, lumped_actuator
    >>> from seaopt.references import REPORT_DESIGN
    >>> act = lumped_actuator(TABLE1)
    >>> spec = LoopSpec(act, act, BUTTERWORTH2)
    >>> fig = bode_family(spec, "H_ry", [REPORT_DESIGN], log_spaced_loads(0.04, 10.0, 3))
    >>> len(fig.axes[0].get_lines())
    4
    """
    mpl = _mpl()
    texts = _check_bode_args(name, designs, labels)
    w = np.geomspace(1.0, 1e4, 1000) if omega is None else np.asarray(omega, dtype=float)
    fig = mpl.figure.Figure(figsize=(8.0, 7.5 if phase else 5.5), layout="constrained")
    axes = list(fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))) if phase else [fig.add_subplot()]
    colours = _load_colours(fig, axes, loads)
    responses = [np.stack([frequency_response(spec, name, d, w, ld) for ld in loads]) for d in designs]
    handles: list[Any] = []
    several = len(designs) > 1
    for i, (H, text) in enumerate(zip(responses, texts, strict=True)):
        for h, c in zip(H, colours, strict=True):
            _bode_line(axes, w, h, color=c, ls=DESIGN_STYLES[i], lw=1.5)
        handles.append(mpl.lines.Line2D([], [], color="0.5", ls=DESIGN_STYLES[i], lw=1.5, label=text))
    for i, (d, text) in enumerate(zip(designs, texts, strict=True)):
        if nominal:  # black, in the design's own line style when there are several
            ls = DESIGN_STYLES[i] if several else "--"
            _bode_line(axes, w, frequency_response(spec, name, d, w, None), color="black", ls=ls, lw=1.2)
            handles.insert(2 * i + 1, mpl.lines.Line2D(
                [], [], color="black", ls=ls, lw=1.2,
                label="nominal ($P = P_n$)" + (f", {text}" if several else "")))
    _inertia_arrow(axes[0], w, [_db(H) for H in responses], np.array([ld.I_l for ld in loads]))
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
    axes[0].semilogx(w, _db(h), **style)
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
    >>> from seaopt.controller import BUTTERWORTH2
    >>> from seaopt.model import TABLE1, Load, lumped_actuator
    >>> from seaopt.references import REPORT_DESIGN
    >>> act = lumped_actuator(TABLE1)
    >>> fig = nyquist(LoopSpec(act, act, BUTTERWORTH2), REPORT_DESIGN, [Load(I_l=0.04), Load(I_l=10.0)])
    >>> fig.axes[0].get_aspect()
    1.0
    """
    mpl = _mpl()
    if not radius > 1.0:
        raise ValidationError(f"`radius` must be > 1 (to show the unit circle), got {radius!r}")
    w = np.geomspace(1e-2, 1e6, 4000) if omega is None else np.asarray(omega, dtype=float)
    fig = mpl.figure.Figure(figsize=(7.5, 6.5), layout="constrained")
    ax = fig.add_subplot()
    colours = _load_colours(fig, ax, loads)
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


def save(fig: Figure, path: str | Path) -> Path:
    """Write ``fig`` as a PNG at 150 dpi, creating the parent directory.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or Path
        File name; ``.png`` is appended when it has no suffix (another suffix,
        e.g. ``.pdf``, selects that format).

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    SeaoptError
        If the directory cannot be created, the file cannot be written, or its
        suffix names a format matplotlib does not know.
    """
    p = Path(path)
    if not p.suffix:
        p = p.with_suffix(".png")
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(p, dpi=150)
    except OSError as err:
        raise SeaoptError(f"cannot write figure {p}: {err.strerror or err}") from err
    except ValueError as err:  # matplotlib: unsupported format suffix
        raise SeaoptError(f"cannot write figure {p}: {err}") from err
    return p
