"""Time-domain simulation of the sampled PD + DOB torque loop on the continuous SEA (report section VI).

The discrete controller of :func:`seaopt.timedomain.discretize.discretize` runs at the sample time ``Ts``
against the continuous plant; :func:`simulate` returns a :class:`SimulationResult`. Choices
(SI units; the report's Simulink model with the Compliant Joint Toolbox is not available),
each described where it is implemented:

- *Settings* - :class:`SimulationSpec` (:mod:`seaopt.timedomain.simulation_spec`); the result,
  :class:`SimulationResult` (:mod:`seaopt.timedomain.simulation_result`).
- *Plant* - ``"lumped"`` (default, a massless gear node) or ``"three_body"`` (a gear inertia),
  discretised exactly with a zero-order hold per substep: :mod:`seaopt.timedomain.sim_plant`.
- *Friction* - the exact set-valued Coulomb law solved implicitly per substep (default), its
  explicit ``tanh`` smoothing, or none: :mod:`seaopt.timedomain.sim_friction`. Friction is the
  only approximation; without it the run is exact (to rounding) for the sampled loop.
- *Controller* - a :class:`~seaopt.loop.controller.Design` discretised by ``spec.method``, any
  discrete :class:`ControllerStateSpace`, or the open loop: :mod:`seaopt.timedomain.sim_controller`.
- *Timing and speed* - measurement, delay line, limiter and computation delay, in one compiled
  CasADi update ``mapaccum``-ed over chunks of samples: :mod:`seaopt.timedomain.sim_stepping`.
- *Noise* (here). Discrete white Gaussian sequences, one value per sample held over it: input noise
  added to the motor torque (report: variance 0.021 N^2 m^2), measurement noise on the
  measured torque (report: 1e-10). The variance is per sample, as the report states it
  (its spectral density therefore scales with ``Ts``). Drawn from
  ``numpy.random.default_rng(seed)``: the same seed gives the same run.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numpy.typing import ArrayLike

from ..loop.controller import BUTTERWORTH2, Design, QFilter
from ..loop.model import Load, SEAParams
from ..problem import TuningProblem
from .signals import as_signal
from .sim_controller import ControllerStateSpace as ControllerStateSpace
from .sim_controller import controller_matrices
from .sim_friction import check_tanh
from .sim_plant import simulation_plant, zoh_matrices
from .sim_stepping import CHUNK, OUTPUTS, Progress, UpdateKey, chunk_function, layout, pack, run_chunks
from .simulation_result import SimulationResult as SimulationResult
from .simulation_spec import SimulationSpec as SimulationSpec

__all__ = ["SimulationSpec", "SimulationResult", "ControllerStateSpace", "simulate"]


def simulate(
    plant: TuningProblem | SEAParams, design: Design | ControllerStateSpace | None, spec: SimulationSpec,
    reference: ArrayLike, *,
    load: Load, seed: int = 0, disturbance: ArrayLike | None = None, filt: QFilter | None = None,
    progress: Progress = None,
) -> SimulationResult:
    """Simulate the sampled torque loop on the continuous SEA (module docstring for the model).

    Parameters
    ----------
    plant : TuningProblem or SEAParams
        The plant parameters (a problem also supplies the DOB filter shape; its continuous
        ``loop_delay_s`` is not used: give delays in ``spec``).
    design : Design, ControllerStateSpace or None
        Controller tunables (discretised by ``spec.method``), a general discrete controller at
        ``spec.Ts`` (``spec.method`` unused), or ``None``: open loop with the reference as
        motor-torque command.
    spec : SimulationSpec
        Sample time, plant model, friction, noise, limiter and delays.
    reference : array_like
        Reference torque ``r(t_k)`` [N m] at ``t_k = k spec.Ts``, shape ``(n,)``, ``n >= 2``.
    load : Load
        Load inertia and viscous friction of this run.
    seed : int
        Seed of ``numpy.random.default_rng`` for both noise sequences.
    disturbance : array_like, optional
        Input disturbance torque on the motor [N m], shape ``(n,)`` (default none).
    filt : QFilter, optional
        DOB filter shape; default the problem's, else :data:`seaopt.loop.controller.BUTTERWORTH2`.
    progress : bool, callable or None
        Progress lines on stderr (``True``; ``None``: only once a run has taken 2 s; ``False``:
        never), or a callback ``progress(samples_done, samples_total)`` after each chunk.

    Returns
    -------
    SimulationResult

    Raises
    ------
    ValidationError
        For a sample time at or above ``pi / w_c``, or malformed signals and settings.

    Examples
    --------
    >>> from seaopt.loop.model import TABLE1
    >>> from seaopt.timedomain.signals import step, time_grid
    >>> spec = SimulationSpec(friction="none", input_noise_var=0.0, measurement_noise_var=0.0)
    >>> t = time_grid(0.3, spec.Ts)
    >>> res = simulate(TABLE1, Design(Kp=4.6234, Kd=0.02377, wc=542.25), spec, step(t), load=Load(I_l=0.04))
    >>> round(float(res.y[-1]), 3)  # a free load: the loaded DC gain H_ry(0) is below 1
    0.975
    """
    params = plant.plant if isinstance(plant, TuningProblem) else plant
    if filt is None:
        filt = plant.filt if isinstance(plant, TuningProblem) else BUTTERWORTH2
    r = as_signal("reference", reference)
    d = np.zeros_like(r) if disturbance is None else as_signal("disturbance", disturbance, r.size)
    ctrl = controller_matrices(params, design, spec, filt)
    model = simulation_plant(params, spec, load)
    values = {**zoh_matrices(model, spec), **ctrl,
              "scalars": np.array([params.d_cm, spec.load_coulomb, spec.torque_limit, spec.v_eps])}
    check_tanh(spec, values["b_tot"][model.i_m], params.d_cm, spec.load_coulomb, values["b_load"][model.i_l])
    key = UpdateKey(len(model.c), model.i_m, model.i_l, ctrl["Ac"].shape[0], spec.delay_samples,
                    spec.substeps, spec.friction)
    fn, backend = chunk_function(key, spec.jit)
    z0 = np.zeros(fn.size1_in(0))
    gear = [model.i_m + 1] if spec.plant_model == "three_body" else []  # dq_g follows dq_m
    z0[[model.i_m, model.i_l, *gear]] = spec.initial_velocity
    theta = pack(values, layout(key.n_p, key.n_c, key.substeps))
    start = time.perf_counter()
    Y = run_chunks(fn, z0, theta, _inputs(spec, r, d, seed), r.size, progress)  # (n_padded, len(OUTPUTS))
    cols = {name: Y[: r.size, i].copy() for i, name in enumerate(OUTPUTS)}
    return SimulationResult(t=np.arange(r.size) * spec.Ts, r=r, d=d, **cols, spec=spec, backend=backend,
                            elapsed_s=time.perf_counter() - start)


def _inputs(spec: SimulationSpec, r: np.ndarray, d: np.ndarray, seed: int) -> np.ndarray:
    """Per-sample inputs ``[r, d + input noise, measurement noise]``, shape ``(n_padded, 3)``."""
    n = r.size
    rng = np.random.default_rng(seed)
    w = rng.standard_normal(n) * math.sqrt(spec.input_noise_var)  # drawn first, whatever the variances
    v = rng.standard_normal(n) * math.sqrt(spec.measurement_noise_var)
    P = np.zeros((-(-n // CHUNK) * CHUNK, 3))  # C order: (n, 3) rows are CasADi's (3, n) columns
    P[:n, 0], P[:n, 1], P[:n, 2] = r, d + w, v
    return P
