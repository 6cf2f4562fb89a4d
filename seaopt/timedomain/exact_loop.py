"""The simulated loop as an exact linear discrete-time system: responses, poles, stability, delay margin.

:func:`seaopt.timedomain.simulate.simulate` runs a discrete controller against the continuous plant
through a zero-order hold; with friction, noise and the limiter off that loop is linear and
time-invariant at the sample instants, and :func:`discrete_loop` models it exactly: the
discretised controller (:func:`seaopt.timedomain.discretize.discretize`) and the ZOH sampling of
the continuous plant with the input delay ``n Ts + t_c`` (``delay_samples``,
``computation_delay_s``; :mod:`seaopt.timedomain.sampled_plant`).

:meth:`DiscreteLoop.delay_margin` (and :func:`sampled_delay_margin`) is the exact delay margin of
the sampled-data loop: the smallest extra plant-input delay (any real value, not only whole
samples) at which a closed-loop eigenvalue leaves the unit circle, by scanning and bisecting
the delay. The crossover formula ``min phi / omega`` is exact for whole samples and agrees with
it to ~1e-4 relative here.

Times in s, frequencies in rad/s, torques in N m.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..errors import ValidationError
from ..loop.controller import Design, QFilter
from ..loop.model import Load, lumped_actuator
from ..loop.responses import LoopSpec
from ..loop.sampled import expected_origin_poles, poles_stable
from ..problem import TuningProblem
from .discrete_controller import DiscreteController
from .discretize import discretize
from .sampled_plant import Realisation, SampledPlant, plant_polynomials, realise_plant, sample_plant
from .simulation_spec import SimulationSpec

__all__ = ["DiscreteLoop", "discrete_loop", "sampled_delay_margin"]

_GRID_POINTS = 4000  # log grid on 1e-2 ... pi / Ts for crossings and peaks (0.2 % steps)
_SCAN_STEP = 1.0 / 8.0  # delay scan step of DiscreteLoop.delay_margin [samples]
#: how closely the z = 1 eigenvalue of the sampled loop is resolved (see DiscreteLoop.stable)
DISCRETE_ORIGIN_RTOL = 1e-5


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
    plant: SampledPlant = field(repr=False)
    nominal: SampledPlant = field(repr=False)
    realisations: tuple[Realisation, Realisation] = field(repr=False)

    def with_delay(self, delay_s: float) -> DiscreteLoop:
        """The same loop with plant-input delay ``delay_s`` [s] (the controller is kept)."""
        plant, nominal = (sample_plant(r, self.Ts, delay_s) for r in self.realisations)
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
        (docs/formulation.md section 3): the sampled plant keeps the zero at ``z = 1``. The rule
        and its tolerance are :func:`seaopt.loop.sampled.poles_stable`'s.
        """
        # The matrix holds the z = 1 mode to rounding (smallest singular value of A - I ~ 1e-16), but
        # the eigenvalue is ill-conditioned (condition 1e5 ... 1e11: it sits beside the slow poles of
        # the DOB filter), so eigvals returns it only to ~ condition * eps * |A|. Measured over the 489
        # checks of the test suite (Tustin, 0.25 ms, delays 0 ... 1.3 ms) and the shipped problems'
        # loads: at most 7e-12 of max(1, |z|), 150x inside the shared 1e-9, the next pole >= 0.028
        # away. A slow DOB at a faster sample time resolves worse: 1.6e-6 for the previous design with
        # a 3rd-order binomial Q at 0.1 ms (three-body plant). Over a sweep of 1728 configurations
        # (designs, filters, methods, delays, Ts, loads, plants) the worst was 1.6e-6 and every genuine
        # pole stayed >= 9e-4 from z = 1, so DISCRETE_ORIGIN_RTOL sits between the two.
        expected = expected_origin_poles(self.load, self.controller.integrators > 0)
        return poles_stable(self.poles(), expected, discrete=True, rtol=DISCRETE_ORIGIN_RTOL)

    def omega_grid(self) -> np.ndarray:
        """Log grid ``1e-2 ... (1 - 1e-9) pi / Ts`` [rad/s] for crossings and peaks."""
        return np.geomspace(1e-2, (1.0 - 1e-9) * math.pi / self.Ts, _GRID_POINTS)

    def delay_margin(self, max_s: float = 0.05, tol_s: float = 1e-8) -> float:
        """Smallest extra plant-input delay [s] that destabilises the loop (exact, by eigenvalues).

        The delay is scanned in steps of ``Ts / 8`` from 0 and the first loss of stability
        bisected to ``tol_s`` [s]; 0 if the loop is unstable without extra delay, ``inf`` if it
        stays stable up to ``max_s`` [s]. The sampled plant is re-derived for each delay.
        """
        def stable(tau: float) -> bool:  # only the loaded plant matters for stability
            plant = sample_plant(self.realisations[0], self.Ts, self.delay_s + tau)
            return dataclasses.replace(self, delay_s=self.delay_s + tau, plant=plant).stable()

        if not self.stable():
            return 0.0
        lo, step = 0.0, _SCAN_STEP * self.Ts
        while lo < max_s:
            hi = lo + step
            if not stable(hi):
                while hi - lo > tol_s:
                    mid = 0.5 * (lo + hi)
                    lo, hi = (mid, hi) if stable(mid) else (lo, mid)
                return 0.5 * (lo + hi)
            lo = hi
        return math.inf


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

    Raises
    ------
    ValidationError
        For a negative or non-finite ``extra_delay_s``.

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
    real = (realise_plant(*plant_polynomials(problem.plant, spec, load)),
            realise_plant(act.torque_num, act.den))
    plant, nominal = (sample_plant(r, spec.Ts, delay) for r in real)
    return DiscreteLoop(controller=ctrl, Ts=spec.Ts, delay_s=delay, load=load, plant=plant, nominal=nominal,
                        realisations=real)


def sampled_delay_margin(
    problem: TuningProblem, design: Design, spec: SimulationSpec, load: Load, *, max_s: float = 0.05,
    tol_s: float = 1e-8, filt: QFilter | None = None,
) -> float:
    """Smallest extra plant-input delay [s] that destabilises the sampled loop (exact, by eigenvalues).

    The delay is scanned in steps of ``Ts / 8`` from 0 and the first loss of stability
    bisected to ``tol_s``; 0 if the loop is unstable without extra delay, ``inf`` if it stays
    stable up to ``max_s``. A continuous extra delay, not only whole samples: the sampled
    plant is re-derived for each (modified z-transform; :meth:`DiscreteLoop.delay_margin`).
    """
    return discrete_loop(problem, design, spec, load, filt=filt).delay_margin(max_s, tol_s)
