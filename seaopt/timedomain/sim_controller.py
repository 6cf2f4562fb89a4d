"""The controller of a simulated run: a PD + DOB design discretised, or any discrete state space.

Both end up as the matrices ``x+ = Ac x + Bc [r; y_m]``, ``u = Cc x + Dc [r; y_m]`` the
update of :mod:`seaopt.timedomain.sim_stepping` runs (torques in N m, times in s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ValidationError
from ..loop.controller import Design, QFilter
from ..loop.model import SEAParams, check_positive, lumped_actuator
from ..loop.responses import LoopSpec
from .discretize import check_sample_time, discretize
from .simulation_spec import SimulationSpec

__all__ = ["ControllerStateSpace", "controller_matrices"]


@dataclass(frozen=True, kw_only=True, eq=False)
class ControllerStateSpace:
    """A general discrete controller ``x+ = Ac x + Bc [r; y_m]``, ``u = Cc x + Dc [r; y_m]``.

    Lets :func:`simulate` run a controller that is not a PD + DOB :class:`Design` (a mu-synthesis
    controller, say), already discretised at the sample time ``Ts``.

    Parameters
    ----------
    Ac, Bc, Cc, Dc : numpy.ndarray
        Shapes ``(n, n)``, ``(n, 2)``, ``(1, n)``, ``(1, 2)``; inputs ``r, y_m`` [N m], output ``u`` [N m].
    Ts : float
        Sample time the matrices are for [s]; must equal ``SimulationSpec.Ts``.

    Examples
    --------
    >>> ControllerStateSpace(Ac=np.zeros((0, 0)), Bc=np.zeros((0, 2)), Cc=np.zeros((1, 0)),
    ...                      Dc=np.array([[4.0, -3.0]]), Ts=2.5e-4).order   # u = 4 r - 3 y_m
    0
    """

    Ac: np.ndarray
    Bc: np.ndarray
    Cc: np.ndarray
    Dc: np.ndarray
    Ts: float

    def __post_init__(self) -> None:
        check_positive("controller", "Ts", self.Ts, "s")
        n = np.shape(self.Ac)[0] if np.ndim(self.Ac) == 2 else -1
        want = {"Ac": (n, n), "Bc": (n, 2), "Cc": (1, n), "Dc": (1, 2)}
        for name, shape in want.items():
            value = np.asarray(getattr(self, name), dtype=float)
            if n < 0 or value.shape != shape or not np.all(np.isfinite(value)):
                raise ValidationError(f"`controller.{name}` must be a finite array of shape {shape} "
                                      f"(inputs r, y_m; output u), got shape {np.shape(getattr(self, name))}")
            object.__setattr__(self, name, value)

    @property
    def order(self) -> int:
        """Number of controller states."""
        return int(self.Ac.shape[0])


def controller_matrices(
    p: SEAParams, design: Design | ControllerStateSpace | None, spec: SimulationSpec, filt: QFilter
) -> dict[str, np.ndarray]:
    """Discrete controller matrices ``Ac, Bc, Cc, Dc`` (inputs ``r, y_m``) of the simulated loop.

    Parameters
    ----------
    p : SEAParams
        Plant parameters (the DOB's nominal model is their lumped actuator).
    design : Design, ControllerStateSpace or None
        PD + DOB tunables, discretised by ``spec.method`` at ``spec.Ts``; a general discrete
        controller at ``spec.Ts``; or ``None``, the open loop ``u = r``.
    spec : SimulationSpec
        Sample time and discretisation method.
    filt : QFilter
        DOB filter shape of a :class:`Design`.

    Raises
    ------
    ValidationError
        If a :class:`ControllerStateSpace` is for another sample time, or ``spec.Ts`` is too
        slow for the design's DOB cut-off.
    """
    if isinstance(design, ControllerStateSpace):
        if not math.isclose(design.Ts, spec.Ts, rel_tol=1e-12):
            raise ValidationError(f"`controller.Ts` must equal simulation.Ts = {spec.Ts!r} s, "
                                  f"got {design.Ts!r}")
        return {"Ac": design.Ac, "Bc": design.Bc, "Cc": design.Cc, "Dc": design.Dc}
    if design is None:
        return {"Ac": np.zeros((0, 0)), "Bc": np.zeros((0, 2)), "Cc": np.zeros((1, 0)), "Dc": np.eye(1, 2)}
    act = lumped_actuator(p)
    check_sample_time(spec.Ts, design.wc)
    Ac, Bc, Cc, Dc = discretize(LoopSpec(act, act, filt), design, spec.Ts, spec.method).state_space()
    return {"Ac": Ac, "Bc": Bc, "Cc": Cc, "Dc": Dc}
