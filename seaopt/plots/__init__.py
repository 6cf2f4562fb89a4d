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

from ._common import save as save
from .damping import damping_rule as damping_rule
from .dk import dk_figures as dk_figures
from .frequency import bode_family as bode_family
from .frequency import nyquist as nyquist
from .goals import goal_figures as goal_figures
from .identify import identification_bode as identification_bode
from .landscape import objective_landscape as objective_landscape
from .landscape import requirement_label as requirement_label
from .mu import mu_curves as mu_curves
from .mu import uncertainty_cover as uncertainty_cover
from .robust import monte_carlo_histogram as monte_carlo_histogram
from .time import frf_overlay as frf_overlay
from .time import time_window as time_window

__all__ = ["objective_landscape", "bode_family", "nyquist", "damping_rule", "save", "requirement_label",
           "time_window", "frf_overlay", "mu_curves", "uncertainty_cover", "dk_figures",
           "goal_figures", "monte_carlo_histogram", "identification_bode"]
