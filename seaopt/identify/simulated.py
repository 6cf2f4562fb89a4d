"""Measurement data without hardware: an open-loop chirp on the simulated actuator, its H1 estimate.

:func:`chirp_frf` drives the simulator (:func:`seaopt.timedomain.simulate.simulate`) in open loop
with the report's chirp as motor-torque command, with its noise model (input noise on the motor
torque, measurement noise on the torque sensor) and, if asked, Coulomb friction, and returns the
frequency response on the chirp band as :class:`~seaopt.loop.frf_data.FRFData`: band-averaged
over the whole record with its standard error (``method="bands"``, default;
:func:`seaopt.identify.estimate.band_frf`), or Welch's H1 ``S_ry / S_rr`` with its coherence
(``"welch"``; :func:`seaopt.timedomain.frf.frf_estimate`). Welch's 4 s segments blur the first
decade, where a free load's response rises by 20 dB per decade: measured on the paper actuator at
``I_l = 0.3`` kg m^2 its magnitude is 3.9 dB high below 5 rad/s.

The simulator cannot lock the load: a "locked" measurement uses :data:`LOCKED_I_L` and records it
as a known load. The simulator samples the torque at ``Ts`` and holds the command over each
sample, so the data carry a zero-order hold: identify them with ``hold_s = Ts``.
"""

from __future__ import annotations

import dataclasses

from ..errors import ValidationError
from ..loop.frf_data import FRFData
from ..loop.measured import LOCKED_I_L
from ..loop.model import Load, SEAParams
from ..timedomain.frf import frf_coherence, frf_estimate
from ..timedomain.signals import CHIRP_AMPLITUDE, CHIRP_BAND_HZ, chirp, time_grid
from ..timedomain.simulate import SimulationSpec, simulate
from .estimate import band_frf

__all__ = ["chirp_frf", "quiet_spec", "LOCKED_I_L", "CHIRP_S"]

#: the chirp's duration [s] (the report's)
CHIRP_S = 200.0


def chirp_frf(plant: SEAParams, I_l: float | None = None, *, spec: SimulationSpec | None = None,
              duration_s: float = CHIRP_S, seed: int = 0, method: str = "bands",
              name: str = "simulated chirp") -> FRFData:
    """The H1 estimate of an open-loop chirp run of ``plant``.

    Parameters
    ----------
    plant : SEAParams
        The simulated actuator.
    I_l : float or None
        Load inertia [kg m^2] (free load); ``None``: :data:`LOCKED_I_L`.
    spec : SimulationSpec, optional
        Noise, friction, plant model (``plant_model = "three_body"`` with ``I_g``) and sample time;
        default the simulator's (its noise, Coulomb friction on).
    duration_s : float
        Chirp duration [s] (0.1 to 200 Hz, 10 N m).
    seed : int
        Noise seed.
    method : {"bands", "welch"}
        The estimator (module docstring).
    name : str
        The data's name.
    """
    spec = spec or SimulationSpec()
    t = time_grid(duration_s, spec.Ts)
    r = chirp(t, *CHIRP_BAND_HZ, T=duration_s, amplitude=CHIRP_AMPLITUDE)
    load = Load(I_l=LOCKED_I_L if I_l is None else I_l)
    if method not in ("bands", "welch"):
        raise ValidationError(f"`method` must be 'bands' or 'welch', got {method!r}")
    result = simulate(plant, None, spec, r, load=load, seed=seed, progress=False, budget=None)
    if method == "bands":
        omega, h, std = band_frf(result.r, result.y_m, spec.Ts, CHIRP_BAND_HZ)
        return FRFData(omega, h, load.I_l, None, std, name)
    omega, h = frf_estimate(result)
    _, coherence = frf_coherence(result)
    return FRFData(omega, h, load.I_l, coherence, None, name)


def quiet_spec(spec: SimulationSpec | None = None, *, coulomb: bool = False) -> SimulationSpec:
    """``spec`` (default the simulator's) with Coulomb friction off unless ``coulomb``."""
    spec = spec or SimulationSpec()
    return spec if coulomb else dataclasses.replace(spec, friction="none")
