"""Route (b) of the H-infinity DOB design: python-control's H-infinity norm, minimised over ``omega_c``.

``W_T Q`` and ``W_S (1 - Q)`` are built as state-space series of their factors
(:func:`mixed_sensitivity_systems`), stacked with ``control.append`` (diag, reading "max") or fed from
one input (column); ``control.norm(sys, 'inf', method='scipy')`` (Hamiltonian bisection) as a function
of ``omega_c`` is minimised by a bounded Brent search (:func:`minimise_control_norm`). Route (a), the
CasADi/IPOPT epigraph NLP, is :mod:`seaopt.robust.hinf_nlp`; both are run and compared by
:func:`seaopt.robust.hinf.hinf_dob_design`.

Pitfalls measured with python-control 0.10.2 (docs/formulation.md section 7 lists more):

- ``norm(sys, 'inf', method='scipy')`` only works for square systems (it builds ``eye(len(D))``, the
  number of *outputs*, where it needs the number of inputs): a 2x1 column is padded with a zero input.
- Its test for imaginary-axis Hamiltonian eigenvalues is ``isclose(re, 0)`` with an absolute 1e-8, so it
  loses accuracy on badly scaled systems (2e-8 relative at 105.4 rad/s; 0.2 % on a small branch; it returned
  2e-6 for a synthesis closed loop whose norm is 0.63). Systems are therefore built in the normalised
  frequency ``s / omega_scale`` (``omega_scale = 100 rad/s``; the H-infinity norm is invariant), and every
  norm is cross-checked with a refined dense grid.
"""

from __future__ import annotations

import control as ct
import numpy as np
from scipy.optimize import minimize_scalar

from ..errors import SeaoptError
from ..loop.controller import BUTTERWORTH2, QFilter
from ..loop.poly import Coeffs
from .mixed_sensitivity import OMEGA_SCALE, REPORT_WEIGHTS, MixedSensitivityWeights, Reading
from .norms import scaled_tf

__all__ = ["mixed_sensitivity_systems", "control_norm", "minimise_control_norm"]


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
        return ct.ss(scaled_tf(num, den, omega_scale))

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


def control_norm(wc: float, filt: QFilter, weights: MixedSensitivityWeights, reading: Reading) -> float:
    """``control.norm(stack, 'inf', method='scipy')`` [-] of the stack at cut-off ``wc`` [rad/s].

    The systems are built in the normalised frequency ``s / OMEGA_SCALE`` (module docstring).

    Examples
    --------
    >>> round(control_norm(105.4, BUTTERWORTH2, REPORT_WEIGHTS, "max"), 4)
    0.8567
    """
    t_sys, s_sys = mixed_sensitivity_systems(wc, filt, weights=weights, omega_scale=OMEGA_SCALE)
    stack = ct.append(t_sys, s_sys)
    if reading == "column":
        stack = _square(ct.series(ct.ss([], [], [], [[1.0], [1.0]]), stack))
    return float(ct.norm(stack, "inf", method="scipy", tol=1e-12))


def minimise_control_norm(filt: QFilter, weights: MixedSensitivityWeights, reading: Reading,
                          wc_bounds: tuple[float, float]) -> tuple[float, float, int]:
    """Bounded Brent search of :func:`control_norm` over ``wc`` in ``wc_bounds`` [rad/s].

    Returns
    -------
    tuple of (float, float, int)
        Minimiser [rad/s], the norm there [-] and the number of norm evaluations.

    Raises
    ------
    SeaoptError
        If the bounded search does not converge.
    """
    res = minimize_scalar(lambda wc: control_norm(wc, filt, weights, reading), bounds=wc_bounds,
                          method="bounded", options={"xatol": 1e-9, "maxiter": 500})
    if not res.success:
        raise SeaoptError(f"bounded search of the python-control norm failed: {res.message}")
    return float(res.x), float(res.fun), int(res.nfev)
