"""Margins, bandwidth, peaks and effort of a design in the exact sampled loop, on the unit circle.

The definitions are those of :mod:`seaopt.loop.metrics`, evaluated at ``z = e^{j omega Ts}``,
``0 < omega < pi / Ts``, on the loop of :func:`seaopt.timedomain.exact_loop.discrete_loop`; the
exact delay margin is :meth:`seaopt.timedomain.exact_loop.DiscreteLoop.delay_margin`.

Times in s, frequencies in rad/s, gains in dB.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..loop.controller import Design, QFilter
from ..loop.metrics import Crossover, bandwidth, margins
from ..loop.model import Load
from ..loop.refine import peak
from ..problem import TuningProblem
from .exact_loop import DiscreteLoop, discrete_loop
from .simulation_spec import SimulationSpec

__all__ = ["DiscreteMetrics", "discrete_metrics"]

_LOW_OMEGA = 1e-3  # [rad/s] "DC" of the discrete maps: the free load's 0/0 at z = 1 is a limit


@dataclass(frozen=True, kw_only=True)
class DiscreteMetrics:
    """Metrics of one design in the sampled loop at one load (definitions of :mod:`seaopt.loop.metrics`).

    Attributes
    ----------
    stable : bool
        Closed-loop eigenvalues inside the unit circle (the free load's ``z = 1`` mode aside).
    phase_margin_deg, delay_margin_s, gain_margin_db : float
        From the gain and phase crossovers of ``L(e^{j omega Ts})`` [deg, s, dB]; the delay margin
        by the crossover formula ``min phi / omega``.
    delay_margin_exact_s : float
        :func:`seaopt.timedomain.exact_loop.sampled_delay_margin` [s].
    bandwidth : float
        First ``omega`` with ``|H_ry| = |H_ry(0)| / sqrt(2)`` [rad/s].
    peak_ry_db, peak_dy_db, peak_ny_db, effort_nominal_db : float
        Peaks over ``0 <= omega < pi / Ts`` [dB]; the effort is ``H_ru`` of the nominal loop.
    crossovers : tuple of Crossover
        Gain crossovers of ``L``.
    """

    stable: bool
    phase_margin_deg: float
    delay_margin_s: float
    delay_margin_exact_s: float
    gain_margin_db: float
    bandwidth: float
    peak_ry_db: float
    peak_dy_db: float
    peak_ny_db: float
    effort_nominal_db: float
    crossovers: tuple[Crossover, ...] = ()


def _peak_db(loop: DiscreteLoop, name: str, nominal: bool = False) -> float:
    h = lambda w: loop.response(name, np.atleast_1d(w), nominal=nominal)  # noqa: E731
    dc = float(abs(h(np.array([_LOW_OMEGA]))[0]))
    return 20.0 * math.log10(peak(h, loop.omega_grid(), dc)[0])


def discrete_metrics(
    problem: TuningProblem, design: Design, spec: SimulationSpec, load: Load, *, exact_dm: bool = True,
    filt: QFilter | None = None,
) -> DiscreteMetrics:
    """Margins, bandwidth, peaks and effort of ``design`` in the sampled loop (:class:`DiscreteMetrics`).

    ``exact_dm=False`` skips the eigenvalue scan (``delay_margin_exact_s`` is then nan).
    """
    loop = discrete_loop(problem, design, spec, load, filt=filt)
    w = loop.omega_grid()
    cross, phase_cross = margins(lambda x: loop.loop_gain(np.atleast_1d(x)), w)
    h_ry = lambda x: loop.response("H_ry", np.atleast_1d(x))  # noqa: E731
    dc = float(abs(h_ry(np.array([_LOW_OMEGA]))[0]))
    return DiscreteMetrics(
        stable=loop.stable(),
        phase_margin_deg=min((c.pm_deg for c in cross), default=math.inf),
        delay_margin_s=min((c.dm_s for c in cross), default=math.inf),
        delay_margin_exact_s=loop.delay_margin(0.05, 1e-8) if exact_dm else math.nan,
        gain_margin_db=min((g for _, g in phase_cross), key=abs, default=math.inf),
        bandwidth=bandwidth(h_ry, dc, w),
        peak_ry_db=_peak_db(loop, "H_ry"), peak_dy_db=_peak_db(loop, "H_dy"),
        peak_ny_db=_peak_db(loop, "H_ny"),
        effort_nominal_db=_peak_db(loop, "H_ru", nominal=True),
        crossovers=cross,
    )
