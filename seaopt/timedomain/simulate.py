"""Time-domain simulation of the sampled PD + DOB torque loop on the continuous SEA (report section VI).

The discrete controller of :func:`seaopt.timedomain.discretize.discretize` runs at the sample time ``Ts``
against the continuous plant; :func:`simulate` returns a :class:`SimulationResult`. Choices
(SI units; the report's Simulink model with the Compliant Joint Toolbox is not available):

- *Plant.* ``"lumped"`` (default): rotor + gear inertia ``I_m`` on ``q_m``, a massless gear
  node ``q_g`` between the gearbox (``k_g``, ``d_mg``) and the torque sensor (``k_b``,
  ``d_gl``), the load ``I_l``, ``d_l`` on ``q_l``. The node's torque balance
  ``k_g (q_m - q_g) + d_mg (dq_m - dq_g) = k_b (q_g - q_l) + d_gl (dq_g - dq_l)`` gives
  ``dq_g = (k_g x_1 - k_b x_2 + d_mg dq_m + d_gl dq_l) / (d_mg + d_gl)`` with the deflections
  ``x_1 = q_m - q_g``, ``x_2 = q_g - q_l``; the states are ``[x_1, x_2, dq_m, dq_l]`` (no
  absolute position: a free chain's position changes no torque), the output
  ``tau = k_b x_2 + d_gl (dq_g - dq_l)``. Its ``tau_m -> tau`` map is the loaded plant
  ``P`` of formulation.md section 1 (tested). Needs ``d_mg + d_gl > 0``. ``"three_body"``:
  :func:`seaopt.loop.model.three_body_state_space` with gear inertia ``I_g > 0`` split off ``I_m``.
- *Integration.* The linear plant is discretised exactly (matrix exponential, zero-order
  hold) over ``Ts / substeps``; the nonlinear torques (friction, saturated command) and the
  noise are inputs held over each (sub)step. The command, its saturation and the noise are
  constant over a sample anyway, so without friction the run is exact (to rounding) for the
  sampled loop; friction is the only approximation, first order in the substep.
- *Friction* on the motor velocity, ``d_cm`` from the plant (report: 3.54 N m), optionally on
  the load (``load_coulomb``). ``"coulomb"`` (default) is the exact set-valued law solved
  implicitly per substep (Moreau time stepping): the friction torque ``f``, held over the
  substep, makes the end velocity zero if that needs ``|f| <= d_cm`` (stick) and is
  ``-d_cm sign`` otherwise (slip): ``f = clip(-v_free / g, -d_cm, d_cm)``, ``v_free`` the end
  velocity without friction, ``g`` its gain from ``f``. No regularisation, unconditionally
  stable, genuine stiction. Motor and load friction are coupled only through the springs
  (coupling ratio ``g_ml g_lm / (g_mm g_ll)`` ~ 3e-7 for Table 1 at 4 kHz), so two
  Gauss-Seidel sweeps solve the pair to rounding. ``"tanh"``: ``-d_cm tanh(v / v_eps)`` at the substep's
  start (explicit; ``v_eps`` is checked against the stability limit ``d_cm g / v_eps <= 1``).
- *Noise.* Discrete white Gaussian sequences, one value per sample held over it: input noise
  added to the motor torque (report: variance 0.021 N^2 m^2), measurement noise on the
  measured torque (report: 1e-10). The variance is per sample, as the report states it
  (its spectral density therefore scales with ``Ts``). Drawn from
  ``numpy.random.default_rng(seed)``: the same seed gives the same run.
- *Timing.* At ``t_k`` the torque is measured (``y_m = y + n``), the controller output ``u_k``
  computed and pushed into a delay line of ``delay_samples`` samples; the plant receives
  ``clip(u_{k-n}, +-torque_limit)`` from ``t_k + computation_delay_s`` on (before that, the
  previous command), exactly integrated. The input disturbance and input noise are torques on
  the motor and bypass the limiter; ``tau_m`` reports the saturated command only.
- *Speed.* The per-sample update (plant, friction, limiter, controller, delay line) is one
  CasADi function with every matrix a parameter, ``mapaccum``-ed over chunks of 5,000
  samples, compiled once per loop structure (sizes, delay, substeps, friction law) by gcc
  (``jit``), cached for the process, and evaluated on numpy buffers (``Function.buffer``:
  CasADi's generic argument conversion costs ~0.1 us per number, more than the stepping).
  There is no per-sample Python loop, and no separate linear path is needed. Measured on the
  2-core development machine, the report's 800,000-sample chirp with noise and friction:
  0.33 s of stepping plus a one-off 0.6 s compilation; the CasADi VM (``jit=False``, or the
  fall-back when compiling fails) 1.4 s.
"""

from __future__ import annotations

import functools
import math
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal, NamedTuple

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike
from scipy.linalg import expm

from ..errors import SeaoptError, ValidationError
from ..loop.controller import BUTTERWORTH2, Design, QFilter
from ..loop.model import (
    Load,
    SEAParams,
    check_nonnegative,
    check_positive,
    lumped_actuator,
    three_body_state_space,
)
from ..loop.responses import LoopSpec
from ..problem import TuningProblem
from .discretize import DEFAULT_TS, METHODS, check_sample_time, discretize
from .signals import as_signal

__all__ = ["SimulationSpec", "SimulationResult", "ControllerStateSpace", "simulate"]

_CHUNK = 5000  # samples per compiled call: larger chunks compile slower and run no faster
_SWEEPS = 2  # Gauss-Seidel sweeps over the (motor, load) friction pair
_OUTPUTS = ("y", "y_m", "u", "tau_m", "friction", "dq_m", "dq_l")
_PROGRESS_AFTER_S = 2.0  # automatic progress lines once a run has taken this long
_JIT_OPTIONS: dict[str, Any] = {"flags": ["-O2"], "verbose": False}  # CasADi's shell compiler (gcc)
Progress = bool | Callable[[int, int], None] | None


@dataclass(frozen=True, kw_only=True)
class SimulationSpec:
    """How to simulate: sample time, plant model, friction, noise, limiter, delays (module docstring).

    Parameters
    ----------
    Ts : float
        Sample time of controller and plant update [s]; must be < ``pi / w_c``.
    method : str
        Controller discretisation, one of :data:`seaopt.timedomain.discretize.METHODS`.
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
        Loop delay in samples, >= 0.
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


class _Plant(NamedTuple):
    """Continuous plant ``dx = A x + b_m tau_motor + b_l tau_load``, ``tau = c x``."""

    A: np.ndarray
    b_m: np.ndarray
    b_l: np.ndarray
    c: np.ndarray
    i_m: int  # index of the motor velocity
    i_l: int  # index of the load velocity


def _lumped_plant(p: SEAParams, load: Load) -> _Plant:
    """States ``[q_m - q_g, q_g - q_l, dq_m, dq_l]`` with the massless gear node eliminated."""
    sd = p.d_mg + p.d_gl
    if sd <= 0.0:
        raise ValidationError("the lumped simulation model needs `plant.d_mg + plant.d_gl > 0`; "
                              "use `simulation.plant_model = 'three_body'`")
    e = np.eye(4)
    dq_g = np.array([p.k_g, -p.k_b, p.d_mg, p.d_gl]) / sd
    tau = p.k_b * e[1] + p.d_gl * (dq_g - e[3])
    ddq_m, ddq_l = (-p.d_m * e[2] - tau) / p.I_m, (tau - load.d_l * e[3]) / load.I_l
    A = np.vstack([e[2] - dq_g, dq_g - e[3], ddq_m, ddq_l])
    return _Plant(A, e[2] / p.I_m, e[3] / load.I_l, tau, 2, 3)


def _plant(p: SEAParams, spec: SimulationSpec, load: Load) -> _Plant:
    if spec.plant_model == "lumped":
        return _lumped_plant(p, load)
    if spec.I_g >= p.I_m:
        raise ValidationError(f"`simulation.I_g` must be < I_m = {p.I_m} kg m^2, got {spec.I_g!r}")
    A, B, C, _ = three_body_state_space(p, spec.I_g, load)
    return _Plant(A, B[:, 0], B[:, 1], C[0], 3, 5)


def _held(A: np.ndarray, b: np.ndarray, h: float, s0: float, s1: float) -> np.ndarray:
    """Effect on ``x(h)`` of a unit input held on ``[s0, s1]``: ``e^{A (h - s1)} Gamma(s1 - s0) b``."""
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n] = A, b
    gamma = expm(M * (s1 - s0))[:n, n]
    return expm(A * (h - s1)) @ gamma


def _discrete_plant(plant: _Plant, spec: SimulationSpec) -> dict[str, np.ndarray]:
    """Exact zero-order-hold matrices over one substep, the command split at the computation delay."""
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


def _layout(n_p: int, n_c: int, m: int) -> tuple[tuple[str, int, int], ...]:
    """Names and shapes of the parameter vector of the update function."""
    return (("Ad", n_p, n_p), ("b_tot", n_p, 1), ("b_load", n_p, 1), ("b_prev", n_p, m), ("b_now", n_p, m),
            ("c", 1, n_p), ("Ac", n_c, n_c), ("Bc", n_c, 2), ("Cc", 1, n_c), ("Dc", 1, 2), ("scalars", 4, 1))


def _pack(values: dict[str, np.ndarray], layout: tuple[tuple[str, int, int], ...]) -> np.ndarray:
    return np.concatenate([np.asarray(values[k], float).reshape(r, c, order="F").ravel(order="F")
                           for k, r, c in layout])


def _unpack(theta: ca.SX, layout: tuple[tuple[str, int, int], ...]) -> dict[str, ca.SX]:
    out, k = {}, 0
    for name, r, c in layout:
        out[name] = ca.reshape(theta[k : k + r * c], r, c)
        k += r * c
    return out


class _Key(NamedTuple):
    """Structure of the update function (everything but the numbers): sizes, indices, friction law."""

    n_p: int
    i_m: int
    i_l: int
    n_c: int
    n_delay: int
    substeps: int
    friction: str


def _friction(key: _Key, th: dict[str, ca.SX], x: ca.SX, x_free: ca.SX) -> tuple[Any, Any]:
    """Motor and load friction torques over a substep (module docstring)."""
    d_m, d_l, v_eps = th["scalars"][0], th["scalars"][1], th["scalars"][3]
    if key.friction == "none":
        return 0.0, 0.0
    if key.friction == "tanh":
        return -d_m * ca.tanh(x[key.i_m] / v_eps), -d_l * ca.tanh(x[key.i_l] / v_eps)
    b_m, b_l = th["b_tot"], th["b_load"]
    f_m, f_l = 0.0, 0.0
    for _ in range(_SWEEPS):
        f_m = _clip(-(x_free[key.i_m] + b_l[key.i_m] * f_l) / b_m[key.i_m], d_m)
        f_l = _clip(-(x_free[key.i_l] + b_m[key.i_l] * f_m) / b_l[key.i_l], d_l)
    return f_m, f_l


def _clip(v: Any, limit: Any) -> Any:
    return ca.fmin(ca.fmax(v, -limit), limit)


def _update(key: _Key) -> ca.Function:
    """One sample ``(z, [r, tau_dist, n], theta) -> (z_next, outputs)``, outputs :data:`_OUTPUTS`."""
    layout = _layout(key.n_p, key.n_c, key.substeps)
    z = ca.SX.sym("z", key.n_p + key.n_c + key.n_delay + 1)
    p = ca.SX.sym("p", 3)
    theta = ca.SX.sym("theta", sum(r * c for _, r, c in layout))
    th = _unpack(theta, layout)
    x, xc = z[: key.n_p], z[key.n_p : key.n_p + key.n_c]
    n_x = key.n_p + key.n_c  # the delay line follows plant and controller states (slices of z stay columns)
    buf, a_prev = z[n_x : n_x + key.n_delay], z[-1]
    y = ca.mtimes(th["c"], x)
    v = ca.vertcat(p[0], y + p[2])
    u = ca.mtimes(th["Cc"], xc) + ca.mtimes(th["Dc"], v)
    a = _clip(buf[-1] if key.n_delay else u, th["scalars"][2])
    f_sum: Any = 0.0
    for j in range(key.substeps):
        held = th["b_tot"] * p[1] + th["b_prev"][:, j] * a_prev + th["b_now"][:, j] * a
        x_free = ca.mtimes(th["Ad"], x) + held
        f_m, f_l = _friction(key, th, x, x_free)
        x = x_free + th["b_tot"] * f_m + th["b_load"] * f_l
        f_sum = f_sum + f_m
    line = [u, z[n_x : n_x + key.n_delay - 1]] if key.n_delay else []  # the delay line shifted by one
    z_next = ca.vertcat(x, ca.mtimes(th["Ac"], xc) + ca.mtimes(th["Bc"], v), *line, a)
    outputs = ca.vertcat(y, v[1], u, a, f_sum / key.substeps, z[key.i_m], z[key.i_l])
    return ca.Function("sea_update", [z, p, theta], [z_next, outputs])


@functools.lru_cache(maxsize=32)
def _chunk_function(key: _Key, jit: bool | None) -> tuple[ca.Function, str]:
    """The update ``mapaccum``-ed over :data:`_CHUNK` samples, compiled if possible; cached per structure."""
    F = _update(key)
    z0, theta = ca.MX.sym("z0", F.size1_in(0)), ca.MX.sym("theta", F.size1_in(2))
    P = ca.MX.sym("P", 3, _CHUNK)
    Z, Y = F.mapaccum("sea_chunk", _CHUNK)(z0, P, theta)
    args, res = [z0, P, theta], [Z[:, -1], Y]
    if jit is False:
        return ca.Function("sea_sim", args, res), "casadi-vm"
    # the shared object is loaded when the Function is built; the sources are removed here, not by CasADi
    with tempfile.TemporaryDirectory(prefix="seaopt_jit_", ignore_cleanup_errors=True) as tmp:
        opts: dict[str, Any] = {"jit": True, "compiler": "shell", "jit_cleanup": False,
                                "jit_options": {**_JIT_OPTIONS, "cleanup": False, "directory": tmp + "/"}}
        try:
            return ca.Function("sea_sim", args, res, opts), "casadi-jit"
        except RuntimeError as err:
            if jit:
                raise SeaoptError(f"compiling the simulation failed (`simulation.jit`): {err}") from err
    return ca.Function("sea_sim", args, res), "casadi-vm"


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


def _controller(
    p: SEAParams, design: Design | ControllerStateSpace | None, spec: SimulationSpec, filt: QFilter
) -> dict[str, np.ndarray]:
    """Discrete controller matrices; without a design, the open loop ``u = r``."""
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


def _inputs(spec: SimulationSpec, r: np.ndarray, d: np.ndarray, seed: int) -> np.ndarray:
    """Per-sample inputs ``[r, d + input noise, measurement noise]``, shape ``(n_padded, 3)``."""
    n = r.size
    rng = np.random.default_rng(seed)
    w = rng.standard_normal(n) * math.sqrt(spec.input_noise_var)  # drawn first, whatever the variances
    v = rng.standard_normal(n) * math.sqrt(spec.measurement_noise_var)
    P = np.zeros((-(-n // _CHUNK) * _CHUNK, 3))  # C order: (n, 3) rows are CasADi's (3, n) columns
    P[:n, 0], P[:n, 1], P[:n, 2] = r, d + w, v
    return P


def _run(
    fn: ca.Function, z0: np.ndarray, theta: np.ndarray, P: np.ndarray, n: int, progress: Progress
) -> np.ndarray:
    """Evaluate chunk after chunk on numpy buffers, the final state carried over; ``(n_padded, 7)``."""
    Y = np.zeros((P.shape[0], len(_OUTPUTS)))
    zin, zout = z0.copy(), np.zeros_like(z0)
    buf, evaluate = fn.buffer()
    bind: Any = buf  # CasADi's stubs miss the one-argument memoryview form of set_arg/set_res
    bind.set_arg(0, _view(zin))
    bind.set_arg(2, _view(theta))
    bind.set_res(0, _view(zout))
    start, n_chunks, reported = time.perf_counter(), P.shape[0] // _CHUNK, -1
    for k in range(n_chunks):
        bind.set_arg(1, _view(P[k * _CHUNK : (k + 1) * _CHUNK]))
        bind.set_res(1, _view(Y[k * _CHUNK : (k + 1) * _CHUNK]))
        evaluate()
        if buf.ret() != 0:
            raise SeaoptError(f"the simulation update failed in chunk {k} (CasADi return code {buf.ret()})")
        zin[:] = zout
        reported = _report(progress, min((k + 1) * _CHUNK, n), n, time.perf_counter() - start, reported)
    return Y


def _view(a: np.ndarray) -> memoryview:
    """Flat view of a C-contiguous block (its rows are the columns CasADi expects)."""
    return memoryview(a.reshape(-1))  # type: ignore[arg-type]


def _report(progress: Progress, done: int, total: int, elapsed: float, reported: int) -> int:
    """Progress callback, or a line on stderr every 10 % (always with ``True``, after 2 s with ``None``)."""
    if callable(progress):
        progress(done, total)
        return reported
    decile = 10 * done // total
    if progress is False or decile == reported or (progress is None and elapsed < _PROGRESS_AFTER_S):
        return reported
    msg = f"seaopt.timedomain.simulate: {100 * done // total:3d} % ({done}/{total} samples, {elapsed:.1f} s)"
    print(msg, file=sys.stderr)
    return decile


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
    ctrl = _controller(params, design, spec, filt)
    model = _plant(params, spec, load)
    values = {**_discrete_plant(model, spec), **ctrl,
              "scalars": np.array([params.d_cm, spec.load_coulomb, spec.torque_limit, spec.v_eps])}
    _check_tanh(spec, values["b_tot"][model.i_m], params.d_cm, spec.load_coulomb, values["b_load"][model.i_l])
    key = _Key(len(model.c), model.i_m, model.i_l, ctrl["Ac"].shape[0], spec.delay_samples, spec.substeps,
               spec.friction)
    fn, backend = _chunk_function(key, spec.jit)
    z0 = np.zeros(fn.size1_in(0))
    gear = [model.i_m + 1] if spec.plant_model == "three_body" else []  # dq_g follows dq_m
    z0[[model.i_m, model.i_l, *gear]] = spec.initial_velocity
    theta = _pack(values, _layout(key.n_p, key.n_c, key.substeps))
    start = time.perf_counter()
    Y = _run(fn, z0, theta, _inputs(spec, r, d, seed), r.size, progress)  # (n_padded, len(_OUTPUTS))
    cols = {name: Y[: r.size, i].copy() for i, name in enumerate(_OUTPUTS)}
    return SimulationResult(t=np.arange(r.size) * spec.Ts, r=r, d=d, **cols, spec=spec, backend=backend,
                            elapsed_s=time.perf_counter() - start)


def _check_tanh(spec: SimulationSpec, g_m: float, d_cm: float, d_cl: float, g_l: float) -> None:
    """The explicit ``tanh`` law is stable only if its slope times the substep gain stays below 1."""
    need = max(d_cm * g_m, d_cl * g_l)
    if spec.friction == "tanh" and spec.v_eps < need:
        raise ValidationError(
            f"`simulation.v_eps` must be >= {need:.3g} rad/s for the explicit tanh friction at this Ts and "
            f"substeps (raise `simulation.substeps` or use friction = 'coulomb'), got {spec.v_eps!r}"
        )
