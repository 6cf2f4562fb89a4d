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
- *Divergence* (here). An unstable loop is not an error but a result: the run stops after the
  chunk in which the torque ``|y|`` first exceeds :data:`DIVERGENCE_FACTOR` times the run's
  input scale (the largest reference, disturbance plus input noise and measurement noise, the
  Coulomb friction torques if on and the viscous torques of the initial velocity; at least 1 N m) or
  a value overflows, and the result says so (``diverged``, ``diverged_at_s``, ``message``). A
  stable loop stays far below: the loaded plant's largest gain from motor to transmitted
  torque is 3.5 (Table 1, I_l = 10 kg m^2), and on the report's 10 N m chirp the optimum, the
  previous design and PD only, each one delay sample short of instability (4, 8, 7 samples),
  peaked at 45-60 N m, a 200th of the bound; one sample more and each diverged (the optimum
  and the previous design exactly where the sampled loop's poles leave the unit circle).
- *Budget* (here). A run whose estimated memory or time (:mod:`seaopt.timedomain.sim_budget`)
  exceeds ``budget`` is refused before anything is allocated.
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
from .sim_budget import DEFAULT_BUDGET, SimulationBudget, compile_cost, require, run_cost
from .sim_controller import ControllerStateSpace as ControllerStateSpace
from .sim_controller import controller_matrices
from .sim_friction import check_tanh
from .sim_plant import simulation_plant, zoh_matrices
from .sim_stepping import CHUNK, OUTPUTS, Progress, UpdateKey, chunk_function, layout, pack, run_chunks
from .simulation_result import SimulationResult as SimulationResult
from .simulation_spec import SimulationSpec as SimulationSpec

__all__ = ["SimulationSpec", "SimulationResult", "ControllerStateSpace", "simulate", "DIVERGENCE_FACTOR",
           "divergence_bound"]

#: a run has diverged once ``|y|`` exceeds this multiple of its input scale (module docstring)
DIVERGENCE_FACTOR = 1e3


def simulate(
    plant: TuningProblem | SEAParams, design: Design | ControllerStateSpace | None, spec: SimulationSpec,
    reference: ArrayLike, *,
    load: Load, seed: int = 0, disturbance: ArrayLike | None = None, filt: QFilter | None = None,
    progress: Progress = None, budget: SimulationBudget | None = DEFAULT_BUDGET,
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
    budget : SimulationBudget or None
        Refuse the run if its estimated memory or time exceeds this (default 2 GiB and 10 min;
        ``None``: no limit).

    Returns
    -------
    SimulationResult
        With ``diverged`` set if the loop diverged (module docstring); not an error.

    Raises
    ------
    ValidationError
        For a sample time at or above ``pi / w_c``, malformed signals and settings, or a run
        over ``budget``.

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
    # compilation is charged even when cached: its memory stays in the cache either way
    require(run_cost(r.size, spec.delay_samples) + compile_cost(spec.delay_samples), budget,
            f"a run of {r.size} samples with a {spec.delay_samples}-sample delay line",
            "shorten the run or reduce `simulation.delay_samples` (or pass a larger `budget`)")
    fn, backend = chunk_function(key, spec.jit)
    z0 = np.zeros(fn.size1_in(0))
    gear = [model.i_m + 1] if spec.plant_model == "three_body" else []  # dq_g follows dq_m
    z0[[model.i_m, model.i_l, *gear]] = spec.initial_velocity
    theta = pack(values, layout(key.n_p, key.n_c, key.substeps))
    start = time.perf_counter()
    P = _inputs(spec, r, d, seed)
    bound = divergence_bound(P[: r.size], spec, params, load)
    Y = run_chunks(fn, z0, theta, P, r.size, progress, bound)  # (n_padded, len(OUTPUTS))
    del P
    cols = {name: Y[: r.size, i].copy() for i, name in enumerate(OUTPUTS)}
    del Y
    t = np.arange(r.size) * spec.Ts
    at, message = _divergence(t, cols, bound, "open loop" if design is None else "closed loop")
    return SimulationResult(t=t, r=r, d=d, **cols, spec=spec, backend=backend,
                            elapsed_s=time.perf_counter() - start, diverged=bool(message), diverged_at_s=at,
                            message=message)


def divergence_bound(inputs: np.ndarray, spec: SimulationSpec, params: SEAParams, load: Load) -> float:
    """Largest ``|y|`` [N m] of a run that has not diverged: :data:`DIVERGENCE_FACTOR` times its input scale.

    Parameters
    ----------
    inputs : numpy.ndarray
        Per-sample inputs ``[r, d + input noise, measurement noise]`` [N m], shape ``(n, 3)``.
    spec : SimulationSpec
        Friction law, load Coulomb friction and initial velocity of the run.
    params : SEAParams
        Motor Coulomb friction ``d_cm`` and viscous friction ``d_m``.
    load : Load
        Viscous friction ``d_l`` of the load.

    Examples
    --------
    >>> from seaopt.loop.model import TABLE1
    >>> inputs = np.column_stack([np.full(3, 10.0), np.zeros(3), np.zeros(3)])
    >>> divergence_bound(inputs, SimulationSpec(), TABLE1, Load(I_l=0.04))  # 1e3 (10 + 3.54) N m
    13540.0
    """
    peaks = np.max(np.abs(inputs), axis=0) if inputs.size else np.zeros(3)
    friction = params.d_cm + spec.load_coulomb if spec.friction != "none" else 0.0
    viscous = (params.d_m + load.d_l) * abs(spec.initial_velocity)  # torques of the initial motion
    return DIVERGENCE_FACTOR * max(float(np.sum(peaks)) + friction + viscous, 1.0)


def _divergence(t: np.ndarray, cols: dict[str, np.ndarray], bound: float, loop: str) -> tuple[float, str]:
    """Time [s] of the first sample beyond ``bound`` or not finite, and a message (NaN and ``""``: none)."""
    y = cols["y"]
    finite = np.logical_and.reduce([np.isfinite(v) for v in cols.values()])
    bad = np.flatnonzero(~(np.abs(y) <= bound) | ~finite)
    if bad.size == 0:
        return math.nan, ""
    k = int(bad[0])
    what = (f"|y| = {abs(y[k]):.3g} N m exceeds {bound:.3g} N m ({DIVERGENCE_FACTOR:g} x the input scale)"
            if finite[k] else "a signal is no longer finite")
    return float(t[k]), f"the {loop} diverged at t = {t[k]:.4g} s: {what}"


def _inputs(spec: SimulationSpec, r: np.ndarray, d: np.ndarray, seed: int) -> np.ndarray:
    """Per-sample inputs ``[r, d + input noise, measurement noise]``, shape ``(n_padded, 3)``."""
    n = r.size
    rng = np.random.default_rng(seed)
    w = rng.standard_normal(n) * math.sqrt(spec.input_noise_var)  # drawn first, whatever the variances
    v = rng.standard_normal(n) * math.sqrt(spec.measurement_noise_var)
    P = np.zeros((-(-n // CHUNK) * CHUNK, 3))  # C order: (n, 3) rows are CasADi's (3, n) columns
    P[:n, 0], P[:n, 1], P[:n, 2] = r, d + w, v
    return P
