"""The report's mu-synthesis controller, designed by D-K iteration and checked the way seaopt checks designs.

:func:`dk_study` runs :func:`seaopt.robust.dk_plant.sea_dk` and then, before anything is called robust:

- *exact scenario check* over sampled loads: delay-free closed-loop poles of the loaded plant with the
  controller (state space, no Pade), and the delay margin of the loop gain ``L = -K_y P`` (broken at the
  plant input; :func:`seaopt.loop.metrics.margins`). With the loop delay ``T`` the loop is stable exactly when
  the delay-free loop is and ``DM > T`` (the argument of :func:`seaopt.loop.metrics.stability`: ``L`` is
  strictly
  proper). The mu value is computed with a Pade approximation and a covering weight; this check uses neither.
- *frequency content*: the controller's fastest pole against the Nyquist frequency ``pi / Ts``, the
  frequency where ``|K_y|`` peaks, and the effort ``|u / r|`` of the nominal and loaded loops, beside the
  previous H-infinity DOB design, the seaopt optimum (if given) and PD only;
- *discrete behaviour*: the controller discretised at ``Ts`` (Tustin and zoh) with the exact zoh plant;
  the spectral radius of the sampled closed loop without and with a one-sample loop delay; then
  the
  nonlinear simulation (:func:`seaopt.timedomain.simulate.simulate`, friction, noise, limiter and delay
  on and off).

An optional ``progress`` callback receives a line per D-K iteration and per check as the study runs;
the study returns data only. Everything is in SI units; frequencies in rad/s.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import control as ct
import numpy as np
from scipy.signal import cont2discrete

from ..loop.controller import BUTTERWORTH2, NO_DOB, Design
from ..loop.metrics import MetricGrid, margins
from ..loop.model import Load, SEAParams, loaded_plant, log_spaced_loads, lumped_actuator
from ..loop.responses import LoopSpec, frequency_response
from ..loop.sampled import db
from ..loop.systems import realise, state_space_response
from ..problem import TuningProblem
from ..references import PREVIOUS_DESIGN
from ..timedomain.discretize import DEFAULT_TS, controller_response
from ..timedomain.signals import step, time_grid
from ..timedomain.simulate import ControllerStateSpace, SimulationSpec, simulate
from .dk import DKResult
from .dk_plant import DKWeights, Uncertainty, sea_dk

__all__ = ["ScenarioCheck", "DiscreteCheck", "SimulationCheck", "DKStudy", "dk_study", "controller_channels",
           "discrete_controller"]

_OMEGA = np.logspace(0, 5, 501)  # analysis grid [rad/s]
_DIVERGED = 1e3  # |y| [N m] beyond which a run (reference 1 N m) counts as unstable


@dataclass(frozen=True)
class ScenarioCheck:
    """Exact check of one load: delay-free poles, margins, and the verdict with the loop delay.

    Attributes
    ----------
    I_l : float
        Load inertia [kg m^2] (``nan``: the nominal, load-locked plant).
    spectral_abscissa : float
        Largest real part of the delay-free closed-loop poles [rad/s].
    delay_margin_s, phase_margin_deg, crossover : float
        Smallest delay margin [s] and phase margin [deg] over the gain crossovers, and the crossover
        frequency of the smallest delay margin [rad/s] (``inf``/``nan`` without crossover).
    stable : bool
        Stable with the loop delay ``T``: delay-free stable and ``delay_margin_s > T``.
    effort_peak_db : float
        ``max |u / r|`` [dB] on the analysis grid.
    """

    I_l: float
    spectral_abscissa: float
    delay_margin_s: float
    phase_margin_deg: float
    crossover: float
    stable: bool
    effort_peak_db: float


@dataclass(frozen=True)
class DiscreteCheck:
    """Spectral radius of the sampled loop (exact zoh plant, discretised controller, ``n`` samples delay)."""

    method: str
    delay_samples: int
    I_l: float
    spectral_radius: float


@dataclass(frozen=True)
class SimulationCheck:
    """One nonlinear simulation of a 1 N m reference step on the smallest load.

    Attributes
    ----------
    label : str
        Which effects are on.
    delay_samples : int
        Loop delay [samples].
    bounded : bool
        Finite, and ``|y| < 1e3`` N m throughout.
    y_max, u_max : float
        Largest ``|y|`` and ``|u|`` [N m].
    saturation_duty : float
        Fraction of samples with the command at the limiter [-].
    final_error : float
        Mean ``r - y`` over the last 10 % of the run [N m] (``nan`` if not bounded).
    """

    label: str
    delay_samples: int
    bounded: bool
    y_max: float
    u_max: float
    saturation_duty: float
    final_error: float


@dataclass(frozen=True, kw_only=True, eq=False)
class DKStudy:
    """Result of :func:`dk_study`; ``responses`` holds the curves for :func:`seaopt.plots.dk.dk_figures`.

    Data only: its text is :func:`seaopt.report.dk.dk_study_markdown`.
    """

    dk: DKResult
    weights: DKWeights
    loop_delay_s: float
    Ts: float
    scenarios: tuple[ScenarioCheck, ...]
    robust: bool
    controller_order: int
    fastest_pole_rad_s: float
    nyquist_rad_s: float
    k_y_peak_rad_s: float
    k_y_peak_db: float
    k_y_nyquist_db: float
    effort_peaks_db: dict[str, float]
    discretisation_lag_s: dict[str, float]
    discrete: tuple[DiscreteCheck, ...]
    simulations: tuple[SimulationCheck, ...]
    omega: np.ndarray = field(repr=False)
    responses: dict[str, np.ndarray] = field(repr=False)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (no curves)."""
        keys = ("loop_delay_s", "Ts", "robust", "controller_order", "fastest_pole_rad_s", "nyquist_rad_s",
                "k_y_peak_rad_s", "k_y_peak_db", "k_y_nyquist_db", "discretisation_lag_s")
        return {"dk": self.dk.to_dict(), "weights": asdict(self.weights),
                **{k: getattr(self, k) for k in keys}, "effort_peaks_db": dict(self.effort_peaks_db),
                "scenarios": [asdict(c) for c in self.scenarios],
                "discrete": [asdict(d) for d in self.discrete],
                "simulations": [asdict(s) for s in self.simulations]}


# ------------------------------------------------------------------ continuous analysis
def _plant_ss(plant: SEAParams, load: Load | None) -> ct.StateSpace:
    act = lumped_actuator(plant)
    num, den = (act.torque_num, act.den) if load is None else loaded_plant(act, load.I_l, load.d_l)
    return realise([list(num)], list(den), ["u"], "y")


def _closed_loop_a(P: ct.StateSpace, K: ct.StateSpace) -> np.ndarray:
    """``A`` of ``u = K [r; y]``, ``y = P u`` (``P`` strictly proper)."""
    Ap, Bp, Cp = (np.asarray(M, dtype=float) for M in (P.A, P.B, P.C))
    Ak, Bk, Ck, Dk = (np.asarray(M, dtype=float) for M in (K.A, K.B, K.C, K.D))
    return np.block([[Ap + Bp @ Dk[:, 1:2] @ Cp, Bp @ Ck], [Bk[:, 1:2] @ Cp, Ak]])


def controller_channels(K: ct.StateSpace, omega: np.ndarray) -> np.ndarray:
    """``K_r = u / r`` and ``K_y = u / y_m`` at ``j omega`` [rad/s], shape ``(2, n_omega)``."""
    return state_space_response(K, 1j * np.asarray(omega, dtype=float))[:, 0, :].T


def _scenario(plant: SEAParams, K: ct.StateSpace, load: Load | None, delay: float) -> ScenarioCheck:
    P = _plant_ss(plant, load)
    abscissa = float(np.max(np.linalg.eigvals(_closed_loop_a(P, K)).real))

    def loop(omega: np.ndarray | float) -> np.ndarray:
        w = np.atleast_1d(np.asarray(omega, dtype=float))  # margins refine at one float at a time
        return -controller_channels(K, w)[1] * state_space_response(P, 1j * w)[:, 0, 0]

    cross, _ = margins(loop, MetricGrid(omega_min=1e-2, omega_max=1e6, per_decade=100).omega())
    worst = min(cross, key=lambda c: c.dm_s, default=None)
    kr, ky = controller_channels(K, _OMEGA)
    effort = np.abs(kr / (1.0 - ky * state_space_response(P, 1j * _OMEGA)[:, 0, 0]))
    dm = math.inf if worst is None else worst.dm_s
    return ScenarioCheck(
        I_l=math.nan if load is None else load.I_l, spectral_abscissa=abscissa, delay_margin_s=dm,
        phase_margin_deg=min((c.pm_deg for c in cross), default=math.inf),
        crossover=math.nan if worst is None else worst.omega, stable=bool(abscissa < 0.0 and dm > delay),
        effort_peak_db=float(db(effort.max())))


def _design_curves(plant: SEAParams, designs: dict[str, Design | None], omega: np.ndarray,
                   ) -> dict[str, np.ndarray]:
    """Controller channels and nominal ``|u / r|`` of the PD + DOB designs (``None``: PD only)."""
    act = lumped_actuator(plant)
    out: dict[str, np.ndarray] = {}
    for name, d in designs.items():
        design = d if d is not None else PREVIOUS_DESIGN
        spec = LoopSpec(act, act, BUTTERWORTH2 if d is not None else NO_DOB)
        out[f"K:{name}"] = controller_response(spec, design, omega, math.inf)
        out[f"u/r:{name}"] = frequency_response(spec, "H_ru", design, omega)
    return out


# ------------------------------------------------------------------ sampled loop
def discrete_controller(K: ct.StateSpace, Ts: float, method: str = "tustin") -> ControllerStateSpace:
    """``K`` discretised at ``Ts`` [s] by scipy's ``bilinear`` (``"tustin"``) or ``"zoh"``."""
    Ad, Bd, Cd, Dd, _ = cont2discrete((K.A, K.B, K.C, K.D), Ts, "bilinear" if method == "tustin" else method)
    return ControllerStateSpace(Ac=Ad, Bc=Bd, Cc=Cd, Dc=Dd, Ts=Ts)


def _sampled_radius(plant: SEAParams, load: Load, C: ControllerStateSpace, n_delay: int) -> float:
    """Spectral radius of zoh plant + controller + ``n_delay`` samples of command delay (as simulate)."""
    P = _plant_ss(plant, load)
    Phi, Gam, Cp, _, _ = cont2discrete((P.A, P.B, P.C, P.D), C.Ts, "zoh")
    n_p, n_c = Phi.shape[0], C.order
    n = n_p + n_c + n_delay
    A = np.zeros((n, n))
    # u_k = Cc xc + Dc_y Cp x; the plant gets u_{k - n_delay}
    u_row = np.zeros((1, n))
    u_row[0, :n_p] = (C.Dc[:, 1:2] @ Cp)[0]
    u_row[0, n_p : n_p + n_c] = C.Cc[0]
    A[:n_p, :n_p] = Phi
    A[n_p : n_p + n_c, :n_p] = C.Bc[:, 1:2] @ Cp
    A[n_p : n_p + n_c, n_p : n_p + n_c] = C.Ac
    if n_delay == 0:
        A[:n_p] += Gam @ u_row
    else:
        A[:n_p, n - 1] = Gam[:, 0]  # oldest command in the line
        A[n_p + n_c] = u_row[0]
        for j in range(1, n_delay):
            A[n_p + n_c + j, n_p + n_c + j - 1] = 1.0
    return float(np.max(np.abs(np.linalg.eigvals(A))))


def _discretisation_lag(K: ct.StateSpace, Ts: float, omega: float, method: str) -> float:
    """Extra phase lag of the discretised ``K_y`` at ``omega`` [rad/s], as a delay [s]."""
    C = discrete_controller(K, Ts, method)
    z = np.exp(1j * omega * Ts)
    kd = (C.Cc @ np.linalg.solve(z * np.eye(C.order) - C.Ac, C.Bc[:, 1:2]) + C.Dc[:, 1:2])[0, 0]
    return float(-np.angle(kd / controller_channels(K, np.array([omega]))[1, 0]) / omega)


def _simulations(plant: SEAParams, K: ct.StateSpace, Ts: float, load: Load, torque_limit: float,
                 duration: float, say: Callable[[str], None]) -> tuple[SimulationCheck, ...]:
    t = time_grid(duration, Ts)
    r = step(t, 1.0, 0.01)
    ideal: dict[str, Any] = {"friction": "none", "input_noise_var": 0.0, "measurement_noise_var": 0.0}
    variants: list[tuple[str, str, dict[str, Any], int, float]] = [
        ("ideal", "tustin", ideal, 0, math.inf), ("ideal", "tustin", ideal, 1, math.inf),
        ("friction + noise", "tustin", {}, 0, math.inf),
        ("friction + noise + limiter", "tustin", {}, 1, torque_limit),
        ("ideal", "zoh", ideal, 0, math.inf), ("ideal", "zoh", ideal, 1, math.inf),
        ("friction + noise + limiter", "zoh", {}, 1, torque_limit)]
    controllers = {m: discrete_controller(K, Ts, m) for m in ("tustin", "zoh")}
    out = []
    for i, (label, method, opts, n_delay, limit) in enumerate(variants):
        say(f"D-K check: simulation {i + 1}/{len(variants)}: {label}, {method}, "
            f"{n_delay} delay sample(s) ...")
        spec = SimulationSpec(Ts=Ts, delay_samples=n_delay, torque_limit=limit, **opts)
        res = simulate(plant, controllers[method], spec, r, load=load, progress=False)
        with np.errstate(invalid="ignore", over="ignore"):
            y_max = float(np.max(np.abs(res.y)))
            bounded = bool(np.all(np.isfinite(res.y)) and y_max < _DIVERGED)
            tail = slice(int(0.9 * t.size), None)
            err = float(np.mean(res.r[tail] - res.y[tail])) if bounded else math.nan
            duty = float(np.mean(np.abs(res.tau_m) >= limit * (1 - 1e-12))) if math.isfinite(limit) else 0.0
        name = f"{label}{'' if math.isinf(limit) else f' ({limit:g} N m)'}, {method}"
        u_max = float(np.max(np.abs(res.u))) if np.all(np.isfinite(res.u)) else math.inf
        out.append(SimulationCheck(name, n_delay, bounded, y_max, u_max, duty, err))
    return tuple(out)


def _curves(plant: SEAParams, K: ct.StateSpace, smallest: Load, optimum: Design | None,
            ) -> dict[str, np.ndarray]:
    """Controller channels and ``u / r`` of every design (keys ``K:<name>``, ``u/r:<name>``)."""
    designs: dict[str, Design | None] = {"previous": PREVIOUS_DESIGN, "PD only": None}
    if optimum is not None:
        designs["seaopt"] = optimum
    curves = _design_curves(plant, designs, _OMEGA)
    kr, ky = controller_channels(K, _OMEGA)
    curves["K:mu"] = np.vstack([kr, ky])
    for key, load in (("u/r:mu", None), ("u/r:mu:smallest load", smallest)):
        curves[key] = kr / (1.0 - ky * state_space_response(_plant_ss(plant, load), 1j * _OMEGA)[:, 0, 0])
    return curves


def dk_study(
    problem: TuningProblem, *, weights: DKWeights | None = None, optimum: Design | None = None,
    loads: int = 7, I_l_range: tuple[float, float] = (0.04, 10.0), fit_order: int = 2, max_iter: int = 4,
    Ts: float = DEFAULT_TS, torque_limit: float = 30.0, sim_duration_s: float = 0.2,
    uncertainty: Uncertainty = "lft", uncertainty_weight: ct.StateSpace | None = None,
    progress: Callable[[str], None] | None = None,
) -> DKStudy:
    """Design the report's mu controller by D-K iteration and check it (module docstring).

    Parameters
    ----------
    problem : TuningProblem
        Supplies the plant parameters.
    weights : DKWeights, optional
        Weights, ideal model, loop delay ``T`` and Pade order of the synthesis (default ``DKWeights()``).
    optimum : Design, optional
        The seaopt optimum to compare against (e.g. ``seaopt.tuning.solve.tune(problem).design``).
    loads : int
        Free loads log-spaced over ``I_l_range`` [kg m^2] for the exact check.
    fit_order, max_iter : int
        D-scale fit order and iteration limit of :func:`seaopt.robust.dk_plant.sea_dk`.
    Ts : float
        Sample time of the discrete checks and simulations [s].
    torque_limit : float
        Motor-torque limit of the limiter runs [N m] (the report gives no value).
    sim_duration_s : float
        Length of each simulation [s].
    uncertainty : {"lft", "cover"}
        Load-uncertainty description of the synthesis (:func:`seaopt.robust.dk_plant.sea_plant`).
    uncertainty_weight : control.StateSpace, optional
        ``W_I`` of the cover (default :func:`seaopt.robust.dk_plant.load_uncertainty_weight`).
    progress : callable, optional
        Receives one line of text per D-K iteration as it starts and ends
        (:func:`seaopt.robust.dk.dk_iteration`) and one before each check; ``None``: silent.

    Returns
    -------
    DKStudy
    """
    say = progress or (lambda _: None)
    weights = DKWeights() if weights is None else weights
    plant = problem.plant
    dk = sea_dk(plant, weights, uncertainty=uncertainty, uncertainty_weight=uncertainty_weight,
                fit_order=fit_order, max_iter=max_iter, progress=progress)
    K = dk.controller
    sample = log_spaced_loads(*I_l_range, loads)
    say(f"D-K check: exact scenarios (poles, margins) of the nominal plant and {loads} loads, "
        "frequency content ...")
    scen = tuple(_scenario(plant, K, ld, weights.delay_s) for ld in (None, *sample))
    poles = np.linalg.eigvals(np.asarray(K.A, dtype=float))
    curves = _curves(plant, K, sample[0], optimum)
    ky = curves["K:mu"][1]
    names = ["mu", "previous", "PD only"] + (["seaopt"] if optimum is not None else [])
    say("D-K check: sampled loop (tustin and zoh, 0 and 1 delay samples) ...")
    discrete = [DiscreteCheck(m, n, ld.I_l, _sampled_radius(plant, ld, discrete_controller(K, Ts, m), n))
                for m in ("tustin", "zoh") for n in (0, 1) for ld in (sample[0], sample[-1])]
    i = int(np.argmax(np.abs(ky)))
    worst = min(scen, key=lambda c: c.delay_margin_s)
    lag = {m: _discretisation_lag(K, Ts, worst.crossover, m) for m in ("tustin", "zoh")} \
        if math.isfinite(worst.crossover) else {}
    simulations = _simulations(plant, K, Ts, sample[0], torque_limit, sim_duration_s, say)
    return DKStudy(dk=dk, weights=weights, loop_delay_s=weights.delay_s, Ts=Ts, scenarios=scen,
                   robust=all(c.stable for c in scen), controller_order=K.nstates,
                   fastest_pole_rad_s=float(np.max(np.abs(poles))) if poles.size else 0.0,
                   nyquist_rad_s=math.pi / Ts, k_y_peak_rad_s=float(_OMEGA[i]), k_y_peak_db=float(db(ky[i])),
                   k_y_nyquist_db=float(db(controller_channels(K, np.array([math.pi / Ts]))[1, 0])),
                   effort_peaks_db={n: float(db(np.max(np.abs(curves[f"u/r:{n}"])))) for n in names},
                   discretisation_lag_s=lag,
                   discrete=tuple(discrete),
                   simulations=simulations,
                   omega=_OMEGA, responses=curves)
