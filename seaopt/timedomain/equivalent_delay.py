"""The discrete implementation of a design as one delay ``T_eff`` seen by the continuous design.

Derivation (default settings: Tustin, ``Ts`` = 0.25 ms, no delay samples): the hold
contributes ``T_hold = n Ts + t_c + Ts / 2`` (the ZOH's ``(1 - e^{-s Ts}) / (s Ts) =
e^{-s Ts / 2} sinc``: 0.125 ms); the controller adds its own phase lag at the crossover
``omega_c``, ``T_ctrl = -arg(C_y,d / C_y) / omega_c``, chiefly from the derivative (with
``omega_d = 2 / Ts`` its Tustin image is the backward difference ``K_d (1 - z^-1) / Ts = K_d
j omega e^{-j omega Ts / 2} sinc``: half a sample on the derivative path only; 0.067 ms for
the paper optimum). ``T_eff = T_hold + T_ctrl`` (0.192 ms) is checked by ``DM_continuous -
DM_discrete`` of the design (0.203 ms: it also holds the crossover's shift by the discrete
loop's 0.18 dB larger gain there) and, for the hold, by
:func:`seaopt.timedomain.experiments.hold_delay_from_simulation`.

Times in s, frequencies in rad/s.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..errors import SeaoptError
from ..loop.controller import Design, QFilter
from ..loop.metrics import margins, scenario_metrics
from ..loop.model import Load, lumped_actuator
from ..loop.responses import LoopSpec
from ..problem import TuningProblem
from .exact_loop import discrete_loop
from .reference_controller import controller_response
from .simulation_spec import SimulationSpec

__all__ = ["EffectiveDelay", "effective_delay"]


@dataclass(frozen=True, kw_only=True)
class EffectiveDelay:
    """The discrete implementation of one design as one delay seen by the continuous design [s].

    Attributes
    ----------
    hold_s : float
        ``n Ts + t_c + Ts / 2``: whole-sample and computation delay plus the hold's half sample.
    controller_s : float
        ``-arg(C_y,d / C_y) / omega_c``: the discrete controller's lag against the continuous
        one (ideal derivative) at the continuous loop's crossover.
    omega_c : float
        That crossover [rad/s] (the one with the smallest delay margin).
    measured_s : float
        ``DM_continuous - DM_discrete`` (crossover formula) of the design: the delay a
        continuous design has to budget for.
    """

    hold_s: float
    controller_s: float
    omega_c: float
    measured_s: float

    @property
    def derived_s(self) -> float:
        """``hold_s + controller_s`` [s]."""
        return self.hold_s + self.controller_s


def effective_delay(
    problem: TuningProblem, design: Design, spec: SimulationSpec, load: Load, *, filt: QFilter | None = None,
) -> EffectiveDelay:
    """Derived and measured equivalent delay of ``design``'s discrete implementation (module docstring).

    Parameters
    ----------
    problem, design : TuningProblem, Design
        Plant, DOB filter and tunables.
    spec : SimulationSpec
        The sampled loop (sample time, method, plant model, delays).
    load : Load
        Load of both loops.
    filt : QFilter, optional
        DOB filter; default the problem's.

    Returns
    -------
    EffectiveDelay

    Raises
    ------
    SeaoptError
        If the continuous loop has no gain crossover.

    Examples
    --------
    >>> from seaopt.loop.model import TABLE1
    >>> problem = TuningProblem(plant=TABLE1, loads=(Load(I_l=0.04),))
    >>> design = Design(Kp=4.6234, Kd=0.02377, wc=542.25)
    >>> e = effective_delay(problem, design, SimulationSpec(), Load(I_l=0.04))
    >>> round(1e3 * e.hold_s, 4), round(1e3 * e.controller_s, 3), round(1e3 * e.measured_s, 3)
    (0.125, 0.067, 0.203)
    """
    f = filt or problem.filt
    cont = scenario_metrics(dataclasses.replace(problem.spec(), filt=f, delay=0.0), design, load)
    if not cont.crossovers:
        raise SeaoptError("the continuous loop has no gain crossover: no delay margin to compare")
    wc = min(cont.crossovers, key=lambda c: c.dm_s).omega
    loop = discrete_loop(problem, design, spec, load, filt=f)
    act = lumped_actuator(problem.plant)
    c_cont = controller_response(LoopSpec(act, act, f), design, np.array([wc]), math.inf)[1, 0]
    c_disc = loop.controller.frequency_response(np.array([wc]))[1, 0]
    cross, _ = margins(lambda x: loop.loop_gain(np.atleast_1d(x)), loop.omega_grid())
    dm_d = min((c.dm_s for c in cross), default=math.inf)
    lag = -float(np.angle(c_disc / c_cont))
    return EffectiveDelay(hold_s=loop.delay_s + 0.5 * spec.Ts, controller_s=lag / wc, omega_c=wc,
                          measured_s=cont.delay_margin_s - dm_d)
