"""Peaks over frequency, grid-verified H-infinity norms and frequency scaling of systems.

Shared by the H-infinity DOB design (:mod:`seaopt.robust.hinf`), the full-order synthesis
(:mod:`seaopt.robust.hinf_synthesis`) and the D-K iteration (:mod:`seaopt.robust.dk`):

- :func:`local_peaks` - the largest local maxima of a magnitude over a grid, refined by a bounded
  scalar search in ``log omega``;
- :func:`verified_norm` - an H-infinity norm from a dense grid through the pole frequencies, refined
  the same way; it does not trust a Hamiltonian test (python-control's ``norm(..., method='scipy')``
  loses accuracy on badly scaled systems, see :mod:`seaopt.robust.hinf_control`), and SB10AD's own
  gamma was measured wrong on these problems (:mod:`seaopt.robust.hinf_synthesis`);
- :func:`scaled_tf` and :func:`rescale` - systems in the normalised frequency ``s / omega_scale``
  (SLICOT and the Hamiltonian test are better conditioned there; norms do not depend on it).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import control as ct
import numpy as np
from scipy.optimize import minimize_scalar

from ..loop.poly import Coeffs
from ..loop.systems import state_space_response

__all__ = ["local_peaks", "verified_norm", "scaled_tf", "rescale"]


def local_peaks(mag: Callable[[np.ndarray], np.ndarray], omega: np.ndarray,
                count: int = 3) -> list[tuple[float, float]]:
    """The ``count`` largest local maxima ``(value, omega)`` of ``mag`` on ``omega``, refined.

    Each grid maximum is refined by a bounded scalar search in ``log omega`` between its grid
    neighbours (the better of grid point and refinement is kept).

    Parameters
    ----------
    mag : callable
        ``omega -> |.|`` on an array of frequencies [rad/s].
    omega : numpy.ndarray
        Increasing grid [rad/s], > 0.
    count : int
        Number of maxima returned (at most).

    Returns
    -------
    list of (float, float)
        ``(value, omega)`` pairs, largest value first.

    Examples
    --------
    >>> peak, where = local_peaks(lambda w: 1.0 / np.abs(1.0 - w**2 + 0.2j * w), np.geomspace(0.1, 10, 50))[0]
    >>> round(peak, 4), round(where, 4)
    (5.0252, 0.9899)
    """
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


def verified_norm(sys: ct.StateSpace) -> float:
    """H-infinity norm [-] by a dense grid through the pole frequencies, refined; ``inf`` when unstable.

    The grid spans four decades beyond the slowest and the fastest pole magnitude (in the
    system's own frequency unit), 100 points per decade, plus the pole magnitudes themselves.

    Examples
    --------
    >>> round(verified_norm(ct.ss(ct.tf([1.0], [1.0, 0.2, 1.0]))), 4)
    5.0252
    """
    poles = np.linalg.eigvals(np.asarray(sys.A, dtype=float)) if sys.nstates else np.zeros(0)
    if poles.size and np.max(poles.real) >= 0.0:
        return math.inf
    mags = np.abs(poles[np.abs(poles) > 0.0])
    lo, hi = (1e-4 * mags.min(), 1e4 * mags.max()) if mags.size else (1e-4, 1e4)
    omega = np.unique(np.concatenate([np.geomspace(lo, hi, int(100 * math.log10(hi / lo)) + 1), mags]))

    def gain(w: np.ndarray) -> np.ndarray:
        return np.linalg.norm(state_space_response(sys, 1j * w), ord=2, axis=(1, 2))

    return max(local_peaks(gain, omega)[0][0], float(np.linalg.norm(np.asarray(sys.D), 2)))


def scaled_tf(num: Coeffs, den: Coeffs, omega_scale: float) -> ct.TransferFunction:
    """``num(s)/den(s)`` as a function of ``s / omega_scale`` [rad/s] (denominator ``d_k / w0^k``).

    Examples
    --------
    >>> scaled_tf([1.0], [1.0, 100.0], 100.0).num[0][0].tolist()
    [0.01]
    """
    n_d, n_n = len(den) - 1, len(num) - 1
    num_s = [float(c) * omega_scale ** (n_n - k - n_d) for k, c in enumerate(num)]
    den_s = [float(c) * omega_scale ** (-k) for k, c in enumerate(den)]
    return ct.tf(num_s, den_s)


def rescale(sys: ct.StateSpace, omega_scale: float) -> ct.StateSpace:
    """A system of ``s / omega_scale`` as a system of ``s`` (``1 / omega_scale`` maps back) [rad/s]."""
    return ct.ss(omega_scale * sys.A, omega_scale * sys.B, sys.C, sys.D)
