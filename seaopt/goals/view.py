"""What a goal looks like against its bound: data for a figure (drawn by :mod:`seaopt.plots.goals`).

A goal's :meth:`~seaopt.goals.base.Goal.view` returns :class:`GoalView` records, one per
figure: a curve per load, the bound, and the sense in which it is violated, so the plot can
shade where the design breaks the goal (systune's ``viewGoal``). Goals return data only.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

__all__ = ["Curve", "GoalView", "Disk", "load_label"]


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
        The bound over the same axis (``None`` for a Nyquist view, which has a disk).
    sense : {"max", "min"}
        ``"max"``: violated where a curve lies above the limit; ``"min"``: below it.
    kind : {"frequency", "time", "nyquist"}
        Log-frequency axis, linear time axis, or the complex plane.
    disk : Disk or None
        The region a Nyquist curve must avoid.
    """

    name: str
    title: str
    xlabel: str
    ylabel: str
    curves: tuple[Curve, ...]
    limit: Curve | None
    sense: Literal["min", "max"]
    kind: Literal["frequency", "time", "nyquist"] = "frequency"
    disk: Disk | None = field(default=None)
