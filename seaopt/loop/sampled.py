"""Small shared rules on sampled responses and pole sets: one definition each.

These are used wherever a response is known only on a grid (the gridded guess, the
python-control cross-check, estimates from simulated data) and wherever poles come
from an eigenvalue routine rather than from exact polynomial coefficients.
"""

from __future__ import annotations

import math

import numpy as np

from .model import Load

__all__ = ["db", "first_crossings", "ORIGIN_RTOL", "expected_origin_poles", "split_origin", "poles_stable"]

#: a pole counts as sitting on the origin (``s = 0``, or ``z = 1`` in discrete time) when it is this
#: close relative to the largest pole magnitude (at least 1): eigenvalue routines resolve an exact
#: cancellation only to a few hundred ulps of the matrix norm
ORIGIN_RTOL = 1e-9


def db(x: float | np.ndarray) -> float | np.ndarray:
    """``20 log10 |x|`` [dB]; ``-inf`` where ``x = 0``."""
    mag = np.abs(x)
    with np.errstate(divide="ignore"):
        out = 20.0 * np.log10(mag)
    return float(out) if np.ndim(out) == 0 else out


def first_crossings(omega: np.ndarray, mag: np.ndarray, level: float | np.ndarray) -> np.ndarray:
    """First frequency where each row of ``mag`` crosses its ``level``, interpolated in log-log.

    Parameters
    ----------
    omega : numpy.ndarray
        Increasing grid [rad/s], shape ``(n,)``.
    mag : numpy.ndarray
        Magnitudes ``> 0`` on ``omega``, shape ``(n,)`` or ``(rows, n)``.
    level : float or numpy.ndarray
        One level per row (or one for all).

    Returns
    -------
    numpy.ndarray
        Shape ``(rows,)`` (a 0-d array for 1-D ``mag``); ``nan`` where a row never crosses.
    """
    m = np.atleast_2d(np.asarray(mag, dtype=float))
    lev = np.broadcast_to(np.asarray(level, dtype=float), (m.shape[0],))
    with np.errstate(divide="ignore", invalid="ignore"):
        side = np.sign(m - lev[:, None])  # the sign of log(m / level), without a log per point
    change = side[:, :-1] != side[:, 1:]
    has = change.any(axis=1)
    rows = np.flatnonzero(has)
    i = np.argmax(change[rows], axis=1)
    lw = np.log(np.asarray(omega, dtype=float))
    a, b = lw[i], lw[i + 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        ga = np.log(m[rows, i]) - np.log(lev[rows])
        gb = np.log(m[rows, i + 1]) - np.log(lev[rows])
    out = np.full(m.shape[0], math.nan)
    out[rows] = np.exp(a - ga * (b - a) / (gb - ga))
    return out if np.ndim(mag) > 1 else out.reshape(())


def expected_origin_poles(load: Load | None, dob_active: bool) -> int:
    """Closed-loop poles at the origin that are explained, not unstable: 1 or 0.

    With a free load (``d_l = 0``) the loaded plant has a zero at ``s = 0`` and the DOB's
    integrator cancels it: one closed-loop pole stays at the origin (marginal, and
    unobservable from the torque). Without a DOB, or with viscous load friction, none.
    """
    return 1 if (load is not None and load.d_l == 0.0 and dob_active) else 0


def split_origin(
    poles: np.ndarray, at: complex = 0.0, rtol: float = ORIGIN_RTOL
) -> tuple[int, np.ndarray]:
    """How many of ``poles`` sit on ``at`` (within ``rtol`` of ``max(1, max |pole|)``), and the others."""
    p = np.asarray(poles, dtype=complex).ravel()
    scale = max(1.0, float(np.max(np.abs(p)))) if p.size else 1.0
    near = np.abs(p - at) <= rtol * scale
    return int(np.count_nonzero(near)), p[~near]


def poles_stable(poles: np.ndarray, expected_origin: int, *, discrete: bool = False,
                 rtol: float = ORIGIN_RTOL) -> bool:
    """Stable up to ``expected_origin`` explained poles on the origin (``z = 1`` if ``discrete``).

    Every other pole must have ``Re s < 0`` (or ``|z| < 1``), and exactly ``expected_origin``
    poles may sit on the origin: one more (or one missing) means the cancellation failed.
    ``rtol``: how closely the eigenvalue routine resolves the origin pole (:func:`split_origin`).
    """
    n, rest = split_origin(poles, 1.0 if discrete else 0.0, rtol)
    inside = np.abs(rest) < 1.0 if discrete else rest.real < 0.0
    return bool(n == expected_origin and np.all(inside))
