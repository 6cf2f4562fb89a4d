"""The continuous SEA the simulator integrates, and its exact zero-order-hold matrices per substep.

- *Plant.* ``"lumped"`` (default): rotor + gear inertia ``I_m`` on ``q_m``, a massless gear
  node ``q_g`` between the gearbox (``k_g``, ``d_mg``) and the torque sensor (``k_b``,
  ``d_gl``), the load ``I_l``, ``d_l`` on ``q_l``. The node's torque balance
  ``k_g (q_m - q_g) + d_mg (dq_m - dq_g) = k_b (q_g - q_l) + d_gl (dq_g - dq_l)`` gives
  ``dq_g = (k_g x_1 - k_b x_2 + d_mg dq_m + d_gl dq_l) / (d_mg + d_gl)`` with the deflections
  ``x_1 = q_m - q_g``, ``x_2 = q_g - q_l``; the states are ``[x_1, x_2, dq_m, dq_l]`` (no
  absolute position: a free chain's position changes no torque), the output
  ``tau = k_b x_2 + d_gl (dq_g - dq_l)``. Its ``tau_m -> tau`` map is the loaded plant
  ``P`` of docs/formulation.md section 1 (tested). Needs ``d_mg + d_gl > 0``. ``"three_body"``:
  :func:`seaopt.loop.model.three_body_state_space` with gear inertia ``I_g > 0`` split off ``I_m``.
- *Discretisation.* The linear plant is discretised exactly (matrix exponential, zero-order
  hold) over ``Ts / substeps``; the command applied from ``t_k + computation_delay_s`` on is
  split there, the previous command acting before (:func:`zoh_matrices`).

SI units: times in s, torques in N m, velocities in rad/s.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..errors import ValidationError
from ..loop.model import Load, SEAParams, three_body_state_space
from .simulation_spec import SimulationSpec

__all__ = ["ContinuousPlant", "lumped_state_space", "simulation_plant", "zoh_matrices"]


class ContinuousPlant(NamedTuple):
    """Continuous plant ``dx = A x + b_m tau_motor + b_l tau_load``, ``tau = c x``.

    Attributes
    ----------
    A, b_m, b_l, c : numpy.ndarray
        State matrix [1/s], motor- and load-torque input vectors, torque output row [N m per state].
    i_m, i_l : int
        Indices of the motor and load velocities [rad/s] in the state.
    """

    A: np.ndarray
    b_m: np.ndarray
    b_l: np.ndarray
    c: np.ndarray
    i_m: int
    i_l: int


def lumped_state_space(p: SEAParams, load: Load) -> ContinuousPlant:
    """States ``[q_m - q_g, q_g - q_l, dq_m, dq_l]``, the massless gear node eliminated (module docstring).

    Raises
    ------
    ValidationError
        If ``p.d_mg + p.d_gl`` is not positive (the node's velocity is then undefined).
    """
    sd = p.d_mg + p.d_gl
    if sd <= 0.0:
        raise ValidationError("the lumped simulation model needs `plant.d_mg + plant.d_gl > 0`; "
                              "use `simulation.plant_model = 'three_body'`")
    e = np.eye(4)
    dq_g = np.array([p.k_g, -p.k_b, p.d_mg, p.d_gl]) / sd
    tau = p.k_b * e[1] + p.d_gl * (dq_g - e[3])
    ddq_m, ddq_l = (-p.d_m * e[2] - tau) / p.I_m, (tau - load.d_l * e[3]) / load.I_l
    A = np.vstack([e[2] - dq_g, dq_g - e[3], ddq_m, ddq_l])
    return ContinuousPlant(A, e[2] / p.I_m, e[3] / load.I_l, tau, 2, 3)


def simulation_plant(p: SEAParams, spec: SimulationSpec, load: Load) -> ContinuousPlant:
    """The plant of ``spec.plant_model`` at ``load``.

    Raises
    ------
    ValidationError
        If the three-body gear inertia ``spec.I_g`` is not below ``p.I_m`` [kg m^2].
    """
    if spec.plant_model == "lumped":
        return lumped_state_space(p, load)
    if spec.I_g >= p.I_m:
        raise ValidationError(f"`simulation.I_g` must be < I_m = {p.I_m} kg m^2, got {spec.I_g!r}")
    A, B, C, _ = three_body_state_space(p, spec.I_g, load)
    return ContinuousPlant(A, B[:, 0], B[:, 1], C[0], 3, 5)


def _held(A: np.ndarray, b: np.ndarray, h: float, s0: float, s1: float) -> np.ndarray:
    """Effect on ``x(h)`` of a unit input held on ``[s0, s1]``: ``e^{A (h - s1)} Gamma(s1 - s0) b``."""
    from scipy.linalg import expm

    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n] = A, b
    gamma = expm(M * (s1 - s0))[:n, n]
    return expm(A * (h - s1)) @ gamma


def zoh_matrices(plant: ContinuousPlant, spec: SimulationSpec) -> dict[str, np.ndarray]:
    """Exact zero-order-hold matrices over one substep, the command split at the computation delay.

    Returns
    -------
    dict of str to numpy.ndarray
        ``Ad`` (transition over ``h = Ts / substeps``), ``b_tot`` and ``b_load`` (a motor or load
        torque held over the substep), ``b_prev`` and ``b_now`` (the previous and the current
        command, one column per substep), ``c`` (the torque output).
    """
    from scipy.linalg import expm

    m, h, tc = spec.substeps, spec.Ts / spec.substeps, spec.computation_delay_s
    out = {"Ad": expm(plant.A * h), "b_tot": _held(plant.A, plant.b_m, h, 0.0, h),
           "b_load": _held(plant.A, plant.b_l, h, 0.0, h), "c": plant.c}
    prev, now = [], []
    for j in range(m):
        split = min(max(tc - j * h, 0.0), h)  # the previous command acts on [0, split] of substep j
        prev.append(_held(plant.A, plant.b_m, h, 0.0, split) if split > 0.0 else np.zeros(len(plant.c)))
        now.append(_held(plant.A, plant.b_m, h, split, h) if split < h else np.zeros(len(plant.c)))
    out["b_prev"], out["b_now"] = np.column_stack(prev), np.column_stack(now)
    return out
