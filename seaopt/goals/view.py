"""What a goal looks like against its bound: data for a figure (drawn by :mod:`seaopt.plots.goals`).

A goal's :meth:`~seaopt.goals.base.Goal.view` returns :class:`GoalView` records, one per
figure: a curve per load, the bound, and the sense in which it is violated, so the plot can
shade where the design breaks the goal (systune's ``viewGoal``). Goals return data only.

Two verdicts: a goal on a whole curve (a peak, a bound over frequency) is judged by the curves
against :attr:`GoalView.limit` (:meth:`GoalView.curve_violations`); a goal on a few points (the
gain crossovers of a phase margin, the closed-loop poles of a damping bound, a DC value) marks
those points (:class:`Points`) with the goal's own verdict per point, and shows the curves for
context only. A region of the plane the goal forbids (a phase-margin sector, a gain-margin
segment, a damping cone) is a :class:`Region`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

__all__ = ["Curve", "GoalView", "Disk", "Points", "Region", "load_label"]


def load_label(load: object) -> str:
    """A legend label for a load scenario."""
    return f"I_l = {getattr(load, 'I_l', float('nan')):g} kg m^2"


@dataclass(frozen=True)
class Curve:
    """One curve ``y(x)`` with its legend label."""

    label: str
    x: np.ndarray
    y: np.ndarray


@dataclass(frozen=True)
class Disk:
    """A disk in the plane (the Nyquist exclusion region of a disk margin)."""

    centre: tuple[float, float]
    radius: float
    label: str


@dataclass(frozen=True)
class Points:
    """Marked points of one load (crossovers, poles, a DC value) and which of them break the goal.

    Attributes
    ----------
    label : str
        Legend label (equal labels of several loads make one legend entry).
    x, y : numpy.ndarray
        Coordinates, in the units of the view's axes.
    violated : numpy.ndarray of bool
        Per point: the goal fails there (the goal's own verdict, not re-derived by the plot).
    """

    label: str
    x: np.ndarray
    y: np.ndarray
    violated: np.ndarray


@dataclass(frozen=True)
class Region:
    """A region of the plane the goal forbids: a polygon, or a segment when ``closed`` is false.

    Unbounded regions (a damping cone, a half-plane) are cut off well outside the view's
    :attr:`GoalView.window`.
    """

    label: str
    x: np.ndarray
    y: np.ndarray
    closed: bool = True


@dataclass(frozen=True)
class GoalView:
    """One figure of a goal.

    Attributes
    ----------
    name : str
        File stem, e.g. ``"goal_sensitivity_peak_max_db"``.
    title, xlabel, ylabel : str
        Texts (units in the labels).
    curves : tuple of Curve
        One per load (or per channel).
    limit : Curve or None
        The bound over the same axis, compared with the curves only over its own span
        ``[limit.x[0], limit.x[-1]]`` (``None`` for a view in the complex plane).
    sense : {"max", "min"}
        ``"max"``: violated where a curve lies above the limit; ``"min"``: below it.
    kind : {"frequency", "time", "nyquist", "poles"}
        Log-frequency axis, linear time axis, the plane of ``L(jw)``, or the plane of ``s``
        (a pole map: :attr:`points` only, no curves).
    disk : Disk or None
        The region a Nyquist curve must avoid.
    points : tuple of Points
        Marked points, one set per load (may be empty).
    regions : tuple of Region
        Forbidden regions of the plane.
    verdict : {"curves", "points"}
        What the goal judges: the curves against the limit, or the :attr:`points` (then the
        limit is drawn for reference and the curves are not shaded).
    window : tuple of float or None
        ``(x_lo, x_hi, y_lo, y_hi)`` that shows the points and the boundary (pole maps).
    measured_band : tuple of float or None
        ``(w_lo, w_hi)`` [rad/s] of a measured plant's data (shaded on a frequency axis; beyond it
        the curves are the fitted model's).
    """

    name: str
    title: str
    xlabel: str
    ylabel: str
    curves: tuple[Curve, ...]
    limit: Curve | None
    sense: Literal["min", "max"]
    kind: Literal["frequency", "time", "nyquist", "poles"] = "frequency"
    disk: Disk | None = field(default=None)
    points: tuple[Points, ...] = ()
    regions: tuple[Region, ...] = ()
    verdict: Literal["curves", "points"] = "curves"
    window: tuple[float, float, float, float] | None = None
    measured_band: tuple[float, float] | None = None

    def curve_violations(self) -> tuple[np.ndarray, ...]:
        """Per curve, where it breaks the limit (bool per sample; all false if the points decide).

        Only samples inside the limit's span count: a bandwidth bound up to the required
        frequency says nothing above it.
        """
        if self.limit is None or self.verdict == "points":
            return tuple(np.zeros(c.x.shape, dtype=bool) for c in self.curves)
        lim = self.limit
        out = []
        for c in self.curves:
            inside = (c.x >= lim.x[0]) & (c.x <= lim.x[-1])
            bound = np.interp(c.x, lim.x, lim.y)
            with np.errstate(invalid="ignore"):  # nan samples (a break in a curve) never violate
                bad = c.y > bound if self.sense == "max" else c.y < bound
            out.append(inside & bad)
        return tuple(out)

    def violated(self) -> bool:
        """The design breaks the goal somewhere in this view (a curve or a marked point)."""
        return (any(bool(b.any()) for b in self.curve_violations())
                or any(bool(np.any(p.violated)) for p in self.points))
