"""The simulated loop as an exact linear discrete-time system, and its effective delay.

:func:`seaopt.timedomain.simulate.simulate` runs a discrete controller against the continuous plant
through a zero-order hold; with friction, noise and the limiter off that loop is linear and
time-invariant at the sample instants, and this module models it exactly:

- :func:`discrete_loop` - the discretised controller (:func:`seaopt.timedomain.discretize.discretize`)
  and the ZOH sampling of the continuous plant with the input delay ``n Ts + t_c``
  (``delay_samples``, ``computation_delay_s``), the modified z-transform
  ``x+ = A_d x + b_now a_k + b_prev a_{k-1}``. The plant is realised independently of the
  simulator (balanced observable form of the loaded plant's polynomials), so the tests
  comparing the two check both.
- :func:`discrete_metrics` - margins, bandwidth, peaks and effort on the unit circle
  ``z = e^{j omega Ts}``, ``0 < omega < pi / Ts`` (the definitions of :mod:`seaopt.loop.metrics`),
  and :func:`sampled_delay_margin`, the exact delay margin of the sampled-data loop: the
  smallest extra plant-input delay (any real value, not only whole samples) at which a
  closed-loop eigenvalue leaves the unit circle, by scanning and bisecting the delay. The
  crossover formula ``min phi / omega`` is exact for whole samples and agrees with it to
  ~1e-4 relative here.
- :func:`effective_delay` - the discrete implementation as one delay ``T_eff`` seen by the
  continuous design. Derivation (default settings: Tustin, ``Ts`` = 0.25 ms, no delay
  samples): the hold contributes ``T_hold = n Ts + t_c + Ts / 2`` (the ZOH's
  ``(1 - e^{-s Ts}) / (s Ts) = e^{-s Ts / 2} sinc``: 0.125 ms); the controller adds its own
  phase lag at the crossover ``omega_c``, ``T_ctrl = -arg(C_y,d / C_y) / omega_c``, chiefly
  from the derivative (with ``omega_d = 2 / Ts`` its Tustin image is the backward difference
  ``K_d (1 - z^-1) / Ts = K_d j omega e^{-j omega Ts / 2} sinc``: half a sample on the
  derivative path only; 0.067 ms for the paper optimum). ``T_eff = T_hold + T_ctrl``
  (0.192 ms) is checked by ``DM_continuous - DM_discrete`` of the design (0.203 ms: it also
  holds the crossover's shift by the discrete loop's 0.18 dB larger gain there) and, for the
  hold, by :func:`seaopt.timedomain.experiments.hold_delay_from_simulation`.

Times in s, frequencies in rad/s, torques in N m.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ..errors import SeaoptError, ValidationError
from ..loop.controller import Design, QFilter
from ..loop.metrics import Crossover, bandwidth, margins, peak, scenario_metrics
from ..loop.model import Load, SEAParams, loaded_plant, lumped_actuator, three_body_actuator
from ..loop.responses import LoopSpec
from ..loop.systems import realise
from ..problem import TuningProblem
from .discretize import DiscreteController, controller_response, discretize
from .simulate import SimulationSpec

__all__ = [
    "DiscreteLoop", "discrete_loop", "plant_polynomials", "DiscreteMetrics", "discrete_metrics",
    "sampled_delay_margin", "EffectiveDelay", "effective_delay",
]

_GRID_POINTS = 4000  # log grid on 1e-2 ... pi / Ts for crossings and peaks (0.2 % steps)
_LOW_OMEGA = 1e-3  # [rad/s] "DC" of the discrete maps: the free load's 0/0 at z = 1 is a limit
_ORIGIN_TOL = 1e-6  # |z - 1| of the closed-loop eigenvalue of the DOB-integrator/free-load cancellation
_SCAN_STEP = 1.0 / 8.0  # delay scan step of sampled_delay_margin [samples]


# ------------------------------------------------------------------------- the sampled loop

def _expm(M: np.ndarray) -> np.ndarray:
    """Matrix exponential of a small matrix: Taylor series after scaling to norm <= 1/2, then squaring.

    20 terms at norm 1/2 leave a truncation below 1e-25. Written out because
    ``scipy.linalg.expm`` took ~20 ms per 5 x 5 matrix on the shared development machine
    (its Pade routine), and the delay-margin scan needs hundreds.
    """
    norm = float(np.max(np.sum(np.abs(M), axis=0))) if M.size else 0.0
    squarings = max(0, math.ceil(math.log2(norm / 0.5))) if norm > 0.5 else 0
    X = M / 2.0**squarings
    E = np.eye(M.shape[0])
    for k in range(20, 0, -1):  # Horner: I + X/1 (I + X/2 (I + ...))
        E = np.eye(M.shape[0]) + X @ E / k
    for _ in range(squarings):
        E = E @ E
    return E


def _flow(A: np.ndarray, b: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    """``(e^{A t}, Gamma(t) b)``: state transition and the effect of a unit input held for ``t``."""
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n] = A, b
    E = _expm(M * t)
    return E[:n, :n], E[:n, n]


@dataclass(frozen=True, kw_only=True, eq=False)
class _Sampled:
    """ZOH sampling of one continuous SISO plant with input delay ``n Ts + tc``."""

    Ad: np.ndarray
    b_now: np.ndarray  # the command applied this sample, from t_k + tc
    b_prev: np.ndarray  # the previous command, on [t_k, t_k + tc]
    b_tot: np.ndarray  # an input held over the whole sample without delay (the disturbance)
    c: np.ndarray
    n: int

    def response(self, omega: np.ndarray, Ts: float, delayed: bool = True) -> np.ndarray:
        """``c (zI - A_d)^-1 (b_now z^-n + b_prev z^-n-1)`` (or ``b_tot``) at ``z = e^{j omega Ts}``."""
        z = np.exp(1j * np.asarray(omega, dtype=float) * Ts)
        M = z[:, None, None] * np.eye(len(self.c))[None] - self.Ad[None]
        if delayed:
            rhs = self.b_now[None, :] + self.b_prev[None, :] / z[:, None]
            scale = z ** (-self.n)
        else:
            rhs, scale = np.broadcast_to(self.b_tot, (z.size, len(self.c))).astype(complex), np.ones_like(z)
        return np.einsum("j,kj->k", self.c, np.linalg.solve(M, rhs[..., None])[..., 0]) * scale


class _Realisation(NamedTuple):
    """Continuous SISO plant ``dx = A x + b u``, ``y = c x``."""

    A: np.ndarray
    b: np.ndarray
    c: np.ndarray


def _realise(num: Sequence[float], den: Sequence[float]) -> _Realisation:
    sys = realise([list(num)], list(den), ["u"], "y")  # balanced observable form
    return _Realisation(np.asarray(sys.A), np.asarray(sys.B)[:, 0], np.asarray(sys.C)[0])


def _sample(plant: _Realisation, Ts: float, delay_s: float) -> _Sampled:
    """Modified z-transform: over a sample the previous command acts on ``[0, tc]``, this one after."""
    A, b, c = plant
    n = int(math.floor(delay_s / Ts + 1e-9))  # whole samples; the rest delays within the sample
    tc = min(max(delay_s - n * Ts, 0.0), Ts)
    if tc >= Ts * (1.0 - 1e-12):
        n, tc = n + 1, 0.0
    Ad, b_tot = _flow(A, b, Ts)
    if tc == 0.0:
        return _Sampled(Ad=Ad, b_now=b_tot, b_prev=np.zeros_like(b), b_tot=b_tot, c=c, n=n)
    E_rest, b_now = _flow(A, b, Ts - tc)  # held on [tc, Ts]
    _, g_prev = _flow(A, b, tc)  # held on [0, tc], then free for Ts - tc
    return _Sampled(Ad=Ad, b_now=b_now, b_prev=E_rest @ g_prev, b_tot=b_tot, c=c, n=n)


@dataclass(frozen=True, kw_only=True, eq=False)
class DiscreteLoop:
    """The simulated loop as an exact linear discrete-time system at one load.

    Attributes
    ----------
    controller : DiscreteController
        ``u = C_r r + C_y y_m`` (:func:`seaopt.timedomain.discretize.discretize`).
    Ts : float
        Sample time [s].
    delay_s : float
        Plant-input delay ``n Ts + t_c`` [s] besides the hold.
    load : Load
        Load of the loaded plant.
    """

    controller: DiscreteController
    Ts: float
    delay_s: float
    load: Load
    plant: _Sampled = field(repr=False)
    nominal: _Sampled = field(repr=False)
    realisations: tuple[_Realisation, _Realisation] = field(repr=False)

    def with_delay(self, delay_s: float) -> DiscreteLoop:
        """The same loop with plant-input delay ``delay_s`` [s] (the controller is kept)."""
        plant, nominal = (_sample(r, self.Ts, delay_s) for r in self.realisations)
        return dataclasses.replace(self, delay_s=delay_s, plant=plant, nominal=nominal)

    def loop_gain(self, omega: np.ndarray) -> np.ndarray:
        """``L = -C_y P_d`` broken at the plant input, at ``z = e^{j omega Ts}`` [rad/s]."""
        return -self.controller.frequency_response(omega)[1] * self.plant.response(omega, self.Ts)

    def response(self, name: str, omega: np.ndarray, *, nominal: bool = False) -> np.ndarray:
        """``"H_ry"``, ``"H_dy"``, ``"H_ny"``, ``"H_ru"`` or ``"L"`` on the unit circle.

        ``H_dy`` is from the input disturbance, which the simulator adds to the motor torque
        without delay; ``nominal`` uses the load-locked design model ``P_n`` as plant.
        """
        Cr, Cy = self.controller.frequency_response(omega)
        plant = self.nominal if nominal else self.plant
        P = plant.response(omega, self.Ts)
        S = 1.0 / (1.0 - P * Cy)
        maps: dict[str, Callable[[], np.ndarray]] = {
            "H_ry": lambda: P * Cr * S, "H_ru": lambda: Cr * S, "H_ny": lambda: P * Cy * S,
            "H_dy": lambda: plant.response(omega, self.Ts, delayed=False) * S, "L": lambda: -P * Cy}
        if name not in maps:
            raise ValidationError(f"`name` must be one of {', '.join(maps)}, got {name!r}")
        return maps[name]()

    def closed_loop_matrix(self) -> np.ndarray:
        """State matrix of the loop, states ``[x_plant, x_ctrl, u_{k-1} ... u_{k-n-1}]`` (r = 0)."""
        p = self.plant
        Ac, Bc, Cc, Dc = self.controller.state_space()
        n_p, n_c, m = len(p.c), Ac.shape[0], p.n + 1
        N = n_p + n_c + m
        K = np.zeros(N)  # u_k = K z
        K[:n_p], K[n_p : n_p + n_c] = Dc[0, 1] * p.c, Cc[0]
        A = np.zeros((N, N))
        now = K if p.n == 0 else np.eye(N)[n_p + n_c + p.n - 1]  # a_k = u_{k-n}
        A[:n_p, :n_p] = p.Ad
        A[:n_p] += np.outer(p.b_now, now) + np.outer(p.b_prev, np.eye(N)[N - 1])
        A[n_p : n_p + n_c, :n_p] = np.outer(Bc[:, 1], p.c)
        A[n_p : n_p + n_c, n_p : n_p + n_c] = Ac
        A[n_p + n_c] = K
        for j in range(1, m):
            A[n_p + n_c + j, n_p + n_c + j - 1] = 1.0
        return A

    def poles(self) -> np.ndarray:
        """Closed-loop eigenvalues ``z``."""
        return np.linalg.eigvals(self.closed_loop_matrix())

    def stable(self) -> bool:
        """Every eigenvalue inside the unit circle, but the one at ``z = 1`` of a free load with DOB.

        That mode is the DOB integrator cancelling the free load's zero, as in continuous time
        (formulation.md section 3): the sampled plant keeps the zero at ``z = 1``.
        """
        z = self.poles()
        origin = np.abs(z - 1.0) < _ORIGIN_TOL
        expected = 1 if (self.load.d_l == 0.0 and self.controller.integrators) else 0
        return bool(np.count_nonzero(origin) == expected and np.all(np.abs(z[~origin]) < 1.0))

    def omega_grid(self) -> np.ndarray:
        """Log grid ``1e-2 ... (1 - 1e-9) pi / Ts`` [rad/s] for crossings and peaks."""
        return np.geomspace(1e-2, (1.0 - 1e-9) * math.pi / self.Ts, _GRID_POINTS)


def plant_polynomials(params: SEAParams, spec: SimulationSpec, load: Load) -> tuple[list[float], list[float]]:
    """Loaded plant ``tau_m -> tau`` of ``spec.plant_model`` (``s`` cancelled), highest power first."""
    act = lumped_actuator(params) if spec.plant_model == "lumped" else three_body_actuator(params, spec.I_g)
    num, den = loaded_plant(act, load.I_l, load.d_l)
    return [float(x) for x in num], [float(x) for x in den]


def discrete_loop(
    problem: TuningProblem, design: Design, spec: SimulationSpec, load: Load, *, extra_delay_s: float = 0.0,
    filt: QFilter | None = None,
) -> DiscreteLoop:
    """The exact linear model of the loop :func:`seaopt.timedomain.simulate.simulate` runs (module docstring).

    Parameters
    ----------
    problem : TuningProblem
        Plant and DOB filter (its ``loop_delay_s`` is not used: delays come from ``spec``).
    design : Design
        Controller tunables.
    spec : SimulationSpec
        Sample time, discretisation method, plant model and delays (noise, friction and the
        limiter are nonlinear or absent in a linear model and are ignored).
    load : Load
        Load of the loaded plant.
    extra_delay_s : float
        Plant-input delay added to ``spec``'s [s], >= 0.
    filt : QFilter, optional
        DOB filter; default the problem's.

    Returns
    -------
    DiscreteLoop

    Examples
    --------
    >>> from seaopt.loop.model import TABLE1
    >>> problem = TuningProblem(plant=TABLE1, loads=(Load(I_l=0.04),))  # Butterworth Q, as paper.toml
    >>> design = Design(Kp=4.6234, Kd=0.02377, wc=542.25)
    >>> loop = discrete_loop(problem, design, SimulationSpec(), Load(I_l=0.04))
    >>> loop.stable(), round(float(abs(loop.response("H_ry", np.array([1.0]))[0])), 3)
    (True, 0.975)
    """
    if not math.isfinite(extra_delay_s) or extra_delay_s < 0.0:
        raise ValidationError(f"`extra_delay_s` must be >= 0 (s), got {extra_delay_s!r}")
    act = lumped_actuator(problem.plant)
    ctrl = discretize(LoopSpec(act, act, filt or problem.filt), design, spec.Ts, spec.method)
    delay = spec.delay_samples * spec.Ts + spec.computation_delay_s + extra_delay_s
    real = (_realise(*plant_polynomials(problem.plant, spec, load)), _realise(act.torque_num, act.den))
    return DiscreteLoop(controller=ctrl, Ts=spec.Ts, delay_s=delay, load=load,
                        plant=_sample(real[0], spec.Ts, delay), nominal=_sample(real[1], spec.Ts, delay),
                        realisations=real)


def sampled_delay_margin(
    problem: TuningProblem, design: Design, spec: SimulationSpec, load: Load, *, max_s: float = 0.05,
    tol_s: float = 1e-8, filt: QFilter | None = None,
) -> float:
    """Smallest extra plant-input delay [s] that destabilises the sampled loop (exact, by eigenvalues).

    The delay is scanned in steps of ``Ts / 8`` from 0 and the first loss of stability
    bisected to ``tol_s``; 0 if the loop is unstable without extra delay, ``inf`` if it stays
    stable up to ``max_s``. A continuous extra delay, not only whole samples: the sampled
    plant is re-derived for each (modified z-transform).
    """
    return _sampled_dm(discrete_loop(problem, design, spec, load, filt=filt), max_s, tol_s)


def _sampled_dm(loop: DiscreteLoop, max_s: float, tol_s: float) -> float:
    def stable(tau: float) -> bool:  # only the loaded plant matters for stability
        plant = _sample(loop.realisations[0], loop.Ts, loop.delay_s + tau)
        return dataclasses.replace(loop, delay_s=loop.delay_s + tau, plant=plant).stable()

    if not loop.stable():
        return 0.0
    lo, step = 0.0, _SCAN_STEP * loop.Ts
    while lo < max_s:
        hi = lo + step
        if not stable(hi):
            while hi - lo > tol_s:
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if stable(mid) else (lo, mid)
            return 0.5 * (lo + hi)
        lo = hi
    return math.inf


@dataclass(frozen=True, kw_only=True)
class DiscreteMetrics:
    """Metrics of one design in the sampled loop at one load (definitions of :mod:`seaopt.loop.metrics`).

    Attributes
    ----------
    stable : bool
        Closed-loop eigenvalues inside the unit circle (the free load's ``z = 1`` mode aside).
    phase_margin_deg, delay_margin_s, gain_margin_db : float
        From the gain and phase crossovers of ``L(e^{j omega Ts})`` [deg, s, dB]; the delay margin
        by the crossover formula ``min phi / omega``.
    delay_margin_exact_s : float
        :func:`sampled_delay_margin` [s].
    bandwidth : float
        First ``omega`` with ``|H_ry| = |H_ry(0)| / sqrt(2)`` [rad/s].
    peak_ry_db, peak_dy_db, peak_ny_db, effort_nominal_db : float
        Peaks over ``0 <= omega < pi / Ts`` [dB]; the effort is ``H_ru`` of the nominal loop.
    crossovers : tuple of Crossover
        Gain crossovers of ``L``.
    """

    stable: bool
    phase_margin_deg: float
    delay_margin_s: float
    delay_margin_exact_s: float
    gain_margin_db: float
    bandwidth: float
    peak_ry_db: float
    peak_dy_db: float
    peak_ny_db: float
    effort_nominal_db: float
    crossovers: tuple[Crossover, ...] = ()


def _peak_db(loop: DiscreteLoop, name: str, nominal: bool = False) -> float:
    h = lambda w: loop.response(name, np.atleast_1d(w), nominal=nominal)  # noqa: E731
    dc = float(abs(h(np.array([_LOW_OMEGA]))[0]))
    return 20.0 * math.log10(peak(h, loop.omega_grid(), dc)[0])


def discrete_metrics(
    problem: TuningProblem, design: Design, spec: SimulationSpec, load: Load, *, exact_dm: bool = True,
    filt: QFilter | None = None,
) -> DiscreteMetrics:
    """Margins, bandwidth, peaks and effort of ``design`` in the sampled loop (:class:`DiscreteMetrics`).

    ``exact_dm=False`` skips the eigenvalue scan (``delay_margin_exact_s`` is then nan).
    """
    loop = discrete_loop(problem, design, spec, load, filt=filt)
    w = loop.omega_grid()
    cross, phase_cross = margins(lambda x: loop.loop_gain(np.atleast_1d(x)), w)
    h_ry = lambda x: loop.response("H_ry", np.atleast_1d(x))  # noqa: E731
    dc = float(abs(h_ry(np.array([_LOW_OMEGA]))[0]))
    return DiscreteMetrics(
        stable=loop.stable(),
        phase_margin_deg=min((c.pm_deg for c in cross), default=math.inf),
        delay_margin_s=min((c.dm_s for c in cross), default=math.inf),
        delay_margin_exact_s=_sampled_dm(loop, 0.05, 1e-8) if exact_dm else math.nan,
        gain_margin_db=min((g for _, g in phase_cross), key=abs, default=math.inf),
        bandwidth=bandwidth(h_ry, dc, w),
        peak_ry_db=_peak_db(loop, "H_ry"), peak_dy_db=_peak_db(loop, "H_dy"),
        peak_ny_db=_peak_db(loop, "H_ny"),
        effort_nominal_db=_peak_db(loop, "H_ru", nominal=True),
        crossovers=cross,
    )


# ---------------------------------------------------------------------- the effective delay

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
