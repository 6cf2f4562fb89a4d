"""The load-inertia range as uncertainty around the nominal plant (issue 7).

Two descriptions of the same family ``P(I_l)``, ``I_l in [lo, hi]``:

Complex multiplicative cover (used by the mu-analysis)
    ``P(I_l) = P_n (1 + W Delta)``, ``|Delta(j omega)| <= 1``: the load seen as a
    relative plant perturbation ``delta = P / P_n - 1`` (docs/formulation.md section 1),
    covered by a stable, minimum-phase rational weight with
    ``|W(j omega)| >= max_{I_l} |delta(j omega, I_l)|`` on a dense grid. Centred at
    ``P_n`` (load locked) because the DOB and the feedforward are built on ``P_n``:
    the nominal loop of the cover is the design's own nominal loop. For SISO the input-
    and output-multiplicative forms coincide.

    *Why the weight equals 1 at DC.* For a free load ``delta(0) = -1`` for every
    inertia (``P(0) = 0``): the load's zero at the origin that cancels the DOB
    integrator (docs/formulation.md section 3). Any cover therefore has ``|W(0)| >= 1``,
    and ``|W(0)| > 1`` would make ``mu_RS(0) = |W(0) T_n(0)| > 1`` for *every*
    controller (``T_n(0) = 1``). So the safety factor applies everywhere except where
    the envelope is within the factor of 1 from below; there the weight is held at
    >= 1 exactly (see :func:`fit_multiplicative_weight`).

Real-parametric LFT (exact)
    ``I_l`` enters ``P = torque_num (I_l s + d_l) / (den (I_l s + d_l) - velocity_num)``
    affinely in numerator and denominator, so with ``1 / I_l = kappa_0 + kappa_1 delta_r``,
    ``delta_r in [-1, 1]``, the plant is the exact upper LFT
    ``P = M22 + M21 delta_r (1 - M11 delta_r)^-1 M12`` of one *real* scalar. ``1 / I_l``
    rather than ``I_l`` is the parameter because the family is log-spread (0.04 ... 10):
    the LFT's centre is the harmonic mean, near the light loads that matter. With one
    real scalar, exact robust stability is the one-dimensional sweep the scenario
    evaluator performs; the complex cover is what mu can handle in a D-scaled test.

How a controller closes the loop around either description (the robust-performance
``M``) is :mod:`seaopt.robust.interconnection`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from ..errors import ValidationError
from ..loop.model import Actuator
from ..loop.poly import Coeffs, polyadd, polymul, polyscale, polyval

__all__ = [
    "LoadRange",
    "relative_error",
    "error_envelope",
    "MultiplicativeWeight",
    "fit_multiplicative_weight",
    "ParametricLFT",
    "parametric_lft",
    "DEFAULT_RANGE",
    "finite_number",
]


def finite_number(name: str, value: float) -> float:
    """``value`` as a float, or a :class:`ValidationError` naming ``uncertainty.<name>``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) \
            or not math.isfinite(value):
        raise ValidationError(f"`uncertainty.{name}` must be a finite number, got {value!r}")
    return float(value)


@dataclass(frozen=True, kw_only=True)
class LoadRange:
    """A range of load inertias with one viscous friction.

    Parameters
    ----------
    lo, hi : float
        Smallest and largest inertia [kg m^2], ``0 < lo < hi``.
    d_l : float
        Load viscous friction [N m s/rad], >= 0.

    Examples
    --------
    >>> LoadRange(lo=0.04, hi=10.0).inertias(3).round(4).tolist()
    [0.04, 0.6325, 10.0]
    """

    lo: float = 0.04
    hi: float = 10.0
    d_l: float = 0.0

    def __post_init__(self) -> None:
        lo, hi, d_l = (finite_number(n, v) for n, v in (("lo", self.lo), ("hi", self.hi), ("d_l", self.d_l)))
        if lo <= 0.0:
            raise ValidationError(f"`uncertainty.lo` must be positive (kg m^2), got {self.lo!r}")
        if not lo < hi:
            raise ValidationError(
                f"`uncertainty.hi` must be greater than lo = {self.lo!r} (kg m^2), got {self.hi!r}"
            )
        if d_l < 0.0:
            raise ValidationError(f"`uncertainty.d_l` must be >= 0 (N m s/rad), got {self.d_l!r}")

    def inertias(self, num: int) -> np.ndarray:
        """``num`` inertias log-spaced over ``[lo, hi]`` [kg m^2], both ends included."""
        return np.geomspace(self.lo, self.hi, num)


#: The report's scenario range (docs/formulation.md section 1).
DEFAULT_RANGE = LoadRange()


def relative_error(act: Actuator, I_l: np.ndarray, omega: np.ndarray, d_l: float = 0.0) -> np.ndarray:
    """``delta = P(I_l) / P_n - 1`` on a grid, shape ``(n_loads, n_omega)``.

    From :func:`seaopt.loop.model.loaded_plant`: ``delta = v / (den (I_l s + d_l) - v)`` with
    ``v = velocity_num`` (no cancellation, exact at every ``omega > 0``).
    """
    s = 1j * np.asarray(omega, dtype=float)[None, :]
    inertia = np.asarray(I_l, dtype=float)[:, None]
    v = polyval(list(act.velocity_num), s)
    return v / (polyval(list(act.den), s) * (inertia * s + d_l) - v)


def error_envelope(act: Actuator, rng: LoadRange, omega: np.ndarray, n_loads: int = 801) -> np.ndarray:
    """``max_{I_l} |delta(j omega, I_l)|`` over ``n_loads`` log-spaced inertias, shape ``(n_omega,)``."""
    return np.max(np.abs(relative_error(act, rng.inertias(n_loads), omega, rng.d_l)), axis=0)


@dataclass(frozen=True)
class MultiplicativeWeight:
    """A multiplicative uncertainty weight ``W(s) = num / den`` and how well it covers.

    Attributes
    ----------
    num, den : tuple of float
        Coefficients, highest power first; ``W(0) = num[-1] / den[-1]``.
    safety : float
        The factor by which the fit was asked to exceed the envelope [-].
    coverage : float
        ``min |W| / envelope`` on the verification grid [-]; >= 1 means every
        sampled load is covered (it is 1 at the DC end, see the module docstring).
    coverage_omega : float
        Frequency of that minimum [rad/s].
    coverage_ridge : float
        ``min |W| / envelope`` where the envelope is >= 1 (the resonance ridge) [-];
        >= ``safety`` when the fit met its target there.
    """

    num: tuple[float, ...]
    den: tuple[float, ...]
    safety: float
    coverage: float
    coverage_omega: float
    coverage_ridge: float = math.nan

    def response(self, omega: np.ndarray) -> np.ndarray:
        """``W(j omega)``, shape ``(n_omega,)``."""
        s = 1j * np.asarray(omega, dtype=float)
        return polyval(list(self.num), s) / polyval(list(self.den), s)

    def tf(self) -> object:
        """The weight as a :class:`control.TransferFunction`."""
        import control as ct

        return ct.tf(list(self.num), list(self.den))


def _sections(x: np.ndarray, n_zero_pairs: int) -> tuple[Coeffs, Coeffs]:
    """Unit-DC-gain polynomials from log-parameters ``(log omega, log zeta)`` per 2nd-order section."""
    num: Coeffs = [1.0]
    den: Coeffs = [1.0]
    for k in range(len(x) // 2):
        w, z = math.exp(x[2 * k]), math.exp(x[2 * k + 1])
        sec = [1.0 / (w * w), 2.0 * z / w, 1.0]
        if k < n_zero_pairs:
            num = polymul(num, sec)
        else:
            den = polymul(den, sec)
    return num, den


def fit_multiplicative_weight(
    act: Actuator,
    rng: LoadRange = DEFAULT_RANGE,
    *,
    safety: float = 1.1,
    omega: np.ndarray | None = None,
    zero_pairs: int = 1,
    pole_pairs: int = 2,
) -> MultiplicativeWeight:
    """Fit a stable, minimum-phase ``W`` covering every ``|P(I_l)/P_n - 1|`` of the range.

    ``W`` is a product of second-order sections ``s^2/omega^2 + 2 zeta s/omega + 1``
    (``zero_pairs`` in the numerator, ``pole_pairs`` in the denominator, so
    ``W(0) = 1``, all parameters positive: stable and minimum phase by construction).
    SLSQP minimises the mean of ``log |W| - log(required)`` subject to
    ``|W| >= required`` on the grid, with ``required = safety * envelope``, except where
    ``1 / safety < envelope < 1``: there ``required = 1`` (the weight cannot exceed 1
    at DC, module docstring). The coverage is then verified on a 4x denser grid.

    Parameters
    ----------
    act : Actuator
        The actuator (load-locked plant ``P_n``).
    rng : LoadRange
        Inertia range.
    safety : float
        Margin over the envelope [-], >= 1.
    omega : numpy.ndarray, optional
        Fit grid [rad/s] (default 1000 points over 1e-2 ... 1e5; with 400 the ridge
        coverage on the 4x denser check grid was 1.095 for a requested 1.1).
    zero_pairs, pole_pairs : int
        Numbers of second-order sections; ``pole_pairs > zero_pairs`` keeps ``W`` strictly proper.

    Raises
    ------
    ValidationError
        If ``safety < 1`` or the section counts are not ``0 <= zero_pairs < pole_pairs``.
    """
    if not (isinstance(safety, (int, float)) and math.isfinite(safety) and safety >= 1.0):
        raise ValidationError(f"`uncertainty.safety` must be a finite number >= 1, got {safety!r}")
    if not 0 <= zero_pairs < pole_pairs:
        raise ValidationError(f"need 0 <= zero_pairs < pole_pairs, got {zero_pairs}, {pole_pairs}")
    w = np.geomspace(1e-2, 1e5, 1000) if omega is None else np.asarray(omega, dtype=float)
    env = error_envelope(act, rng, w)
    required = np.where((env < 1.0) & (env * safety > 1.0), 1.0, env * safety)
    log_req = np.log(required)
    s = 1j * w

    def log_mag(x: np.ndarray) -> np.ndarray:
        num, den = _sections(x, zero_pairs)
        return np.log(np.abs(polyval(num, s))) - np.log(np.abs(polyval(den, s)))

    # start: zeros below the envelope's ridge, poles on it, moderately damped
    peak_w = float(w[np.argmax(env)])
    x0 = np.log(np.array([v for k in range(zero_pairs + pole_pairs)
                          for v in ((peak_w / 3.0, 0.7) if k < zero_pairs else (peak_w * (1.0 + k), 0.3))]))
    res = minimize(
        lambda x: float(np.mean(log_mag(x) - log_req)), x0, method="SLSQP",
        constraints=[{"type": "ineq", "fun": lambda x: log_mag(x) - log_req}],
        options={"maxiter": 500, "ftol": 1e-12},
    )
    num, den = _sections(res.x, zero_pairs)
    # verify on a denser grid than the fit (a cover can dip between fit samples)
    wv = np.geomspace(w[0], w[-1], 4 * w.size)
    W = MultiplicativeWeight(tuple(num), tuple(den), float(safety), 0.0, 0.0)
    env_v = error_envelope(act, rng, wv)
    ratio = np.abs(W.response(wv)) / env_v
    k = int(np.argmin(ratio))
    ridge = float(np.min(ratio[env_v >= 1.0], initial=math.inf))
    return MultiplicativeWeight(tuple(num), tuple(den), float(safety), float(ratio[k]), float(wv[k]), ridge)


@dataclass(frozen=True)
class ParametricLFT:
    """Exact LFT of the loaded plant in one real scalar ``delta_r in [-1, 1]``.

    ``1 / I_l = kappa0 + kappa1 delta_r`` and
    ``P = M22 + M21 delta_r (1 - M11 delta_r)^-1 M12`` with ``M12 = 1``; each
    ``M`` entry is a ratio of polynomials (``*_num``, ``*_den``, highest power first).

    Attributes
    ----------
    kappa0, kappa1 : float
        Centre and half-width of ``1 / I_l`` [1/(kg m^2)].
    """

    kappa0: float
    kappa1: float
    m11: tuple[Coeffs, Coeffs]
    m21: tuple[Coeffs, Coeffs]
    m22: tuple[Coeffs, Coeffs]

    def delta_of(self, I_l: np.ndarray) -> np.ndarray:
        """``delta_r`` of inertias [kg m^2] (in [-1, 1] exactly on the range)."""
        return (1.0 / np.asarray(I_l, dtype=float) - self.kappa0) / self.kappa1

    def inertia_of(self, delta_r: np.ndarray) -> np.ndarray:
        """Inertia [kg m^2] of ``delta_r``."""
        return 1.0 / (self.kappa0 + self.kappa1 * np.asarray(delta_r, dtype=float))

    def entries(self, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(M11, M21, M22)`` at ``j omega``, each ``(n_omega,)`` (``M12 = 1``)."""
        s = 1j * np.asarray(omega, dtype=float)
        return tuple(polyval(n, s) / polyval(d, s) for n, d in (self.m11, self.m21, self.m22))  # type: ignore[return-value]

    def plant(self, omega: np.ndarray, delta_r: np.ndarray) -> np.ndarray:
        """``P`` from the LFT, shape ``(n_delta, n_omega)``."""
        m11, m21, m22 = self.entries(omega)
        d = np.asarray(delta_r, dtype=float)[:, None]
        return m22[None] + m21[None] * d / (1.0 - m11[None] * d)


def parametric_lft(act: Actuator, rng: LoadRange = DEFAULT_RANGE) -> ParametricLFT:
    """The exact real-parametric LFT of ``P(I_l)`` over ``rng`` (see the module docstring).

    Dividing ``P``'s numerator and denominator by ``I_l`` gives, with ``kappa = 1/I_l``,
    ``P = (a0 + kappa a1) / (b0 + kappa b1)``: ``a0 = N s``, ``a1 = N d_l``,
    ``b0 = den s``, ``b1 = den d_l - v``. With ``A = a0 + kappa0 a1``, ``B = kappa1 a1``,
    ``C = b0 + kappa0 b1``, ``E = kappa1 b1``: ``M11 = -E / C``, ``M22 = A / C``,
    ``M21 = (B C - A E) / C^2``.

    Examples
    --------
    >>> from seaopt.loop.model import TABLE1, lumped_actuator
    >>> lft = parametric_lft(lumped_actuator(TABLE1))
    >>> lft.delta_of(np.array([0.04, 10.0])).round(12).tolist()
    [1.0, -1.0]
    """
    N, den, v = list(act.torque_num), list(act.den), list(act.velocity_num)
    k0 = 0.5 * (1.0 / rng.lo + 1.0 / rng.hi)
    k1 = 0.5 * (1.0 / rng.lo - 1.0 / rng.hi)
    s = [1.0, 0.0]
    a0, a1 = polymul(N, s), polyscale(N, rng.d_l)
    b0, b1 = polymul(den, s), polyadd(polyscale(den, rng.d_l), polyscale(v, -1.0))
    A, B = polyadd(a0, polyscale(a1, k0)), polyscale(a1, k1)
    C, E = polyadd(b0, polyscale(b1, k0)), polyscale(b1, k1)
    m21_num = polyadd(polymul(B, C), polyscale(polymul(A, E), -1.0))
    return ParametricLFT(
        kappa0=k0, kappa1=k1,
        m11=(polyscale(E, -1.0), C), m21=(m21_num, polymul(C, C)), m22=(A, C),
    )
