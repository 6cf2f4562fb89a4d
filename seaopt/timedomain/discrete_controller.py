"""A discrete two-input controller as polynomials in ``z^-1``: its responses, realisation and stepping.

*Coefficients.* A :class:`DiscreteController` holds its polynomials in ascending powers of
``z^-1`` (``b_0 + b_1 z^-1 + ...``), denominator normalised to ``a_0 = 1``; numerators and
denominator have equal length, so the same arrays are also the coefficients in descending
powers of ``z``. With the DOB the denominator carries the integrator ``(1 - z^-1)`` exactly
(:func:`seaopt.timedomain.discretize.discretize` rebuilds it so).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ..errors import SeaoptError
from .reference_controller import CHANNELS
from .tf_fit import den_at

__all__ = ["DiscreteController", "deflate"]


@dataclass(frozen=True, kw_only=True, eq=False)
class DiscreteController:
    """A discrete controller ``u = (num[0] r + num[1] y_m) / den``, polynomials in ``z^-1``.

    Parameters
    ----------
    num, den : numpy.ndarray
        Numerators of the ``r`` and ``y_m`` channels, shape ``(2, n + 1)``, and the common
        denominator, shape ``(n + 1,)``, ``den[0] = 1``; ascending powers of ``z^-1``.
    Ts : float
        Sample time [s].
    method : str
        One of :data:`seaopt.timedomain.discretize.METHODS`.
    omega_d : float
        Derivative roll-off of the continuous controller it approximates [rad/s].
    integrators : int
        Number of factors ``(1 - z^-1)`` of ``den`` (1 with the DOB, else 0).
    """

    num: np.ndarray
    den: np.ndarray
    Ts: float
    method: str
    omega_d: float
    integrators: int

    @property
    def order(self) -> int:
        """Number of states (``len(den) - 1``)."""
        return len(self.den) - 1

    def poles(self) -> np.ndarray:
        """Roots of the denominator in ``z``."""
        return np.roots(self.den) if self.order else np.zeros(0, dtype=complex)

    def frequency_response(self, omega: np.ndarray) -> np.ndarray:
        """Response at ``z = exp(j omega Ts)``, shape ``(2, n_omega)``; ``omega`` in rad/s.

        The integrators are evaluated as the factor ``1 - z^-1 = -expm1(-j omega Ts)``: the
        expanded denominator would lose ``log10(1 / (omega Ts))`` digits to cancellation.
        """
        jwT = 1j * np.asarray(omega, dtype=float) * self.Ts
        d = den_at(deflate(self.den, self.integrators), self.integrators, jwT)
        return np.vstack([np.polyval(b[::-1], np.exp(-jwT)) / d for b in self.num])

    @functools.cached_property
    def _matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        from ..loop.systems import realise

        sys = realise(list(self.num), list(self.den), list(CHANNELS), "u")
        return (np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C), np.asarray(sys.D))

    def state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Realisation ``x+ = A x + B [r, y_m]``, ``u = C x + D [r, y_m]`` (balanced observable form)."""
        return tuple(m.copy() for m in self._matrices)  # type: ignore[return-value]

    def step(self, x: np.ndarray, r: float, y_m: float) -> tuple[float, np.ndarray]:
        """One sample: command ``u`` [N m] now and the next state, from state ``x``."""
        A, B, C, D = self._matrices
        v = np.array([r, y_m], dtype=float)
        return float((C @ x + D @ v)[0]), A @ x + B @ v


def deflate(den: np.ndarray, k: int) -> np.ndarray:
    """Quotient of ``den`` (ascending ``z^-1``) by ``(1 - z^-1)^k``, the remainders checked to vanish.

    Raises
    ------
    SeaoptError
        If ``den(1)`` is not zero (relative to its coefficients) before a division.
    """
    for _ in range(k):
        if abs(den.sum()) > 1e-8 * np.abs(den).sum():
            raise SeaoptError(f"the discrete denominator lost the integrator (den(1) = {den.sum():.3g})")
        den = np.cumsum(den)[:-1]
    return den
