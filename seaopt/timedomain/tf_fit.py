"""Discrete transfer functions fitted to frequency responses (Levy, then Sanathanan-Koerner).

Used by :mod:`seaopt.timedomain.discretize` for its ``"least_squares"`` method: one common
denominator in ``z^-1`` for every channel, with fixed integrator factors
``(1 - z^-1)^k``, and unstable poles reflected into the unit circle.
"""

from __future__ import annotations

import numpy as np

__all__ = ["fit_discrete_tf", "unit_roots", "den_at"]

#: Sanathanan-Koerner re-weightings after the Levy start
_SK_ITERATIONS = 10


def unit_roots(k: int) -> np.ndarray:
    """``(z - 1)^k`` descending in ``z``, i.e. ``(1 - z^-1)^k`` ascending in ``z^-1``."""
    out = np.ones(1)
    for _ in range(k):
        out = np.convolve(out, [1.0, -1.0])
    return out


def den_at(den0: np.ndarray, k: int, jwT: np.ndarray) -> np.ndarray:
    """``(1 - z^-1)^k den0(z^-1)`` at ``z = exp(jwT)``, the integrator factor free of cancellation."""
    return np.polyval(den0[::-1], np.exp(-jwT)) * (-np.expm1(-jwT)) ** k


def fit_discrete_tf(
    omega: np.ndarray, target: np.ndarray, Ts: float, order: int, *, integrators: int = 0,
    iterations: int = _SK_ITERATIONS, stabilise: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares discrete transfer functions with one common denominator fitted to responses.

    Levy's linearisation ``A G - B = 0``, then Sanathanan-Koerner iterations (weights
    ``1 / |A_prev G|``, so the error measured is the relative one, ``|1 - H / G|``). The
    ``integrators`` factors ``(1 - z^-1)`` of ``A`` are fixed, not fitted. With ``stabilise``,
    poles of an iterate outside the unit circle are reflected, ``z -> 1 / conj(z)`` (pole
    flipping, as in vector fitting: it changes ``|A|`` on the unit circle only by a constant).
    The numerators are finally refitted to the final denominator (a linear problem).

    Parameters
    ----------
    omega, target : numpy.ndarray
        Fit frequencies [rad/s], shape ``(n_omega,)``, and the nonzero responses ``G(j omega)``
        to fit, shape ``(n_channels, n_omega)``.
    Ts : float
        Sample time [s].
    order, integrators, iterations : int
        Degree in ``z^-1`` of the denominator and of every numerator; fixed roots at ``z = 1``;
        maximum number of Sanathanan-Koerner iterations.
    stabilise : bool
        Reflect unstable poles into the unit circle.

    Returns
    -------
    num, den : numpy.ndarray
        Shapes ``(n_channels, order + 1)`` and ``(order + 1,)``, ascending powers of ``z^-1``,
        ``den[0] = 1``.

    Examples
    --------
    >>> w = np.linspace(1.0, 3000.0, 50)
    >>> zinv = np.exp(-1j * w * 1e-3)
    >>> num, den = fit_discrete_tf(w, [(0.5 + 0.2 * zinv) / (1 - 0.6 * zinv)], 1e-3, 1)
    >>> np.round(num, 12).tolist(), np.round(den, 12).tolist()
    ([[0.5, 0.2]], [1.0, -0.6])
    """
    G = np.atleast_2d(np.asarray(target, dtype=complex))
    jwT = 1j * np.asarray(omega, dtype=float) * Ts
    w = np.exp(-jwT)  # z^-1 on the grid
    powers = w[:, None] ** np.arange(order + 1)[None, :]  # (n_omega, order + 1)
    F = den_at(np.ones(1), integrators, jwT)[None, :] * G  # the fixed factor moved into the target
    a = np.zeros(order - integrators)
    for _ in range(iterations + 1):
        a_prev = a
        weight = 1.0 / np.abs(np.polyval(np.r_[1.0, a][::-1], w)[None, :] * F)
        a = _levy_step(F * weight, powers, weight, len(a))
        if stabilise and a.size:
            roots = np.roots(np.r_[1.0, a])
            outside = np.abs(roots) > 1.0
            roots[outside] = 1.0 / np.conj(roots[outside])
            a = np.real(np.poly(roots))[1:]
        if np.allclose(a, a_prev, rtol=1e-13, atol=1e-13):
            break
    den = np.convolve(np.r_[1.0, a], unit_roots(integrators))
    scaled = powers[None, :, :] / (den_at(np.r_[1.0, a], integrators, jwT)[None, :] * G)[:, :, None]
    num = np.vstack([_real_lstsq(M, np.ones(len(w))) for M in scaled])  # min sum |1 - B / (A G)|^2
    return num, den


def _real_lstsq(M: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Real ``x`` minimising ``|M x - rhs|`` for complex ``M``, ``rhs`` (columns equilibrated)."""
    Mr, rr = np.vstack([M.real, M.imag]), np.concatenate([rhs.real, rhs.imag])
    scale = np.linalg.norm(Mr, axis=0)
    scale[scale == 0.0] = 1.0
    return np.linalg.lstsq(Mr / scale, rr, rcond=None)[0] / scale


def _levy_step(FW: np.ndarray, powers: np.ndarray, weight: np.ndarray, m: int) -> np.ndarray:
    """Denominator coefficients from ``W (F (1 + sum a_i z^-i) - sum b_i z^-i) = 0``, all channels."""
    n_ch, n_w = FW.shape
    nb = powers.shape[1]
    M = np.zeros((n_ch * n_w, m + n_ch * nb), dtype=complex)
    for c in range(n_ch):
        rows = slice(c * n_w, (c + 1) * n_w)
        M[rows, :m] = FW[c][:, None] * powers[:, 1 : m + 1]
        M[rows, m + c * nb : m + (c + 1) * nb] = -weight[c][:, None] * powers
    return _real_lstsq(M, -FW.ravel())[:m]
