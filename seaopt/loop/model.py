"""Series-elastic actuator models: parameters, loads and transfer polynomials.

Everything is link-side and in SI units. Two actuator models share one
interface (:class:`Actuator`): the report's lumped-gearbox model (gear inertia
folded into the rotor, formulation.md section 1) and the three-body model of
the report's eq. 1 with a gear inertia ``I_g > 0``.

An actuator maps motor torque and load motion to the transmitted torque,

    tau = (torque_num / den) tau_m + (velocity_num / den) s q_l,

so the load enters through its velocity: a free body's position never changes
a torque, which keeps every realisation minimal.

Every parameter has a documented range; the ranges and the checks that name an offending
field are in :mod:`seaopt.loop.ranges` and re-exported here (:data:`PLANT_RANGES`,
:data:`LOAD_RANGES`, :class:`ParamRange`, :func:`check_positive`, ...).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, Protocol

import numpy as np

from ..errors import ValidationError
from .poly import Coeffs, polyadd, polymul, polyscale
from .ranges import (
    LOAD_RANGES,
    LOAD_TIME_CONSTANT_MAX,
    PLANT_RANGES,
    ROUNDING,
    ParamRange,
    check_nonnegative,
    check_positive,
    short,
)

__all__ = [
    # re-exported from seaopt.loop.ranges
    "ParamRange",
    "PLANT_RANGES",
    "LOAD_RANGES",
    "LOAD_TIME_CONSTANT_MAX",
    "check_positive",
    "check_nonnegative",
    "short",
    # defined here
    "SEAParams",
    "TABLE1",
    "Load",
    "check_load_friction",
    "log_spaced_loads",
    "Alphas",
    "alphas",
    "Actuator",
    "ChainParams",
    "lumped_actuator",
    "three_body_actuator",
    "three_body_polynomials",
    "loaded_plant",
    "three_body_state_space",
]


@dataclass(frozen=True, kw_only=True)
class SEAParams:
    """Lumped-gearbox SEA parameters, link-side, SI units (formulation.md section 1).

    Every field has a range (:data:`PLANT_RANGES`, docs/ranges.md): the published actuators
    widened by three decades, cut where float64 arithmetic of the closed-loop maps stops agreeing
    with python-control. A value outside raises :class:`~seaopt.errors.ValidationError`.

    Parameters
    ----------
    n : float
        Gear ratio [-], in [1e-2, 1e6] (informational: all values are already link-side).
    k_tau : float
        Motor torque constant [N m/A], in [1e-5, 1e2] (informational).
    I_m : float
        Rotor + gear inertia [kg m^2], in [1e-5, 1e3].
    d_m : float
        Rotor + gear viscous friction [N m s/rad], in [0, 1e4].
    d_mg : float
        Gear internal viscous damping [N m s/rad], 0 or in [1e-2, 1e6].
    d_gl : float
        Torque-sensor internal viscous damping [N m s/rad], 0 or in [1e-2, 1e4].
    k_g : float
        Gearbox stiffness [N m/rad], in [1, 1e8].
    k_b : float
        Torque-sensor (spring) stiffness [N m/rad], in [1, 1e6].
    d_cm : float
        Rotor + gear Coulomb friction [N m], in [0, 1e4]; used only in time-domain simulation.

    Examples
    --------
    >>> SEAParams(n=80, k_tau=0.078, I_m=0.295, d_m=2.22, d_mg=80.0, d_gl=0.0,
    ...           k_g=1e4, k_b=5714.0).k_b
    5714.0
    """

    n: float
    k_tau: float
    I_m: float
    d_m: float
    d_mg: float
    d_gl: float
    k_g: float
    k_b: float
    d_cm: float = 0.0

    def __post_init__(self) -> None:
        for name, allowed in PLANT_RANGES.items():
            allowed.check("plant", name, getattr(self, name))

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names of the parameters, in declaration order."""
        return tuple(f.name for f in fields(cls))


#: The report's Table 1 (CENTAURO medium joint, lumped gearbox, report's k_g and d_mg).
TABLE1 = SEAParams(
    n=80.0, k_tau=0.078, I_m=0.295, d_m=2.22, d_mg=80.0, d_gl=0.0, k_g=1e4, k_b=5714.0, d_cm=3.54
)


@dataclass(frozen=True, kw_only=True)
class Load:
    """A load scenario: inertia driven through the spring, with viscous friction.

    Parameters
    ----------
    I_l : float
        Load inertia [kg m^2], in [1e-5, 1e5] (:data:`LOAD_RANGES`).
    d_l : float
        Load viscous friction [N m s/rad], in [0, 1e4]. With ``d_l = 0`` the load is
        free and the loaded plant has a zero at the origin. A positive ``d_l`` must also keep
        the load's friction time constant within :data:`LOAD_TIME_CONSTANT_MAX`
        (:func:`check_load_friction`; checked where the plant is known, in the problem).
    """

    I_l: float
    d_l: float = 0.0

    def __post_init__(self) -> None:
        for name, allowed in LOAD_RANGES.items():
            allowed.check("loads", name, getattr(self, name))


def check_load_friction(p: SEAParams, load: Load, owner: str = "loads") -> None:
    """Refuse a positive ``load.d_l`` whose friction time constant ``(I_l + I_m) / d_l`` exceeds 1000 s.

    Under torque control the actuator looks lighter than ``I_m``, so the closed loop's slow load
    pole lies at or above ``d_l / (I_l + I_m)`` rad/s; it must not fall below the 1e-3 rad/s where
    the exact metrics (and python-control's cross-check) start. Measured on Table 1 for loads of
    1e-5 ... 1e5 kg m^2 (docs/ranges.md): every ``d_l`` at or above this limit agrees, every
    disagreeing one lies below it (e.g. ``d_l = 3e-3`` at ``I_l = 10``, limit 0.0103).

    Raises
    ------
    ValidationError
        Naming ```owner.d_l```, the smallest positive ``d_l`` allowed at this load and 0.
    """
    if load.d_l == 0.0:
        return
    least = (load.I_l + p.I_m) / LOAD_TIME_CONSTANT_MAX
    if load.d_l < least * (1.0 - ROUNDING):
        raise ValidationError(
            f"`{owner}.d_l` must be 0 or at least (I_l + I_m) / {short(LOAD_TIME_CONSTANT_MAX)} s = "
            f"{least:.4g} N m s/rad at I_l = {load.I_l:.7g} kg m^2 (a slower load mode lies below the "
            f"1e-3 rad/s the metrics cover), got {load.d_l!r}"
        )


def log_spaced_loads(lo: float, hi: float, num: int, d_l: float = 0.0) -> tuple[Load, ...]:
    """``num`` load inertias log-spaced over ``[lo, hi]`` kg m^2, both ends included.

    Examples
    --------
    >>> [round(ld.I_l, 4) for ld in log_spaced_loads(0.04, 10.0, 3)]
    [0.04, 0.6325, 10.0]
    """
    LOAD_RANGES["I_l"].check("loads", "I_l_min", lo)
    LOAD_RANGES["I_l"].check("loads", "I_l_max", hi)
    if hi < lo:
        raise ValidationError(f"`loads`: I_l_max ({hi!r}) must be >= I_l_min ({lo!r})")
    if isinstance(num, bool) or not isinstance(num, (int, np.integer)):
        raise ValidationError(f"`loads.count` must be an integer, got {num!r}")
    if num < 1:
        raise ValidationError(f"`loads.count` must be >= 1, got {num!r}")
    values = np.geomspace(lo, hi, num) if num > 1 else np.array([lo])
    return tuple(Load(I_l=float(v), d_l=d_l) for v in values)


@dataclass(frozen=True)
class Alphas:
    """The lumped-gearbox polynomials of formulation.md section 1 (report eq. 2-3)."""

    alpha1: float
    alpha2: float
    alpha3: float
    alpha4: float
    alpha5: tuple[float, float]
    alpha6: tuple[float, float, float, float]

    @property
    def a(self) -> Coeffs:
        """``a(s) = alpha1 s^3 + alpha2 s^2 + alpha3 s + alpha4``."""
        return [self.alpha1, self.alpha2, self.alpha3, self.alpha4]


class ChainParams(Protocol):
    """The chain's parameters as the polynomials read them: floats (:class:`SEAParams`) or symbols.

    :func:`alphas`, :func:`lumped_actuator` and :func:`three_body_polynomials` use ``+`` and ``*``
    only, so an identification can pass CasADi symbols (:mod:`seaopt.identify.model`).
    """

    @property
    def I_m(self) -> Any:
        """Rotor + gear inertia [kg m^2]."""
    @property
    def d_m(self) -> Any:
        """Rotor + gear viscous friction [N m s/rad]."""
    @property
    def d_mg(self) -> Any:
        """Gear internal damping [N m s/rad]."""
    @property
    def d_gl(self) -> Any:
        """Sensor internal damping [N m s/rad]."""
    @property
    def k_g(self) -> Any:
        """Gearbox stiffness [N m/rad]."""
    @property
    def k_b(self) -> Any:
        """Torque-sensor stiffness [N m/rad]."""


def alphas(p: ChainParams) -> Alphas:
    """Lumped-gearbox coefficients alpha1..alpha6 (formulation.md section 1)."""
    return Alphas(
        alpha1=p.I_m * (p.d_mg + p.d_gl),
        alpha2=p.I_m * (p.k_g + p.k_b) + p.d_mg * (p.d_m + p.d_gl) + p.d_gl * p.d_m,
        alpha3=p.k_g * (p.d_m + p.d_gl) + p.k_b * (p.d_mg + p.d_m),
        alpha4=p.k_b * p.k_g,
        alpha5=(p.d_mg, p.k_g),
        alpha6=(p.I_m * p.d_mg, p.I_m * p.k_g + p.d_m * p.d_mg, p.d_m * p.k_g, 0.0),
    )


@dataclass(frozen=True)
class Actuator:
    """Torque dynamics of an SEA whose load motion is an input.

    ``tau = torque_num/den * tau_m + velocity_num/den * (s q_l)``; the
    load-locked plant (``q_l = 0``) is ``torque_num/den``. Coefficients are
    highest power first.
    """

    torque_num: tuple[float, ...]
    velocity_num: tuple[float, ...]
    den: tuple[float, ...]
    name: str = "lumped"


def _spring(p: ChainParams) -> Coeffs:
    return [p.d_gl, p.k_b]  # tau = (k_b + d_gl s) * deflection


def lumped_actuator(p: ChainParams) -> Actuator:
    """Lumped-gearbox actuator: ``P_n = (k_b + d_gl s) alpha5 / a``, ``P_ql = -(k_b + d_gl s) alpha6 / a``.

    Examples
    --------
    >>> act = lumped_actuator(TABLE1)
    >>> act.torque_num[-1] / act.den[-1]   # P_n(0) = 1
    1.0
    """
    al = alphas(p)
    alpha6_over_s = list(al.alpha6[:-1])  # alpha6 has no constant term
    return Actuator(
        torque_num=tuple(polymul(_spring(p), al.alpha5)),
        velocity_num=tuple(polyscale(polymul(_spring(p), alpha6_over_s), -1.0)),
        den=tuple(al.a),
        name="lumped",
    )


def three_body_actuator(p: SEAParams, I_g: float, d_g: float = 0.0) -> Actuator:
    """Three-body actuator (motor, gear, load; report eq. 1) with gear inertia ``I_g``.

    The lumped parameters are split: the rotor keeps ``I_m - I_g`` and
    ``d_m - d_g``, the gear node gets ``I_g`` and ``d_g``, so the model tends
    to :func:`lumped_actuator` as ``I_g, d_g -> 0``. Derived from the three
    torque balances with ``Z_x = I_x s^2 + d_x s``, ``K1 = d_mg s + k_g``,
    ``K2 = d_gl s + k_b``:

        den          = Z_g Z_m + K1 (Z_g + Z_m) + K2 (Z_m + K1)
        torque_num   = K2 K1
        velocity_num = -K2 (s z_m z_g + K1 (z_m + z_g)),   z_x = Z_x / s

    Parameters
    ----------
    p : SEAParams
        Lumped parameters (``I_m`` and ``d_m`` include the gear's share).
    I_g : float
        Gear inertia lumped out of ``I_m`` [kg m^2], ``0 <= I_g < I_m``.
    d_g : float
        Gear viscous friction lumped out of ``d_m`` [N m s/rad], ``0 <= d_g <= d_m``.
    """
    check_nonnegative("three_body", "I_g", I_g, "kg m^2")
    check_nonnegative("three_body", "d_g", d_g, "N m s/rad")
    if I_g >= p.I_m:
        raise ValidationError(f"`three_body.I_g` must be < I_m = {p.I_m} kg m^2, got {I_g!r}")
    if d_g > p.d_m:
        raise ValidationError(f"`three_body.d_g` must be <= d_m = {p.d_m} N m s/rad, got {d_g!r}")
    return three_body_polynomials(p, I_g, d_g)


def three_body_polynomials(p: ChainParams, I_g: Any, d_g: Any = 0.0) -> Actuator:
    """:func:`three_body_actuator` without its checks (``p``, ``I_g``, ``d_g`` may be symbols)."""
    z_m = [p.I_m - I_g, p.d_m - d_g]
    z_g = [I_g, d_g]
    s = [1.0, 0.0]
    Z_m, Z_g = polymul(s, z_m), polymul(s, z_g)
    K1, K2 = [p.d_mg, p.k_g], _spring(p)
    den = polyadd(polymul(Z_g, Z_m), polymul(K1, polyadd(Z_g, Z_m)), polymul(K2, polyadd(Z_m, K1)))
    vel = polyscale(polymul(K2, polyadd(polymul(s, z_m, z_g), polymul(K1, polyadd(z_m, z_g)))), -1.0)
    return Actuator(
        torque_num=tuple(polymul(K2, K1)), velocity_num=tuple(vel), den=tuple(den), name="three_body"
    )


def loaded_plant(act: Actuator, I_l: Any, d_l: Any = 0.0) -> tuple[Coeffs, Coeffs]:
    """Loaded plant ``P = P_act / (1 - P_ql P_L)`` with the common factor ``s`` cancelled.

    With ``P_L = 1 / (I_l s^2 + d_l s)`` and ``P_ql = s velocity_num / den``:
    ``P = torque_num (I_l s + d_l) / (den (I_l s + d_l) - velocity_num)``.
    ``I_l`` and ``d_l`` may be CasADi symbols.

    Returns
    -------
    num, den : list
        Coefficients, highest power first.
    """
    lin = [I_l, d_l]
    num = polymul(act.torque_num, lin)
    den = polyadd(polymul(act.den, lin), polyscale(act.velocity_num, -1.0))
    return num, den


def three_body_state_space(
    p: SEAParams, I_g: float, load: Load, d_g: float = 0.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """State space of the report's eq. 1 (typo ``k_g (q_k - q_g)`` read as ``k_b (q_l - q_g)``).

    States ``[q_m, q_g, q_l, dq_m, dq_g, dq_l]``, inputs ``[tau_m, tau_e]``,
    outputs ``[tau, q_l]`` with ``tau = k_b (q_g - q_l) + d_gl (dq_g - dq_l)``.
    Requires ``I_g > 0`` (with a massless gear node the model is a descriptor system).

    Returns
    -------
    A, B, C, D : numpy.ndarray
    """
    check_positive("three_body", "I_g", I_g, "kg m^2")
    three_body_actuator(p, I_g, d_g)  # validates the split
    I_m, d_m = p.I_m - I_g, p.d_m - d_g
    M = np.diag([I_m, I_g, load.I_l])
    # stiffness and damping matrices of the chain motor -(k_g, d_mg)- gear -(k_b, d_gl)- load
    K = np.array([[p.k_g, -p.k_g, 0.0], [-p.k_g, p.k_g + p.k_b, -p.k_b], [0.0, -p.k_b, p.k_b]])
    Dm = np.array(
        [
            [d_m + p.d_mg, -p.d_mg, 0.0],
            [-p.d_mg, d_g + p.d_mg + p.d_gl, -p.d_gl],
            [0.0, -p.d_gl, load.d_l + p.d_gl],
        ]
    )
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((3, 3)), np.eye(3)], [-Minv @ K, -Minv @ Dm]])
    B = np.vstack([np.zeros((3, 2)), Minv @ np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])])
    C = np.array(
        [[0.0, p.k_b, -p.k_b, 0.0, p.d_gl, -p.d_gl], [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]]
    )
    return A, B, C, np.zeros((2, 2))
