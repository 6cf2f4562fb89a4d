"""The settings of a simulated run (:class:`SimulationSpec`), validated on construction.

What each setting means for the model is described in :mod:`seaopt.timedomain.simulate`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from ..errors import ValidationError
from ..loop.model import check_nonnegative, check_positive

__all__ = ["SimulationSpec", "METHODS", "DEFAULT_TS"]

#: Discretisation methods accepted by :func:`seaopt.timedomain.discretize.discretize`.
METHODS = ("zoh", "tustin", "tustin_prewarp", "matched", "backward_euler", "least_squares")
#: Default sample time [s] (4 kHz; see :mod:`seaopt.timedomain.discretize`).
DEFAULT_TS = 2.5e-4


@dataclass(frozen=True, kw_only=True)
class SimulationSpec:
    """How to simulate: sample time, plant model, friction, noise, limiter, delays (see ``simulate``).

    What each setting means for the model: :mod:`seaopt.timedomain.simulate`.

    Parameters
    ----------
    Ts : float
        Sample time of controller and plant update [s]; must be < ``pi / w_c``.
    method : str
        Controller discretisation, one of :data:`METHODS`.
    plant_model : {"lumped", "three_body"}
        Massless gear node, or a gear inertia ``I_g`` [kg m^2] (> 0, < ``I_m``) split off ``I_m``.
    I_g : float
        Gear inertia of the three-body model [kg m^2].
    substeps : int
        Plant substeps per sample (friction re-evaluated), 1 ... 100.
    friction : {"coulomb", "tanh", "none"}
        Coulomb law (exact, implicit), its ``tanh`` smoothing with ``v_eps`` [rad/s], or none.
    v_eps : float
        Velocity scale of the ``tanh`` law [rad/s], > 0.
    load_coulomb : float
        Load Coulomb friction ``d_cl`` [N m] (report: 0).
    input_noise_var, measurement_noise_var : float
        Per-sample variances of the motor-torque and measured-torque noise [N^2 m^2].
    torque_limit : float
        Symmetric motor-torque limit [N m], > 0; ``inf`` for none (the report gives no value).
    delay_samples : int
        Loop delay in samples, in [0, 10**6]. The delay line is part of the compiled update, so
        its compilation costs ~10 ms and ~0.4 MiB per sample: ``simulate`` refuses what exceeds
        its budget (:mod:`seaopt.timedomain.sim_budget`; below about 4,800 samples in 2 GiB).
    computation_delay_s : float
        Extra delay of each command within the sample [s], ``0 <= . < Ts``.
    initial_velocity : float
        Common initial velocity of motor, gear and load [rad/s] (springs relaxed).
    jit : bool or None
        Compile the update with gcc: ``None`` tries and falls back to the CasADi VM, ``True``
        raises if compilation fails, ``False`` never compiles.
    """

    Ts: float = DEFAULT_TS
    method: str = "tustin"
    plant_model: Literal["lumped", "three_body"] = "lumped"
    I_g: float = 0.0
    substeps: int = 1
    friction: Literal["coulomb", "tanh", "none"] = "coulomb"
    v_eps: float = 1e-2
    load_coulomb: float = 0.0
    input_noise_var: float = 0.021
    measurement_noise_var: float = 1e-10
    torque_limit: float = math.inf
    delay_samples: int = 0
    computation_delay_s: float = 0.0
    initial_velocity: float = 0.0
    jit: bool | None = None

    def __post_init__(self) -> None:
        check_positive("simulation", "Ts", self.Ts, "s")
        _check_choice("method", self.method, METHODS)
        _check_choice("plant_model", self.plant_model, ("lumped", "three_body"))
        _check_choice("friction", self.friction, ("coulomb", "tanh", "none"))
        _check_int("substeps", self.substeps, 1, 100)
        _check_int("delay_samples", self.delay_samples, 0, 10**6)
        for name, unit in _UNITS.items():
            check_nonnegative("simulation", name, getattr(self, name), unit)
        check_positive("simulation", "v_eps", self.v_eps, "rad/s")
        if self.plant_model == "three_body":
            check_positive("simulation", "I_g", self.I_g, "kg m^2; the three-body model needs a gear inertia")
        if self.computation_delay_s >= self.Ts:
            raise ValidationError(
                f"`simulation.computation_delay_s` must be < Ts = {self.Ts!r} s (use `delay_samples` for "
                f"whole samples), got {self.computation_delay_s!r}"
            )
        lim = self.torque_limit
        if isinstance(lim, bool) or not isinstance(lim, (int, float, np.number)) or not lim > 0:  # inf ok
            raise ValidationError(f"`simulation.torque_limit` must be > 0 (N m) or inf, got {lim!r}")
        v0 = self.initial_velocity
        if isinstance(v0, bool) or not isinstance(v0, (int, float, np.number)) or not math.isfinite(v0):
            raise ValidationError(f"`simulation.initial_velocity` must be finite (rad/s), got {v0!r}")
        if self.jit not in (None, True, False):
            raise ValidationError(f"`simulation.jit` must be None, True or False, got {self.jit!r}")


_UNITS = {"I_g": "kg m^2", "load_coulomb": "N m", "input_noise_var": "N^2 m^2",
          "measurement_noise_var": "N^2 m^2", "computation_delay_s": "s"}  # fields that must be >= 0


def _check_choice(name: str, value: Any, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        choices = ", ".join(map(repr, allowed))
        raise ValidationError(f"`simulation.{name}` must be one of {choices}, got {value!r}")


def _check_int(name: str, value: Any, lo: int, hi: int) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not lo <= value <= hi:
        raise ValidationError(f"`simulation.{name}` must be an integer in [{lo}, {hi}], got {value!r}")
