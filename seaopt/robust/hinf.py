"""The previous H-infinity DOB design (formulation.md section 6), by two routes.

Formulation
-----------
Choose the cut-off ``omega_c`` of the fixed-shape filter ``Q`` (default 2nd-order Butterworth) to minimise

    gamma(omega_c) = sup_omega  n(omega),   n = max(|W_T Q|, |W_S (1 - Q)|)     (reading "max")

with ``W_T = 47.37 s^2 / ((s + 1885)(s + 251.3))`` and ``W_S = w_s^2 / (s^2 + 2 zeta w_s s + w_s^2)``,
``w_s = 2 pi 15 rad/s``, ``zeta = 1/sqrt(2)``. Both branches vanish at DC (``W_T(0) = 0``, ``1 - Q(0) = 0``)
and at infinity, so the supremum is an interior maximum.

Norm reading (measured, and tested in ``tests/test_hinf.py``): formulation.md writes
``|| diag(W_T Q, W_S (1 - Q)) ||_inf``, whose per-frequency norm is the *larger* of the two magnitudes.
That reading reproduces the reference: minimiser ``omega_c = 105.39992 rad/s`` (report: 105.4), peak
``0.856696`` (report: about 0.857). The 2x1 column ``[W_T Q; W_S (1 - Q)]`` (per-frequency 2-norm,
reading ``"column"``) does not: it gives ``omega_c = 100.130 rad/s``, peak ``1.050286``. At the optimum the
two branches peak equally (``|W_T Q|`` at 162.33 rad/s, ``|W_S (1 - Q)|`` at 81.13 rad/s): a minimax kink,
which is why route (a) uses the epigraph form, and why its grid refinement converges fast (two re-solves).
The column optimum is instead a smooth minimum of a single peak (at 93.15 rad/s); there the refinement
converges only linearly (about halving the error per re-solve; ``converged`` reports it).

Route (a), CasADi/IPOPT
    variables ``(log omega_c, gamma)``; minimise ``gamma`` subject to ``|W_T Q(j w_k)|^2 <= gamma^2`` and
    ``|W_S (1 - Q)(j w_k)|^2 <= gamma^2`` (or their sum, reading "column") on a log grid ``w_k``, with
    :class:`~seaopt.loop.cx.Cx` arithmetic and the :class:`~seaopt.loop.controller.QFilter` polynomials
    symbolic in
    ``omega_c``. The grid then grows by the exact peak frequencies of the solved design (bounded scalar
    search around the grid maxima) and the NLP is re-solved, a bounded number of times, until the sampled
    ``gamma`` equals the exact peak.
Route (b), python-control
    ``W_T Q`` and ``W_S (1 - Q)`` as state-space series of their factors, stacked with ``control.append``
    (diag, reading "max") or fed from one input (column); ``control.norm(sys, 'inf', method='scipy')``
    (Hamiltonian bisection) as a function of ``omega_c``, minimised by bounded Brent search.

Pitfalls measured with python-control 0.10.2 (formulation.md section 7 lists more):

- ``norm(sys, 'inf', method='scipy')`` only works for square systems (it builds ``eye(len(D))``, the
  number of *outputs*, where it needs the number of inputs): a 2x1 column is padded with a zero input.
- Its test for imaginary-axis Hamiltonian eigenvalues is ``isclose(re, 0)`` with an absolute 1e-8, so it
  loses accuracy on badly scaled systems (2e-8 relative at 105.4 rad/s; 0.2 % on a small branch; it returned
  2e-6 for a synthesis closed loop whose norm is 0.63). Systems are therefore built in the normalised
  frequency ``s / omega_scale`` (``omega_scale = 100 rad/s``; the H-infinity norm is invariant), and every
  norm is cross-checked with a refined dense grid.
The full-order H-infinity synthesis of the same mixed-sensitivity problem is in
:mod:`seaopt.robust.hinf_synthesis`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

import casadi as ca
import control as ct
import numpy as np
from scipy.optimize import minimize_scalar

from ..errors import SeaoptError, ValidationError
from ..loop.controller import BUTTERWORTH2, QFilter
from ..loop.cx import Cx
from ..loop.metrics import MetricGrid
from ..loop.poly import Coeffs, polymul, polyval
from ..tuning.status import IPOPT_STATUS

__all__ = [
    "Reading",
    "MixedSensitivityWeights",
    "REPORT_WEIGHTS",
    "RefinementStep",
    "HinfDOBResult",
    "branch_responses",
    "mixed_sensitivity_peak",
    "mixed_sensitivity_systems",
    "hinf_dob_design",
]

Reading = Literal["max", "column"]

#: normalised frequency unit of the python-control systems [rad/s] (conditioning; norms are invariant)
OMEGA_SCALE = 100.0


def _check_positive(name: str, value: float, unit: str) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
        raise ValidationError(f"`{name}` must be positive and finite ({unit}), got {value!r}")


def _check_reading(reading: str) -> None:
    if reading not in ("max", "column"):
        raise ValidationError(f"`reading` must be 'max' or 'column', got {reading!r}")


@dataclass(frozen=True, kw_only=True)
class MixedSensitivityWeights:
    """Weights ``W_T = k s^2 / ((s + p_1)(s + p_2))`` and ``W_S = w_s^2 / (s^2 + 2 zeta w_s s + w_s^2)``.

    Parameters
    ----------
    wt_gain : float
        High-frequency gain ``k`` of ``W_T`` [-].
    wt_poles : tuple of float
        Pole magnitudes ``p_1, p_2`` of ``W_T`` [rad/s].
    ws_omega : float
        Natural frequency ``w_s`` of ``W_S`` [rad/s].
    ws_zeta : float
        Damping ratio of ``W_S`` [-].

    Examples
    --------
    >>> REPORT_WEIGHTS.wt_den()
    [1.0, 2136.3, 473700.5]
    """

    wt_gain: float = 47.37
    wt_poles: tuple[float, float] = (1885.0, 251.3)
    ws_omega: float = 2.0 * math.pi * 15.0
    ws_zeta: float = 1.0 / math.sqrt(2.0)

    def __post_init__(self) -> None:
        _check_positive("weights.wt_gain", self.wt_gain, "-")
        for p in self.wt_poles:
            _check_positive("weights.wt_poles", p, "rad/s")
        _check_positive("weights.ws_omega", self.ws_omega, "rad/s")
        _check_positive("weights.ws_zeta", self.ws_zeta, "-")

    def wt_num(self) -> Coeffs:
        """Numerator of ``W_T`` (highest power first)."""
        return [self.wt_gain, 0.0, 0.0]

    def wt_den(self) -> Coeffs:
        """Denominator of ``W_T``."""
        return polymul([1.0, self.wt_poles[0]], [1.0, self.wt_poles[1]])

    def ws_num(self) -> Coeffs:
        """Numerator of ``W_S``."""
        return [self.ws_omega**2]

    def ws_den(self) -> Coeffs:
        """Denominator of ``W_S``."""
        return [1.0, 2.0 * self.ws_zeta * self.ws_omega, self.ws_omega**2]


#: formulation.md section 6
REPORT_WEIGHTS = MixedSensitivityWeights()


# ------------------------------------------------------------------ exact evaluation (numpy)
def branch_responses(
    wc: float, filt: QFilter, omega: np.ndarray, weights: MixedSensitivityWeights = REPORT_WEIGHTS
) -> tuple[np.ndarray, np.ndarray]:
    """``W_T Q(j omega)`` and ``W_S (1 - Q)(j omega)``, each of shape ``(n_omega,)``.

    Parameters
    ----------
    wc : float
        Cut-off of ``Q`` [rad/s].
    filt : QFilter
        Shape of ``Q``.
    omega : ndarray
        Frequencies [rad/s].
    weights : MixedSensitivityWeights
        ``W_T`` and ``W_S``.
    """
    s = 1j * np.asarray(omega, dtype=float)
    den = polyval(filt.den(wc), s)
    wt = polyval(weights.wt_num(), s) / polyval(weights.wt_den(), s)
    ws = polyval(weights.ws_num(), s) / polyval(weights.ws_den(), s)
    return wt * polyval(filt.num(wc), s) / den, ws * polyval(filt.complement_num(wc), s) / den


def _local_peaks(mag: Callable[[np.ndarray], np.ndarray], omega: np.ndarray,
                 count: int = 3) -> list[tuple[float, float]]:
    """The ``count`` largest local maxima ``(value, omega)`` of ``mag``, refined in ``log omega``."""
    values = mag(omega)
    left = np.concatenate([[-np.inf], values[:-1]])
    right = np.concatenate([values[1:], [-np.inf]])
    idx = np.flatnonzero((values >= left) & (values >= right))
    idx = idx[np.argsort(values[idx])[::-1][:count]]
    logw = np.log(omega)
    out = []
    for i in idx:
        res = minimize_scalar(
            lambda x: -float(mag(np.array([math.exp(x)]))[0]),
            bounds=(logw[max(i - 1, 0)], logw[min(i + 1, len(omega) - 1)]),
            method="bounded",
            options={"xatol": 1e-12},
        )
        out.append(max((float(-res.fun), math.exp(float(res.x))), (float(values[i]), float(omega[i]))))
    return sorted(out, reverse=True)


def _branch_peaks(wc: float, filt: QFilter, weights: MixedSensitivityWeights,
                  omega: np.ndarray) -> tuple[list[tuple[float, float]], list[tuple[float, float]]]:
    """Refined local maxima of ``|W_T Q|`` and of ``|W_S (1 - Q)|``, largest first."""
    def branch(k: int) -> Callable[[np.ndarray], np.ndarray]:
        return lambda w: np.abs(branch_responses(wc, filt, w, weights)[k])

    return _local_peaks(branch(0), omega), _local_peaks(branch(1), omega)


def mixed_sensitivity_peak(
    wc: float, filt: QFilter = BUTTERWORTH2, *, weights: MixedSensitivityWeights = REPORT_WEIGHTS,
    reading: Reading = "max", grid: MetricGrid | None = None,
) -> tuple[float, float]:
    """Exact peak of the mixed-sensitivity stack over frequency: ``(peak, omega_peak)``.

    Dense log grid, then a bounded scalar search around the largest grid maxima.

    Parameters
    ----------
    wc : float
        Cut-off of ``Q`` [rad/s].
    filt : QFilter
        Shape of ``Q``.
    weights : MixedSensitivityWeights
        ``W_T`` and ``W_S``.
    reading : {"max", "column"}
        Per-frequency norm: ``max(|W_T Q|, |W_S (1-Q)|)`` (diag, reproduces the reference) or the 2-norm.
    grid : MetricGrid, optional
        Bracketing grid (default :class:`~seaopt.loop.metrics.MetricGrid`, 1e-3 ... 1e7 rad/s).

    Returns
    -------
    peak : float
        ``sup_omega`` of the stack's norm [-].
    omega_peak : float
        Where it is attained [rad/s].

    Examples
    --------
    >>> peak, omega = mixed_sensitivity_peak(105.4)
    >>> round(peak, 4), round(omega, 1)
    (0.8567, 162.3)
    """
    _check_positive("wc", wc, "rad/s")
    _check_reading(reading)
    return _stack_peaks(wc, filt, weights, reading, (grid or MetricGrid()).omega())[0]


def _stack_peaks(wc: float, filt: QFilter, weights: MixedSensitivityWeights, reading: Reading,
                 omega: np.ndarray) -> list[tuple[float, float]]:
    """Refined local maxima ``(value, omega)`` of the stack (of each branch for "max"), largest first."""
    if reading == "column":
        return _local_peaks(lambda w: np.hypot(*map(np.abs, branch_responses(wc, filt, w, weights))), omega)
    peaks_t, peaks_s = _branch_peaks(wc, filt, weights, omega)
    return sorted(peaks_t + peaks_s, reverse=True)


# ------------------------------------------------------------------ route (a): CasADi / IPOPT epigraph
def _branch_function(filt: QFilter, weights: MixedSensitivityWeights) -> ca.Function:
    """``(omega, log omega_c) -> (|W_T Q|^2, |W_S (1 - Q)|^2)`` as one CasADi function."""
    w, lwc = ca.SX.sym("omega"), ca.SX.sym("log_wc")
    wc = ca.exp(lwc)
    s = Cx(0.0 * w, w)
    den = polyval(filt.den(wc), s)
    q = Cx.lift(polyval(filt.num(wc), s)) / den
    one_minus_q = polyval(filt.complement_num(wc), s) / den
    wt = polyval(weights.wt_num(), s) / polyval(weights.wt_den(), s)
    ws = Cx.lift(polyval(weights.ws_num(), s)) / polyval(weights.ws_den(), s)
    return ca.Function("branches", [w, lwc], [(wt * q).abs2(), (ws * one_minus_q).abs2()])


@dataclass(frozen=True)
class RefinementStep:
    """One IPOPT solve of the epigraph NLP: design [rad/s], sampled and exact peak [-], grid size."""

    wc: float
    gamma: float
    peak: float
    n_grid: int
    iterations: int
    return_status: str


def _solve_epigraph(branches: ca.Function, grid: np.ndarray, reading: Reading, x0: np.ndarray,
                    wc_bounds: tuple[float, float], options: dict[str, Any]) -> tuple[float, float, str, int]:
    """One IPOPT solve on ``grid``: ``(wc, gamma, return_status, iterations)``."""
    lwc, gamma = ca.SX.sym("log_wc"), ca.SX.sym("gamma")
    row = ca.DM(grid).T
    a2, b2 = branches.map(grid.size)(row, lwc)
    g = ca.vertcat(ca.vec(a2), ca.vec(b2)) if reading == "max" else ca.vec(a2 + b2)
    g = g - gamma * gamma
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.tol": 1e-12,
            # IPOPT relaxes every bound by 1e-8 by default, which lets |.|^2 exceed gamma^2 by 1e-8
            "ipopt.bound_relax_factor": 0.0, "ipopt.max_iter": 300, **options}
    solver = ca.nlpsol("hinf_dob", "ipopt", {"x": ca.vertcat(lwc, gamma), "f": gamma, "g": g}, opts)
    sol = solver(x0=x0, lbx=[math.log(wc_bounds[0]), 0.0], ubx=[math.log(wc_bounds[1]), math.inf],
                 lbg=-math.inf, ubg=0.0)
    stats = solver.stats()
    x = np.asarray(sol["x"]).ravel()
    wc = float(np.clip(math.exp(x[0]), *wc_bounds))
    return wc, float(x[1]), str(stats.get("return_status", "unknown")), int(stats.get("iter_count", -1))


def _sampled_peak(wc: float, filt: QFilter, weights: MixedSensitivityWeights, grid: np.ndarray,
                  reading: Reading) -> float:
    a, b = map(np.abs, branch_responses(wc, filt, grid, weights))
    return float(np.max(np.maximum(a, b) if reading == "max" else np.hypot(a, b)))


def _initial_guess(filt: QFilter, weights: MixedSensitivityWeights, grid: np.ndarray, reading: Reading,
                   wc_bounds: tuple[float, float]) -> np.ndarray:
    """Best ``(log wc, gamma)`` of a 61-point scan of the sampled problem (the minimax is quasi-convex)."""
    candidates = np.geomspace(*wc_bounds, 61)
    values = [_sampled_peak(wc, filt, weights, grid, reading) for wc in candidates]
    i = int(np.argmin(values))
    return np.array([math.log(candidates[i]), values[i]])


def _exact_peaks(wc: float, filt: QFilter, weights: MixedSensitivityWeights,
                 reading: Reading) -> tuple[float, list[float]]:
    """Exact stack peak at ``wc`` and the frequencies of the refined local maxima [rad/s]."""
    peaks = _stack_peaks(wc, filt, weights, reading, MetricGrid().omega())
    return peaks[0][0], [w for _, w in peaks]


def _epigraph_route(filt: QFilter, weights: MixedSensitivityWeights, reading: Reading,
                    wc_bounds: tuple[float, float], grid: np.ndarray, max_refinements: int,
                    refine_rtol: float, options: dict[str, Any]) -> list[RefinementStep]:
    """Solve, add the exact peak frequencies to the grid, re-solve; the history of solves."""
    branches = _branch_function(filt, weights)
    x0 = _initial_guess(filt, weights, grid, reading, wc_bounds)
    history: list[RefinementStep] = []
    for _ in range(max_refinements + 1):
        wc, gamma, status, nit = _solve_epigraph(branches, grid, reading, x0, wc_bounds, options)
        if IPOPT_STATUS.get(status, "failure") not in ("solved", "inaccurate"):
            raise SeaoptError(f"IPOPT stopped with {status} on the epigraph NLP ({grid.size} points)")
        peak, where = _exact_peaks(wc, filt, weights, reading)
        history.append(RefinementStep(wc, gamma, peak, grid.size, nit, status))
        if peak <= gamma * (1.0 + refine_rtol):
            break
        grid = np.unique(np.concatenate([grid, where]))
        x0 = np.array([math.log(wc), peak])
    return history


# ------------------------------------------------------------------ route (b): python-control
def _scaled_tf(num: Coeffs, den: Coeffs, omega_scale: float) -> ct.TransferFunction:
    """``num(s)/den(s)`` as a function of ``s / omega_scale`` (denominator coefficients ``d_k / w0^k``)."""
    n_d, n_n = len(den) - 1, len(num) - 1
    num_s = [float(c) * omega_scale ** (n_n - k - n_d) for k, c in enumerate(num)]
    den_s = [float(c) * omega_scale ** (-k) for k, c in enumerate(den)]
    return ct.tf(num_s, den_s)


def mixed_sensitivity_systems(
    wc: float, filt: QFilter = BUTTERWORTH2, *, weights: MixedSensitivityWeights = REPORT_WEIGHTS,
    omega_scale: float = 1.0,
) -> tuple[ct.StateSpace, ct.StateSpace]:
    """``W_T Q`` and ``W_S (1 - Q)`` as python-control series of their factors.

    Parameters
    ----------
    wc : float
        Cut-off of ``Q`` [rad/s].
    filt : QFilter
        Shape of ``Q``; ``1 - Q`` uses :meth:`QFilter.complement_num` (no subtraction of systems).
    weights : MixedSensitivityWeights
        ``W_T`` and ``W_S``.
    omega_scale : float
        Frequency unit of the systems [rad/s]: they are functions of ``s / omega_scale``
        (1 gives physical frequency; norms do not depend on it).
    """
    def factor(num: Coeffs, den: Coeffs) -> ct.StateSpace:
        return ct.ss(_scaled_tf(num, den, omega_scale))

    den = filt.den(wc)
    t_sys = ct.series(factor(filt.num(wc), den), factor(weights.wt_num(), weights.wt_den()))
    s_sys = ct.series(factor(filt.complement_num(wc), den), factor(weights.ws_num(), weights.ws_den()))
    return t_sys, s_sys


def _square(sys: ct.StateSpace) -> ct.StateSpace:
    """Pad with zero inputs/outputs to a square system (same singular values; ``norm`` needs square)."""
    p, m, n = sys.noutputs, sys.ninputs, sys.nstates
    k = max(p, m)
    B, C, D = np.zeros((n, k)), np.zeros((k, n)), np.zeros((k, k))
    B[:, :m], C[:p, :], D[:p, :m] = sys.B, sys.C, sys.D
    return ct.ss(sys.A, B, C, D)


def _control_norm(wc: float, filt: QFilter, weights: MixedSensitivityWeights, reading: Reading) -> float:
    """``control.norm(stack, 'inf', method='scipy')`` in normalised frequency."""
    t_sys, s_sys = mixed_sensitivity_systems(wc, filt, weights=weights, omega_scale=OMEGA_SCALE)
    stack = ct.append(t_sys, s_sys)
    if reading == "column":
        stack = _square(ct.series(ct.ss([], [], [], [[1.0], [1.0]]), stack))
    return float(ct.norm(stack, "inf", method="scipy", tol=1e-12))


def _control_route(filt: QFilter, weights: MixedSensitivityWeights, reading: Reading,
                   wc_bounds: tuple[float, float]) -> tuple[float, float, int]:
    """Bounded Brent search of python-control's norm over ``wc``: ``(wc, norm, nfev)``."""
    res = minimize_scalar(lambda wc: _control_norm(wc, filt, weights, reading), bounds=wc_bounds,
                          method="bounded", options={"xatol": 1e-9, "maxiter": 500})
    if not res.success:
        raise SeaoptError(f"bounded search of the python-control norm failed: {res.message}")
    return float(res.x), float(res.fun), int(res.nfev)


# ------------------------------------------------------------------ the design
@dataclass(frozen=True, kw_only=True)
class HinfDOBResult:
    """The previous H-infinity DOB design by both routes.

    Attributes
    ----------
    wc : float
        Optimal cut-off from route (a), after refinement [rad/s].
    peak : float
        Exact stack peak at ``wc`` (:func:`mixed_sensitivity_peak`) [-].
    branch_peaks, omega_peaks : tuple of float
        Exact peaks of ``|W_T Q|`` and ``|W_S (1 - Q)|`` [-] and their frequencies [rad/s].
    ipopt_status : str
        Raw IPOPT ``return_status`` of the last solve; ``ipopt_outcome`` its normalised form.
    ipopt_iterations : int
        IPOPT iterations over all solves.
    refinements : int
        Re-solves after the first; ``history`` has one :class:`RefinementStep` per solve.
    converged : bool
        The last solve's sampled ``gamma`` equals the exact peak within ``refine_rtol``.
    wc_change : float
        Relative change of ``wc`` in the last re-solve (0 without refinement).
    control_wc, control_peak : float
        Route (b): minimiser of python-control's norm [rad/s] and the norm there [-].
    wc_rdiff, peak_rdiff : float
        Relative differences between the routes.
    """

    wc: float
    peak: float
    reading: Reading
    branch_peaks: tuple[float, float]
    omega_peaks: tuple[float, float]
    ipopt_status: str
    ipopt_outcome: str
    ipopt_iterations: int
    refinements: int
    converged: bool
    wc_change: float
    history: tuple[RefinementStep, ...]
    control_wc: float
    control_peak: float
    control_nfev: int
    wc_rdiff: float
    peak_rdiff: float
    agreement_rtol: float
    weights: MixedSensitivityWeights = field(default=REPORT_WEIGHTS)
    filt: QFilter = field(default=BUTTERWORTH2)

    @property
    def success(self) -> bool:
        """IPOPT solved (not merely "acceptable"), refinement converged and the routes agree."""
        agree = max(self.wc_rdiff, self.peak_rdiff) <= self.agreement_rtol
        return self.ipopt_outcome == "solved" and self.converged and agree

    def summary(self) -> str:
        """A short report."""
        return (f"H-infinity DOB ({self.reading} reading): wc = {self.wc:.5f} rad/s, peak = {self.peak:.6f}; "
                f"IPOPT {self.ipopt_status}, {self.refinements} refinement(s); python-control: wc = "
                f"{self.control_wc:.5f} rad/s, peak = {self.control_peak:.6f} (diff {self.wc_rdiff:.1e})")


def hinf_dob_design(
    filt: QFilter = BUTTERWORTH2, *, weights: MixedSensitivityWeights = REPORT_WEIGHTS,
    reading: Reading = "max", wc_bounds: tuple[float, float] = (10.0, 1000.0),
    omega_range: tuple[float, float] = (1e-1, 1e5), n_grid: int = 400, max_refinements: int = 5,
    refine_rtol: float = 1e-10, agreement_rtol: float = 1e-6, ipopt_options: dict[str, Any] | None = None,
) -> HinfDOBResult:
    """Cut-off of ``Q`` minimising the mixed-sensitivity peak, by IPOPT and by python-control.

    Parameters
    ----------
    filt : QFilter
        Shape of ``Q``.
    weights : MixedSensitivityWeights
        ``W_T`` and ``W_S``.
    reading : {"max", "column"}
        Per-frequency norm of the stack (see the module docstring; "max" reproduces the reference).
    wc_bounds : tuple of float
        Search interval of ``wc`` [rad/s].
    omega_range, n_grid : tuple of float, int
        Initial log grid of the epigraph NLP [rad/s] and its size.
    max_refinements : int
        Largest number of re-solves on the grid grown by the exact peak frequencies.
    refine_rtol : float
        Stop refining once the exact peak exceeds the sampled ``gamma`` by at most this fraction.
    agreement_rtol : float
        Routes agreeing within this relative difference (``wc`` and peak) make ``success`` true.
    ipopt_options : dict, optional
        Extra CasADi/IPOPT options, e.g. ``{"ipopt.max_iter": 100}``.

    Raises
    ------
    ValidationError
        On a bad argument.
    SeaoptError
        If IPOPT fails or the bounded search of route (b) does not converge.

    Examples
    --------
    >>> res = hinf_dob_design()
    >>> round(res.wc, 2), round(res.peak, 3)
    (105.4, 0.857)
    """
    _check_reading(reading)
    for name, pair in (("wc_bounds", wc_bounds), ("omega_range", omega_range)):
        _check_positive(name, pair[0], "rad/s")
        if not pair[1] > pair[0]:
            raise ValidationError(f"`{name}` must be an increasing pair (rad/s), got {pair!r}")
    if n_grid < 10 or max_refinements < 0:
        raise ValidationError(
            f"`n_grid` must be >= 10 and `max_refinements` >= 0, got {n_grid} and {max_refinements}")
    grid = np.geomspace(*omega_range, n_grid)
    history = _epigraph_route(filt, weights, reading, wc_bounds, grid, max_refinements, refine_rtol,
                              ipopt_options or {})
    last = history[-1]
    peak = last.peak  # mixed_sensitivity_peak(last.wc, ...) on the default MetricGrid
    peaks_t, peaks_s = _branch_peaks(last.wc, filt, weights, MetricGrid().omega())
    control_wc, control_peak, nfev = _control_route(filt, weights, reading, wc_bounds)
    return HinfDOBResult(
        wc=last.wc, peak=peak, reading=reading,
        branch_peaks=(peaks_t[0][0], peaks_s[0][0]), omega_peaks=(peaks_t[0][1], peaks_s[0][1]),
        ipopt_status=last.return_status, ipopt_outcome=IPOPT_STATUS.get(last.return_status, "failure"),
        ipopt_iterations=sum(h.iterations for h in history), refinements=len(history) - 1,
        converged=last.peak <= last.gamma * (1.0 + refine_rtol),
        wc_change=abs(last.wc / history[-2].wc - 1.0) if len(history) > 1 else 0.0,
        history=tuple(history), control_wc=control_wc, control_peak=control_peak, control_nfev=nfev,
        wc_rdiff=abs(control_wc / last.wc - 1.0), peak_rdiff=abs(control_peak / peak - 1.0),
        agreement_rtol=agreement_rtol, weights=weights, filt=filt,
    )
