"""One simulated run (:class:`SimulationResult`): the sampled signals and how they were obtained."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .simulation_spec import SimulationSpec

__all__ = ["SimulationResult"]


@dataclass(frozen=True, kw_only=True, eq=False)
class SimulationResult:
    """One simulated run, sampled at ``t_k = k Ts`` (all arrays shape ``(n,)``).

    Attributes
    ----------
    t, r, d : numpy.ndarray
        Sample times [s], reference and input disturbance [N m].
    y, y_m : numpy.ndarray
        True transmitted torque and measured torque (``y + n``) at ``t_k`` [N m].
    u, tau_m : numpy.ndarray
        Controller command computed at ``t_k``, and the delayed, saturated command applied
        from ``t_k + computation_delay_s`` [N m] (input noise and disturbance not included).
    friction : numpy.ndarray
        Motor friction torque over the sample (mean over substeps) [N m].
    dq_m, dq_l : numpy.ndarray
        Motor and load velocities at ``t_k`` [rad/s].
    spec : SimulationSpec
        The settings of the run.
    backend : str
        ``"casadi-jit"`` or ``"casadi-vm"``.
    elapsed_s : float
        Wall time of noise generation and time stepping [s] (excluding compilation).
    diverged : bool
        The loop diverged: ``|y|`` left the run's divergence bound or a value overflowed
        (:func:`seaopt.timedomain.simulate.simulate`); the samples after the chunk in which it
        did are NaN (not simulated) and metrics of the run are NaN.
    diverged_at_s : float
        Time of the first sample beyond the bound [s]; NaN if the run did not diverge.
    message : str
        One line on what happened: empty, or where and how the run diverged.
    """

    t: np.ndarray
    r: np.ndarray
    d: np.ndarray
    y: np.ndarray
    y_m: np.ndarray
    u: np.ndarray
    tau_m: np.ndarray
    friction: np.ndarray
    dq_m: np.ndarray
    dq_l: np.ndarray
    spec: SimulationSpec
    backend: str
    elapsed_s: float
    diverged: bool = False
    diverged_at_s: float = math.nan
    message: str = ""
