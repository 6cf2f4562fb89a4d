"""Full-order H-infinity synthesis of the DOB's mixed-sensitivity problem (a comparison).

Full-order synthesis, and why it is not the DOB problem
    The DOB's ``1 - Q`` and ``Q`` are the sensitivity ``S = 1/(1 + G K)`` and complementary sensitivity
    ``T = G K/(1 + G K)`` of a loop with loop gain ``G K = Q/(1 - Q)``, whose integrator (``1 - Q(0) = 0``)
    is what makes a unit plant degenerate. The generalised plant here uses
    ``G = omega_g^2 / ((s + eps)(s + omega_g))``: an almost integrator (docs/formulation.md section 7: no
    poles on the imaginary axis) with relative degree 2, so that the implied ``Q = T`` has relative
    degree >= 2 and
    ``Q P_n^-1`` stays proper. For a stable minimum-phase ``G`` the achievable ``T`` are exactly the stable
    transfer functions of relative degree >= 2 (Youla), so ``G`` matters only through the small control
    weight ``W_2`` that SB10AD needs (``D12`` must have full column rank; ``W_T G`` is strictly proper),
    and ``mixsyn`` minimises the column ``|| [W_S S; W_2 K S; W_T T] ||_inf``. This is a *relaxation* of
    the DOB problem: it is the column reading, and it does not impose ``Q(0) = 1`` (``W_S(0) = 1`` is
    finite). Its optimum (gamma about 0.6256) lets ``Q(0)`` drop to about 0.37, which is not an admissible
    DOB filter. What holds exactly is ``gamma <=`` the same column cost of any Butterworth ``Q``
    (:func:`fixed_structure_cost`), because the Butterworth ``Q`` is one achievable ``T``.

Pitfalls of python-control 0.10.2 / slycot 0.7.1 measured here:

- ``hinfsyn``/``mixsyn`` call SLICOT SB10AD with ``job=3`` from ``gamma = 1e100``: on this problem its scan
  phase returned gamma values 0.6 below the optimum (e.g. 0.0256 where the closed-loop norm is 59.7), and
  the central controller at the estimated optimal gamma often gave an *unstable* closed loop; a 2e-16 change
  of one entry of the generalised plant switched its gamma between 0.6256 and 0.0256. ``augw``
  (inside ``mixsyn``) emits a ``FutureWarning`` about its own use of ``connect``.
  :func:`full_order_synthesis` therefore bisects on gamma itself, calling SB10AD for a suboptimal controller
  at each trial gamma (``job=4``) and accepting a trial only when the closed loop is stable and its verified
  norm is at most the trial gamma; ``mixsyn``'s own answer is recorded beside it, with its verified norm.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

import control as ct
import numpy as np

from ..errors import SeaoptError
from ..loop.controller import BUTTERWORTH2, QFilter
from ..loop.metrics import MetricGrid
from ..loop.poly import Coeffs, polymul, polyval
from ..loop.systems import state_space_response
from .mixed_sensitivity import (
    OMEGA_SCALE,
    REPORT_WEIGHTS,
    MixedSensitivityWeights,
    branch_responses,
    check_positive_finite,
)
from .norms import local_peaks, rescale, scaled_tf, verified_norm

__all__ = ["SynthesisPlant", "FullOrderResult", "fixed_structure_cost", "full_order_synthesis",
           "synthesise"]


# ------------------------------------------------------------------ full-order synthesis
@dataclass(frozen=True, kw_only=True)
class SynthesisPlant:
    """Generalised plant of the full-order synthesis (see the module docstring for the choice).

    Parameters
    ----------
    omega_g : float
        ``G = omega_g^2 / ((s + eps)(s + omega_g))``: lag frequency and loop-gain scale [rad/s].
    eps : float
        Pole of the almost integrator [rad/s], > 0 (SB10AD needs no poles on the imaginary axis).
    w2 : float
        Constant weight ``W_2`` on ``K S`` [-], > 0 (``D12`` needs full column rank).
    omega_scale : float
        Frequency unit of the synthesis [rad/s] (conditioning only; the optimum does not depend on it).
    """

    omega_g: float = 100.0
    eps: float = 1e-2
    w2: float = 1e-3
    omega_scale: float = OMEGA_SCALE

    def __post_init__(self) -> None:
        check_positive_finite("plant.omega_g", self.omega_g, "rad/s")
        check_positive_finite("plant.eps", self.eps, "rad/s")
        check_positive_finite("plant.w2", self.w2, "-")
        check_positive_finite("plant.omega_scale", self.omega_scale, "rad/s")

    def num(self) -> Coeffs:
        """Numerator of ``G``."""
        return [self.omega_g**2]

    def den(self) -> Coeffs:
        """Denominator of ``G``."""
        return polymul([1.0, self.eps], [1.0, self.omega_g])


def fixed_structure_cost(
    wc: float, filt: QFilter = BUTTERWORTH2, *, weights: MixedSensitivityWeights = REPORT_WEIGHTS,
    plant: SynthesisPlant | None = None,
) -> float:
    """``sup_omega sqrt(|W_S (1-Q)|^2 + |W_2 Q / G|^2 + |W_T Q|^2)``: the synthesis cost of a fixed ``Q``.

    With ``K = Q / (G (1 - Q))`` the loop of :func:`full_order_synthesis` has ``T = Q``, ``S = 1 - Q`` and
    ``K S = Q / G``, so this is the closed-loop norm that the full-order optimum can only improve on.

    Parameters
    ----------
    wc : float
        Cut-off of ``Q`` [rad/s].
    filt : QFilter
        Shape of ``Q``.
    weights : MixedSensitivityWeights
        ``W_T`` (as ``W_3``) and ``W_S`` (as ``W_1``).
    plant : SynthesisPlant, optional
        ``G`` and ``W_2`` (default :class:`SynthesisPlant`).
    """
    plant = plant or SynthesisPlant()
    check_positive_finite("wc", wc, "rad/s")

    def column(w: np.ndarray) -> np.ndarray:
        wtq, wss = branch_responses(wc, filt, w, weights)
        s = 1j * w
        ks = polyval(filt.num(wc), s) / polyval(filt.den(wc), s) * polyval(plant.den(), s) / plant.num()[0]
        return np.sqrt(np.abs(wtq) ** 2 + np.abs(wss) ** 2 + np.abs(plant.w2 * ks) ** 2)

    return local_peaks(column, MetricGrid().omega())[0][0]


def _synthesis_systems(plant: SynthesisPlant,
                       weights: MixedSensitivityWeights) -> tuple[ct.StateSpace, ...]:
    """``G, W_1 = W_S, W_2, W_3 = W_T`` in the normalised frequency ``s / plant.omega_scale``."""
    w0 = plant.omega_scale
    return (ct.ss(scaled_tf(plant.num(), plant.den(), w0)),
            ct.ss(scaled_tf(weights.ws_num(), weights.ws_den(), w0)),
            ct.ss([], [], [], [[plant.w2]]),
            ct.ss(scaled_tf(weights.wt_num(), weights.wt_den(), w0)))


def _augw(*systems: ct.StateSpace) -> ct.StateSpace:
    with warnings.catch_warnings():
        # python-control's augw calls its own deprecated connect(); nothing for the caller to change
        warnings.filterwarnings("ignore", message=".*connect", category=FutureWarning)
        return ct.augw(*systems)


def synthesise(P: ct.StateSpace, nmeas: int, ncon: int, gamma: float, *,
               job: int = 4) -> tuple[ct.StateSpace, ct.StateSpace] | None:
    """SLICOT SB10AD's H-infinity controller of ``P`` at ``gamma`` and its closed loop, or None.

    Parameters
    ----------
    P : control.StateSpace
        Generalised plant, the ``nmeas`` measurements and ``ncon`` controls last.
    nmeas, ncon : int
        Number of measurements and controls.
    gamma : float
        Trial H-infinity level [-] (with ``job=1``, the start of SB10AD's own bisection).
    job : int
        SB10AD's mode: 4, the suboptimal central controller at ``gamma``; 1, SB10AD's own bisection from
        ``gamma``, testing closed-loop stability (3, what ``control.hinfsyn`` runs, adds a scan).

    Returns
    -------
    tuple of control.StateSpace or None
        ``(controller, closed_loop)``; None when SB10AD fails (e.g. ``gamma`` not admissible).

    Raises
    ------
    ImportError
        If slycot is not installed.

    Examples
    --------
    >>> P = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]], [[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    >>> K, cl = synthesise(P, 1, 1, 2.0)
    >>> bool(verified_norm(cl) <= 2.0)
    True
    """
    from slycot import sb10ad
    from slycot.exceptions import SlycotError

    try:
        out = sb10ad(P.nstates, P.ninputs, P.noutputs, ncon, nmeas, gamma, P.A, P.B, P.C, P.D, job=job)
    except (SlycotError, ValueError, np.linalg.LinAlgError):
        return None
    return ct.ss(*out[1:5]), ct.ss(*out[5:9])


def _bisect_gamma(P: ct.StateSpace, rtol: float, gamma_max: float) -> tuple[Any, ...]:
    """Smallest verified gamma: ``(gamma_hi, gamma_lo, controller, closed_loop, norm, steps)``."""
    def accept(gamma: float) -> tuple[ct.StateSpace, ct.StateSpace, float] | None:
        got = synthesise(P, 1, 1, gamma)
        if got is None:
            return None
        norm = verified_norm(got[1])
        return (*got, norm) if norm <= gamma * (1.0 + rtol) else None

    hi, steps = min(1.0, gamma_max), 1
    best = accept(hi)
    while best is None:
        hi *= 2.0
        if hi > gamma_max:
            raise SeaoptError(f"no stabilising controller verifies a norm below gamma_max = {gamma_max:g}")
        best, steps = accept(hi), steps + 1
    lo = 0.0
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        got, steps = accept(mid), steps + 1
        if got is None:
            lo = mid
        else:
            hi, best = mid, got
    return hi, lo, best[0], best[1], best[2], steps


def _relative_degree(sys: ct.StateSpace) -> int:
    """Relative degree from the high-frequency slope, three decades above the fastest pole."""
    if np.any(np.asarray(sys.D) != 0.0) or sys.nstates == 0:
        return 0
    rho = float(np.max(np.abs(np.linalg.eigvals(np.asarray(sys.A, dtype=float)))))
    h = np.abs(state_space_response(sys, 1j * rho * np.array([1e3, 1e4]))[:, 0, 0])
    return int(round(math.log10(h[0] / h[1])))


def _run_mixsyn(systems: tuple[ct.StateSpace, ...]) -> tuple[float, float]:
    """python-control's ``mixsyn`` as it stands: its gamma and the verified norm of its closed loop."""
    from slycot.exceptions import SlycotError

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*connect", category=FutureWarning)  # see _augw
        try:
            _, cl, (gamma, _) = ct.mixsyn(*systems)
        except (SlycotError, ValueError, np.linalg.LinAlgError):
            return math.nan, math.nan
    return float(gamma), verified_norm(cl)


@dataclass(frozen=True, kw_only=True, eq=False)
class FullOrderResult:
    """Full-order H-infinity mixed-sensitivity synthesis (see :func:`full_order_synthesis`).

    Attributes
    ----------
    gamma : float
        Verified closed-loop norm ``|| [W_S S; W_2 K S; W_T T] ||_inf`` of ``controller`` [-].
    gamma_synthesis, gamma_lower : float
        Trial gamma the controller was synthesised at, and the largest trial gamma that failed [-].
    bisection_steps : int
        SB10AD calls of the bisection.
    controller : control.StateSpace
        ``K`` in physical frequency (``u = K e``, ``e = r - G u``); ``controller_order`` its states.
    q : control.StateSpace
        Implied filter ``Q = T = G K / (1 + G K)``, minimal, physical frequency; ``q_order`` its states.
    q_dc_gain : float
        ``Q(0)``; a DOB filter needs 1 [-].
    q_relative_degree : int
        Relative degree of ``Q``; the DOB needs at least that of ``P_n`` (2).
    mixsyn_gamma, mixsyn_norm : float
        ``control.mixsyn``'s reported gamma and the verified norm of its closed loop (inf: unstable;
        nan: not run or failed) [-].
    """

    gamma: float
    gamma_synthesis: float
    gamma_lower: float
    bisection_steps: int
    controller: ct.StateSpace
    controller_order: int
    q: ct.StateSpace
    q_order: int
    q_dc_gain: float
    q_relative_degree: int
    mixsyn_gamma: float
    mixsyn_norm: float
    plant: SynthesisPlant
    weights: MixedSensitivityWeights

    @property
    def mixsyn_consistent(self) -> bool:
        """``mixsyn``'s gamma is the norm of its own closed loop (within 1e-3) and not below ``gamma``."""
        return bool(abs(self.mixsyn_norm / self.mixsyn_gamma - 1.0) <= 1e-3
                    and self.mixsyn_gamma >= self.gamma_lower)

    def summary(self) -> str:
        """A short report."""
        return (f"full-order H-infinity: gamma = {self.gamma:.6f} (verified; K of order "
                f"{self.controller_order}, Q of order {self.q_order}, Q(0) = {self.q_dc_gain:.4f}, relative "
                f"degree {self.q_relative_degree}); mixsyn gamma = {self.mixsyn_gamma:.6f}, its closed-loop "
                f"norm = {self.mixsyn_norm:.6g}")


def full_order_synthesis(
    *, weights: MixedSensitivityWeights = REPORT_WEIGHTS, plant: SynthesisPlant | None = None,
    rtol: float = 1e-4, gamma_max: float = 1e3, run_mixsyn: bool = True,
) -> FullOrderResult:
    """Full-order H-infinity controller for the DOB's mixed-sensitivity problem (needs slycot).

    The loop ``G K`` with ``G`` from ``plant`` has ``S = 1 - Q`` and ``T = Q``; SB10AD (SLICOT, through
    slycot) is called for a suboptimal controller at each trial gamma of a bisection, and a trial counts
    as achieved only if the closed loop is stable and its norm, verified on a dense grid, is at most the
    trial gamma (times ``1 + rtol``). See the module docstring for why this is a relaxation of the DOB
    problem (column reading, no ``Q(0) = 1``).

    Parameters
    ----------
    weights : MixedSensitivityWeights
        ``W_1 = W_S`` (on ``S``) and ``W_3 = W_T`` (on ``T``).
    plant : SynthesisPlant, optional
        ``G``, ``W_2`` and the frequency unit (default :class:`SynthesisPlant`).
    rtol : float
        Relative width of the final gamma bracket and verification tolerance.
    gamma_max : float
        Give up when no trial gamma up to this is achieved.
    run_mixsyn : bool
        Also run ``control.mixsyn`` on the same plant and record its answer (about 1 s).

    Raises
    ------
    SeaoptError
        If slycot is missing or no controller up to ``gamma_max`` verifies.
    ValidationError
        On a bad argument.
    """
    plant = plant or SynthesisPlant()
    check_positive_finite("rtol", rtol, "-")
    check_positive_finite("gamma_max", gamma_max, "-")
    try:
        import slycot  # noqa: F401
    except ImportError as err:
        raise SeaoptError("full-order H-infinity synthesis needs slycot (pip install slycot)") from err
    systems = _synthesis_systems(plant, weights)
    hi, lo, K, cl, norm, steps = _bisect_gamma(_augw(*systems), rtol, gamma_max)
    loop = ct.series(K, systems[0])
    q = ct.minreal(ct.feedback(loop, ct.ss([], [], [], [[1.0]])), tol=1e-7, verbose=False)
    mix = _run_mixsyn(systems) if run_mixsyn else (math.nan, math.nan)
    return FullOrderResult(
        gamma=norm, gamma_synthesis=hi, gamma_lower=lo, bisection_steps=steps,
        controller=rescale(K, plant.omega_scale), controller_order=K.nstates,
        q=rescale(q, plant.omega_scale), q_order=q.nstates,
        q_dc_gain=float(np.real(state_space_response(q, np.zeros(1, dtype=complex))[0, 0, 0])),
        q_relative_degree=_relative_degree(q), mixsyn_gamma=mix[0], mixsyn_norm=mix[1],
        plant=plant, weights=weights,
    )
