"""Shared helpers of the figures: lazy matplotlib, magnitudes in dB, colours per load, saving."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import SeaoptError
from ..loop.model import Load
from ..loop.sampled import db

if TYPE_CHECKING:
    from matplotlib.figure import Figure


__all__ = ["DESIGN_STYLES", "MAP_TITLES", "MAP_UNITS", "load_matplotlib", "magnitude_db",
           "load_colours", "save"]

#: line styles of successive designs in :func:`bode_family`
DESIGN_STYLES = ("-", "--", ":", "-.")
#: what each map is, for titles
MAP_TITLES = {
    "H_ry": "reference tracking",
    "H_dy": "input-disturbance rejection",
    "H_ny": "measurement-noise transmission",
    "H_ru": "effort (plant input per reference)",
    "H_qly": "transparency (torque per imposed load motion)",
    "L": "loop gain (broken at the plant input)",
    "S": "sensitivity 1/(1 + L)",
    "T": "complementary sensitivity L/(1 + L)",
    "H_nu": "noise to motor command",
}
#: unit of each map's magnitude (the reference of its dB)
MAP_UNITS = {"H_ry": "N m/N m", "H_dy": "N m/N m", "H_ny": "N m/N m", "H_ru": "N m/N m",
             "H_qly": "N m/rad", "L": "-", "S": "-", "T": "-", "H_nu": "N m/N m"}
_TINY = 1e-300  # floor of magnitudes before the dB: an exact zero stays a finite point of the curve


def load_matplotlib() -> Any:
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


def magnitude_db(h: np.ndarray) -> np.ndarray:
    """``20 log10 |h|`` [dB] (:func:`seaopt.loop.sampled.db`) of ``|h|`` floored at 1e-300, so finite."""
    return np.asarray(db(np.maximum(np.abs(h), _TINY)))


def load_colours(fig: Figure, axes: Any, loads: Sequence[Load]) -> list[Any]:
    """One viridis colour per load (log ``I_l``) and a colour bar of ``I_l`` next to ``axes``."""
    mpl = load_matplotlib()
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
