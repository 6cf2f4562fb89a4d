"""The previous H-infinity DOB design (docs/formulation.md section 6), by two routes.

Formulation
-----------
Choose the cut-off ``omega_c`` of the fixed-shape filter ``Q`` (default 2nd-order Butterworth) to minimise

    gamma(omega_c) = sup_omega  n(omega),   n = max(|W_T Q|, |W_S (1 - Q)|)     (reading "max")

with ``W_T = 47.37 s^2 / ((s + 1885)(s + 251.3))`` and ``W_S = w_s^2 / (s^2 + 2 zeta w_s s + w_s^2)``,
``w_s = 2 pi 15 rad/s``, ``zeta = 1/sqrt(2)`` (:mod:`seaopt.robust.mixed_sensitivity`: the weights and the
exact peak). Both branches vanish at DC (``W_T(0) = 0``, ``1 - Q(0) = 0``) and at infinity, so the
supremum is an interior maximum.

Norm reading (measured, and tested in ``tests/test_hinf.py``): docs/formulation.md writes
``|| diag(W_T Q, W_S (1 - Q)) ||_inf``, whose per-frequency norm is the *larger* of the two magnitudes.
That reading reproduces the reference: minimiser ``omega_c = 105.39992 rad/s`` (report: 105.4), peak
``0.856696`` (report: about 0.857). The 2x1 column ``[W_T Q; W_S (1 - Q)]`` (per-frequency 2-norm,
reading ``"column"``) does not: it gives ``omega_c = 100.130 rad/s``, peak ``1.050286``. At the optimum the
two branches peak equally (``|W_T Q|`` at 162.33 rad/s, ``|W_S (1 - Q)|`` at 81.13 rad/s): a minimax kink,
which is why route (a) uses the epigraph form, and why its grid refinement converges fast (two re-solves).
The column optimum is instead a smooth minimum of a single peak (at 93.15 rad/s); there the refinement
converges only linearly (about halving the error per re-solve; ``converged`` reports it).

Route (a), CasADi/IPOPT (:mod:`seaopt.robust.hinf_nlp`)
    the epigraph NLP in ``(log omega_c, gamma)`` on a log grid, re-solved on the grid grown by the exact
    peak frequencies of the solved design until the sampled ``gamma`` equals the exact peak.
Route (b), python-control (:mod:`seaopt.robust.hinf_control`)
    ``control.norm(sys, 'inf', method='scipy')`` of the stacked state-space systems as a function of
    ``omega_c``, minimised by bounded Brent search; that module lists the pitfalls of the norm measured
    with python-control 0.10.2.

:func:`hinf_dob_design` runs both and compares them. The full-order H-infinity synthesis of the same
mixed-sensitivity problem is in :mod:`seaopt.robust.hinf_synthesis`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ValidationError
from ..loop.controller import BUTTERWORTH2, QFilter
from ..loop.metrics import MetricGrid
from ..tuning.status import IPOPT_STATUS
from .hinf_control import minimise_control_norm
from .hinf_nlp import RefinementStep, epigraph_route
from .mixed_sensitivity import (
    REPORT_WEIGHTS,
    MixedSensitivityWeights,
    Reading,
    branch_peaks,
    check_positive_finite,
    check_reading,
)

__all__ = ["HinfDOBResult", "hinf_dob_design"]


@dataclass(frozen=True, kw_only=True)
class HinfDOBResult:
    """The previous H-infinity DOB design by both routes.

    Attributes
    ----------
    wc : float
        Optimal cut-off from route (a), after refinement [rad/s].
    peak : float
        Exact stack peak at ``wc`` (:func:`~seaopt.robust.mixed_sensitivity.mixed_sensitivity_peak`) [-].
    branch_peaks, omega_peaks : tuple of float
        Exact peaks of ``|W_T Q|`` and ``|W_S (1 - Q)|`` [-] and their frequencies [rad/s].
    ipopt_status : str
        Raw IPOPT ``return_status`` of the last solve; ``ipopt_outcome`` its normalised form.
    ipopt_iterations : int
        IPOPT iterations over all solves.
    refinements : int
        Re-solves after the first; ``history`` has one :class:`~seaopt.robust.hinf_nlp.RefinementStep`
        per solve.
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
    check_reading(reading)
    for name, pair in (("wc_bounds", wc_bounds), ("omega_range", omega_range)):
        check_positive_finite(name, pair[0], "rad/s")
        if not pair[1] > pair[0]:
            raise ValidationError(f"`{name}` must be an increasing pair (rad/s), got {pair!r}")
    if n_grid < 10 or max_refinements < 0:
        raise ValidationError(
            f"`n_grid` must be >= 10 and `max_refinements` >= 0, got {n_grid} and {max_refinements}")
    grid = np.geomspace(*omega_range, n_grid)
    history = epigraph_route(filt, weights, reading, wc_bounds, grid, max_refinements, refine_rtol,
                              ipopt_options or {})
    last = history[-1]
    peak = last.peak  # mixed_sensitivity_peak(last.wc, ...) on the default MetricGrid
    peaks_t, peaks_s = branch_peaks(last.wc, filt, weights, MetricGrid().omega())
    control_wc, control_peak, nfev = minimise_control_norm(filt, weights, reading, wc_bounds)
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
